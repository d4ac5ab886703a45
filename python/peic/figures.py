"""peic.figures: the paper's figures and Table I, from the CSVs peic_experiment writes.

Used by peic.experiment (furuta, leg, all); also runnable on an output dir:
  python3 -m peic.figures OUT_DIR
"""

import csv
import json
import math
import os
import sys

PAPER_TABLE_I = {  # Han & Yi, Table I (hardware): mean ± std of |e| in rad
    ("eic-gp", "n1"): ((0.024, 0.017), (0.009, 0.005)),
    ("eic-gp", "n2"): ((0.081, 0.105), (0.009, 0.008)),
    ("eic-model", "physical"): ((0.109, 0.040), (0.026, 0.015)),
}
LABELS = {("eic-gp", "n1"): "GP-EIC, $S^{n1}$", ("eic-gp", "n2"): "GP-EIC, $S^{n2}$",
          ("eic-model", "physical"): "model-based EIC", ("peic-gp", "leg"): "PEIC (GP)",
          ("eic-gp", "leg"): "EIC (GP)"}
COLORS = {("eic-gp", "n1"): "tab:blue", ("eic-gp", "n2"): "tab:orange", ("eic-model", "physical"): "tab:green",
          ("peic-gp", "leg"): "tab:blue", ("eic-gp", "leg"): "tab:red"}


