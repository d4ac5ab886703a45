# The paper's experiments in simulation, as data: what `peic_experiment furuta | leg | all`
# learns, runs and draws. Paths relative to the repository (data root).
#   gp_models: GP models to train first (peic_learn on the config's excitation)
#   runs:      experiment runs, each with the GP model it uses (gp: a gp_models name, or none)
#   outputs:   what peic_figures makes of the runs (table_i -> table_i.md, figure_3 -> fig3.png,
#              figure_4 -> fig4.png)
# Every run of one robot ramps its reference in the same way (one statistics window per table).
furuta:                      # Table I and Fig. 3: the rotary inverted pendulum
  gp_models:
    - {name: n1, config: configs/furuta_eic_gp_n1.yaml}
    - {name: n2, config: configs/furuta_eic_gp_n2.yaml}
  runs:
    - {label: eic_gp_n1, config: configs/furuta_eic_gp_n1.yaml, gp: n1}
    - {label: eic_gp_n2, config: configs/furuta_eic_gp_n2.yaml, gp: n2}
    - {label: eic_model, config: configs/furuta_eic_physical.yaml}
    # the textbook baseline on the same terms: discrete LQR, weights from peic_design --law lqr
    - {label: lqr_model, config: configs/furuta_lqr_physical.yaml}
  outputs: [table_i, figure_3]
leg:                         # Fig. 4: the three-link leg
  gp_models:
    - {name: leg, config: configs/leg_peic_gp.yaml}
  runs:
    - {label: peic_gp, config: configs/leg_peic_gp.yaml, gp: leg}
    - {label: eic_gp, config: configs/leg_eic_gp.yaml, gp: leg}
    # the paper's leg gains, under the one reading of eq. (21) that makes them stable
    - {label: peic_gp_paper_gains, config: configs/leg_peic_gp_paper_gains.yaml, gp: leg}
  outputs: [figure_4]
