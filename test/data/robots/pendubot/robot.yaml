# Pendubot (planar two-link arm, actuated shoulder, unactuated elbow), described as data
# (schema: docs/new-robot.md). No source file names it.
# Model coordinates: q1 = shoulder angle, q2 = ABSOLUTE angle of link 2 from upright
# (= shoulder + elbow), so that its balance equilibrium stays near 0 while the shoulder moves:
# theta = J q with the elbow joint = q2 - q1.
name: pendubot
urdf: pendubot.urdf
mjcf: pendubot.xml
joints:
  - name: shoulder
    actuated: true
    drive: {type: torque}
    input_limit: 4           # N m (= the MJCF ctrlrange)
    encoder: {counts_per_rev: 65536}   # a 16-bit absolute encoder
  - name: elbow
    encoder: {counts_per_rev: 65536}   # a 16-bit absolute encoder
joint_from_model: [[1, 0], [-1, 1]]
velocity_cutoff_hz: 50
balance_loss_limit: 0.5      # rad: |q2| (link 2 from upright) beyond this ends a run as "fell"
nominal_models:
  rough: {urdf: pendubot_rough.urdf}