def read_columns(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        cols = {h: [] for h in header}
        for row in r:
            for h, v in zip(header, row):
                cols[h].append(float(v))
    return cols


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


# Table I's columns: the paper's three, then the LQR baseline (law: lqr, its weights from
# peic_design) when the runs have one; (run key, column name, markdown heading)
TABLE_I_COLUMNS = ((("eic-gp", "n1"), "S^n1", "$S^{n1}$"), (("eic-gp", "n2"), "S^n2", "$S^{n2}$"),
                   (("eic-model", "physical"), "Model-based", "Model-based"))
TABLE_I_BASELINE = (("lqr-model", "physical"), "LQR (physical model)", "LQR (physical model, designed weights)")


def table_i_columns(runs):
    """The columns of Table I for these runs: the paper's three, and the LQR baseline's if it ran."""
    keys = {(r["controller"], r["nominal"]) for r in runs}
    return TABLE_I_COLUMNS + ((TABLE_I_BASELINE,) if TABLE_I_BASELINE[0] in keys else ())


def table_i(runs):
    """Table I as data, one dict per column (S^n1, S^n2, model-based, and the LQR baseline when it
    ran): the run's label, mean and std of ``|e1|`` and ``|e2|`` in rad (None where the column has no run;
    NaN where its window had no samples, window_samples 0), whether and when it diverged, and the
    paper's hardware figures (None for the baseline, which the paper has not)."""
    by = {(r["controller"], r["nominal"]): r for r in runs}
    table = []
    for key, column, _ in table_i_columns(runs):
        r = by.get(key)
        p = PAPER_TABLE_I.get(key)
        cell = {"column": column, "controller": key[0], "nominal": key[1],
                "paper": {f"e{k + 1}": p[k] for k in range(2)} if p else None}
        cell.update({"label": None, "measured": None, "window_samples": None, "diverged": None,
                     "diverge_time_s": None} if r is None else
                    {"label": r["label"], "diverged": r["diverged"], "diverge_time_s": r["diverge_time_s"],
                     "window_samples": r.get("window_samples"),
                     "measured": {f"e{k + 1}": (r["e_abs_mean"][k], r["e_abs_std"][k]) for k in range(2)}})
        table.append(cell)
    return table


def stat_cell(run, k):
    """mean ± std of ``|e_k|`` over a run's statistics window; a window without samples says so."""
    m, sd = run["e_abs_mean"][k], run["e_abs_std"][k]
    if m is None or sd is None or not (math.isfinite(m) and math.isfinite(sd)):
        why = f"failed at t = {run['diverge_time_s']:.2f} s" if run.get("diverged") and run.get("diverge_time_s") else \
            "none in the window"
        return f"no samples ({why})"
    return f"{m:.3f} ± {sd:.3f}"


def table_i_markdown(runs):
    """Table I as the paper lays it out, measured beside the paper's numbers; with an LQR run
    a column beside the model-based EIC (no paper value)."""
    columns = table_i_columns(runs)
    order = [key for key, _, _ in columns]
    names = [name for _, _, name in columns]
    by = {(r["controller"], r["nominal"]): r for r in runs}
    head = "| | " + " | ".join(names) + " |"
    lines = ["Table I — tracking errors of the rotary inverted pendulum, mean ± one standard deviation (rad), "
             "t after the reference ramp; measured in simulation (this run) and on hardware (paper).", "", head,
             "|---" * (len(order) + 1) + "|"]
    for k, name in ((0, "\\|e1\\|"), (1, "\\|e2\\|")):
        meas, paper = [], []
        for key in order:
            r = by.get(key)
            if r is None:
                meas.append("—")
            else:
                cell = stat_cell(r, k)
                if r["diverged"]:
                    cell += f" (diverged at {r['diverge_time_s']:.1f} s)"
                meas.append(cell)
            p = PAPER_TABLE_I.get(key)
            paper.append(f"{p[k][0]:.3f} ± {p[k][1]:.3f}" if p else "—")
        lines.append(f"| {name} measured | " + " | ".join(meas) + " |")
        lines.append(f"| {name} paper | " + " | ".join(paper) + " |")
    return "\n".join(lines) + "\n"


def figure_3(out_dir, runs, path):
    """Fig. 3: (a) arm angle vs reference, (b) pendulum angle vs estimated BEM, (c) tracking errors."""
    plt = _plt()
    fig, ax = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    first = True
    for r in runs:
        key = (r["controller"], r["nominal"])
        if key not in PAPER_TABLE_I:  # Fig. 3 draws the paper's controllers (the LQR baseline is in Table I)
            continue
        c = read_columns(os.path.join(out_dir, r["csv"]))
        t, col, lab = c["t"], COLORS.get(key), LABELS.get(key, f"{key[0]}/{key[1]}")
        if first:
            ax[0].plot(t, c["ref1"], "k--", lw=1.2, label=r"reference $\theta_1^d$")
            first = False
        ax[0].plot(t, c["q1"], color=col, lw=0.9, label=lab)
        ax[1].plot(t, c["q2"], color=col, lw=0.9, label=rf"$\theta_2$, {lab}")
        ax[1].plot(t, c["bem1"], color=col, lw=0.8, ls=":", label=rf"BEM $\hat\theta_2^e$, {lab}")
        ax[2].plot(t, c["e1"], color=col, lw=0.9, label=rf"$e_1$, {lab}")
        ax[2].plot(t, c["e2"], color=col, lw=0.7, ls="--", label=rf"$e_2$, {lab}")
    ax[0].set_ylabel("arm angle $\\theta_1$ (rad)")
    ax[1].set_ylabel("pendulum angle $\\theta_2$ (rad)")
    ax[2].set_ylabel("tracking error (rad)")
    ax[2].set_xlabel("time (s)")
    for a, letter in zip(ax, "abc"):
        a.grid(alpha=0.3)
        a.legend(fontsize=7, ncol=2, loc="upper right")
        a.set_title(f"({letter})", loc="left", fontsize=10)
    fig.suptitle("Fig. 3 — rotary inverted pendulum (simulation)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def label_panels(ax, titles, ylabels, bound_xlabel, bound_panel=5):
    """(a), (b), ... titles, axis labels, grid and legends; the bound panel's x axis is ||e_a||."""
    for i, a in enumerate(ax):
        a.set_title(f"({'abcdefgh'[i]}) {titles[i]}", loc="left", fontsize=10)
        a.set_ylabel(ylabels[i])
        a.set_xlabel(bound_xlabel if i == bound_panel else "time (s)")
        a.grid(alpha=0.3)
        if a.lines:
            a.legend(fontsize=7, loc="upper right")


def figure_4f(ax, c, bound, unit="rad"):
    """Fig. 4(f): the error trajectory in the (||e_a||, ||e_a'||) plane, log axes, with the bound's box.

    The box is what the L1 route of peic_error_bound gives: ||e_a|| <= e_bound and
    ||e_a'|| <= edot_bound (eq. (26), constants fitted on the fit window); the
    legend gives the fraction of the check window's samples inside it."""
    (f0, f1), (c0, c1) = bound["fit_window_s"], bound["check_window_s"]
    for (lo, hi, colr, what) in ((f0, f1, "tab:blue", "fit"), (c0, c1, "tab:orange", "check")):
        k = [i for i, t in enumerate(c["t"]) if lo <= t < hi]
        ax.plot([max(c["e_norm"][i], 1e-6) for i in k], [max(c["edot_norm"][i], 1e-6) for i in k], ".", ms=1.5,
                color=colr, label=f"{what} window, t in [{lo:.1f}, {hi:.1f}) s")
    e, ed = bound["e_bound"], bound["edot_bound"]
    ax.plot([1e-4, e, e], [ed, ed, 1e-3], "k--", lw=1.0,
            label=f"ultimate bound (L1 route): {100 * bound['inside_check']:.1f} % of the check window inside")
    lyap = bound["lyapunov"]["x_bound"]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(1e-4, max(3 * e, 1e-2))
    ax.set_ylim(1e-3, max(3 * ed, 1e-1))
    lem = bound["lyapunov"]["x_bound_with_lemma1"]
    ax.text(0.02, 0.03, f"||e_a|| <= {e:.3g} {unit}, ||e_a'|| <= {ed:.3g} {unit}/s; Lyapunov route ||x|| <= {lyap:.3g}, "
            f"{lem:.2g} with Lemma 1's GP term", transform=ax.transAxes, fontsize=6.5)


def leg_motion(ax, c):
    """theta_1, theta_2 with their references (dashed) and theta_3 of a leg run."""
    for i, (name, colr) in enumerate((("\\theta_1", "tab:blue"), ("\\theta_2", "tab:orange"))):
        ax.plot(c["t"], c[f"q{i + 1}"], color=colr, lw=0.9, label=f"${name}$")
        ax.plot(c["t"], c[f"ref{i + 1}"], color=colr, lw=0.9, ls="--", label=f"${name}^d$")
    ax.plot(c["t"], c["q3"], color="tab:green", lw=0.9, label="$\\theta_3$")


def figure_4(out_dir, runs, path):
    """Fig. 4: (a) motion and (b) errors under PEIC, (c) motion under EIC, (d)/(e) p_a under PEIC/EIC, (f) error
    plane; (g)/(h) motion and errors under PEIC with the paper's gains (peic_experiment's peic_gp_paper_gains).
    p_a = V^T q_a (eq. (8)) is the controller's: its measured q_a, V from the SVD of its Dbar_ua at that state."""
    plt = _plt()
    by = {r.get("label") or f"{r['controller']}/{r['nominal']}": r for r in runs}
    peic = by.get("peic_gp") or by.get("peic-gp/leg")
    eic = by.get("eic_gp") or by.get("eic-gp/leg")
    paper = by.get("peic_gp_paper_gains")
    fig, ax = plt.subplots(4 if paper else 3, 2, figsize=(12, 14.5 if paper else 11))
    ax = ax.flatten()
    if peic:
        c = read_columns(os.path.join(out_dir, peic["csv"]))
        t = c["t"]
        leg_motion(ax[0], c)
        ax[0].plot(t, c["bem1"], color="tab:green", lw=0.9, ls=":", label="BEM $\\hat\\theta_3^e$")
        ax[1].plot(t, c["e1"], lw=0.9, label="$e_1$")
        ax[1].plot(t, c["e2"], lw=0.9, label="$e_2$")
        for b, ls in ((0.05, ":"), (0.1, "--")):
            ax[1].axhline(b, color="gray", ls=ls, lw=0.8)
            ax[1].axhline(-b, color="gray", ls=ls, lw=0.8)
        ax[3].plot(t, c["pa1"], lw=0.9, label="$p_{a1}$")
        ax[3].plot(t, c["pa2"], lw=0.9, label="$p_{a2}$")
        # (f): ||e_a|| vs ||e_a'|| (true states, exact reference rates) and the ultimate bound of eq. (26)
        # that peic_error_bound fitted on the first half of the statistics window and checked on the second
        bound = peic.get("error_bound")
        if bound:
            figure_4f(ax[5], read_columns(os.path.join(out_dir, bound["csv"])), bound)
    if eic:
        c = read_columns(os.path.join(out_dir, eic["csv"]))
        t = c["t"]
        ax[2].plot(t, c["q1"], lw=0.9, label="$\\theta_1$")
        ax[2].plot(t, c["q2"], lw=0.9, label="$\\theta_2$")
        ax[2].plot(t, c["q3"], lw=0.9, label="$\\theta_3$")
        ax[2].plot(t, c["ref1"], "k--", lw=0.6, label="$\\theta_1^d$")
        ax[2].plot(t, c["ref2"], "k:", lw=0.6, label="$\\theta_2^d$")
        if eic["diverged"]:
            ax[2].axvline(eic["diverge_time_s"], color="red", lw=0.8, label="diverged")
        ax[4].plot(t, c["pa1"], lw=0.9, label="$p_{a1}$")
        ax[4].plot(t, c["pa2"], lw=0.9, label="$p_{a2}$ (uncontrolled)")
    if paper:
        c = read_columns(os.path.join(out_dir, paper["csv"]))
        leg_motion(ax[6], c)
        for i, colr in enumerate(("tab:blue", "tab:orange")):
            ax[7].plot(c["t"], c[f"e{i + 1}"], color=colr, lw=0.9, label=f"$e_{i + 1}$")
        if paper["diverged"]:
            for a in (ax[6], ax[7]):
                a.axvline(paper["diverge_time_s"], color="red", lw=0.8,
                          label=f"diverged at {paper['diverge_time_s']:.2f} s")
    titles = ["motion profiles, PEIC", "tracking errors, PEIC", "motion profiles, EIC",
              "$p_a = V^T q_a$, PEIC", "$p_a = V^T q_a$, EIC", "error trajectory, PEIC",
              "motion profiles, PEIC with the paper's gains (implicit BEM derivatives)",
              "tracking errors, PEIC with the paper's gains"]
    ylabels = ["angle (rad)", "error (rad)", "angle (rad)", "$p_a$ (rad)", "$p_a$ (rad)", "$\\|\\dot e_a\\|$ (rad/s)",
               "angle (rad)", "error (rad)"]
    label_panels(ax, titles, ylabels, "$\\|e_a\\|$ (rad)")
    fig.suptitle("Fig. 4 — three-link robotic leg (simulation)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_figure(out_dir, run, path):
    """The figures of one run of any robot (peic_experiment run): (a) the actuated coordinates and their
    references, (b) the unactuated ones and their BEM estimates, (c) the tracking errors, (d) the inputs
    with their limits, (e) the GP variance of each channel (a GP-based controller), (f) the error
    trajectory with the ultimate bound of eq. (26) (a run that did not diverge) and, for n > m, (g) p_a of
    eq. (8), whose kernel part EIC leaves uncontrolled and PEIC steers. Joint names, units and
    limits come from the controller's results (its robot description)."""
    plt = _plt()
    c = read_columns(os.path.join(out_dir, run["csv"]))
    t = c["t"]
    joints, units = run.get("joints") or [], run.get("coordinate_units") or []
    N = sum(1 for k in c if k.startswith("q") and k[1:].isdigit())
    n = sum(1 for k in c if k.startswith("ref") and k[3:].isdigit())
    name = lambda i: joints[i] if i < len(joints) else f"q{i + 1}"
    unit = lambda i: units[i] if i < len(units) else "rad"
    # p_a = V^T q_a, eq. (8): with n > m, ker(Dbar_ua) holds the directions EIC leaves uncontrolled (eq. (12b))
    has_pa = n > N - n and "pa1" in c
    fig, ax = plt.subplots(4 if has_pa else 3, 2, figsize=(12, 14 if has_pa else 10.5))
    ax = ax.flatten()
    if has_pa:
        ax[7].set_visible(False)
        ax = ax[:7]
        for i in range(n):
            what = "row space of $\\bar D_{ua}$" if i < N - n else "ker $\\bar D_{ua}$: no EIC control, eq. (12b)"
            ax[6].plot(t, c[f"pa{i + 1}"], lw=0.9, label=f"$p_{{a{i + 1}}}$ ({what})")
    for i in range(n):
        line, = ax[0].plot(t, c[f"q{i + 1}"], lw=0.9, label=f"$q_{i + 1}$ ({name(i)}, {unit(i)})")
        ax[0].plot(t, c[f"ref{i + 1}"], "--", color=line.get_color(), lw=0.7, label=f"$q_{i + 1}^d$")
    for j in range(N - n):
        i = n + j
        # an unactuated model coordinate may differ from its joint (the robot's coordinate map)
        line, = ax[1].plot(t, c[f"q{i + 1}"], lw=0.9, label=f"$q_{i + 1}$ ({unit(i)})")
        if f"bem{j + 1}" in c:
            ax[1].plot(t, c[f"bem{j + 1}"], ":", color=line.get_color(), lw=0.9, label=f"BEM $\\hat q_{i + 1}^e$")
    for i in range(N):
        if f"e{i + 1}" in c:
            ax[2].plot(t, c[f"e{i + 1}"], lw=0.9, label=f"$e_{i + 1}$ ({unit(i)})")
    settle = run.get("settle_s")
    if settle:
        ax[2].axvline(settle, color="gray", lw=0.8, ls="--", label=f"statistics from {settle:g} s")
    limits = run.get("input_limits") or []
    for i in range(n):
        line, = ax[3].plot(t, c[f"u{i + 1}"], lw=0.8, label=f"$u_{i + 1}$")
        if i < len(limits):
            for sgn in (1, -1):
                ax[3].axhline(sgn * limits[i], color=line.get_color(), ls="--", lw=0.7)
    var = [k for k in c if k.startswith("var") and any(v != 0.0 for v in c[k])]
    for k in var:
        ax[4].semilogy(t, [max(v, 1e-16) for v in c[k]], lw=0.8, label=f"$\\Sigma_{k[3:]}$")
    if not var:
        ax[4].text(0.5, 0.5, "no GP in this controller", ha="center", va="center", transform=ax[4].transAxes)
    bound = run.get("error_bound")
    if bound and bound.get("csv") and os.path.exists(os.path.join(out_dir, bound["csv"])):
        # ||e_a|| mixes the actuated coordinates' units when they differ
        ua = {unit(i) for i in range(n)}
        figure_4f(ax[5], read_columns(os.path.join(out_dir, bound["csv"])), bound,
                  unit=ua.pop() if len(ua) == 1 else "(mixed units)")
    else:
        ax[5].text(0.5, 0.5, "no bound (the run diverged)" if run.get("diverged") else "no bound",
                   ha="center", va="center", transform=ax[5].transAxes)
    if run.get("diverged") and run.get("diverge_time_s") is not None:
        for a in ax[:4]:
            a.axvline(run["diverge_time_s"], color="red", lw=0.8, label=f"diverged at {run['diverge_time_s']:.2f} s")
    titles = ["actuated coordinates and references", "unactuated coordinates and BEM estimates", "tracking errors",
              "inputs and their limits", "GP variance per channel", "error trajectory and the bound of eq. (26)",
              "$p_a = V^T q_a$ (the controller's measured $q_a$, $V$ from its $\\bar D_{ua}$), eq. (8)"]
    ylabels = ["$q_a$", "$q_u$", "error", "input", "$\\Sigma$", "$\\|\\dot e_a\\|$", "$p_a$"]
    label_panels(ax, titles, ylabels, "$\\|e_a\\|$")
    fig.suptitle(f"{run.get('robot_name', '')}: {run['label']} ({run['controller']}, nominal {run['nominal']}, "
                 f"{run['mode']}; {'diverged' if run['diverged'] else 'bounded'})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(out_dir):
    for robot, fig in (("furuta", "fig3.png"), ("leg", "fig4.png")):
        p = os.path.join(out_dir, robot, "results.json")
        if not os.path.exists(p):
            continue
        with open(p) as f:
            runs = json.load(f)["runs"]
        if robot == "furuta":
            figure_3(os.path.join(out_dir, robot), runs, os.path.join(out_dir, fig))
            with open(os.path.join(out_dir, "table_i.md"), "w") as f:
                f.write(table_i_markdown(runs))
        else:
            figure_4(os.path.join(out_dir, robot), runs, os.path.join(out_dir, fig))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results")
