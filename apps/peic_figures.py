"""Figures and Table I of the paper, from the CSVs peic_experiment writes.

Used by peic_experiment (furuta, leg, all); also runnable on an output dir:
  /usr/bin/python3 peic_figures.py OUT_DIR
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


def table_i_markdown(runs):
    """Table I as the paper lays it out, measured beside the paper's numbers."""
    order = [("eic-gp", "n1"), ("eic-gp", "n2"), ("eic-model", "physical")]
    by = {(r["controller"], r["nominal"]): r for r in runs}
    head = "| | " + " | ".join(["$S^{n1}$", "$S^{n2}$", "Model-based"]) + " |"
    lines = ["Table I — tracking errors of the rotary inverted pendulum, mean ± one standard deviation (rad), "
             "t after the reference ramp; measured in simulation (this run) and on hardware (paper).", "", head,
             "|---|---|---|---|"]
    for k, name in ((0, "\\|e1\\|"), (1, "\\|e2\\|")):
        meas, paper = [], []
        for key in order:
            r = by.get(key)
            if r is None:
                meas.append("—")
            else:
                cell = f"{r['e_abs_mean'][k]:.3f} ± {r['e_abs_std'][k]:.3f}"
                if r["diverged"]:
                    cell += f" (diverged at {r['diverge_time_s']:.1f} s)"
                meas.append(cell)
            p = PAPER_TABLE_I[key][k]
            paper.append(f"{p[0]:.3f} ± {p[1]:.3f}")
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


def leg_pa(c):
    """p_a = V^T q_a, eq. (8), with V from the SVD of the nominal Dbar_ua = [0.025 c3, 0.05 c23] (paper Sec. V)."""
    p1, p2 = [], []
    for q1, q2, q3 in zip(c["q1"], c["q2"], c["q3"]):
        d = (0.025 * math.cos(q3), 0.05 * math.cos(q2 - q3))
        nrm = math.hypot(*d) or 1.0
        v1 = (d[0] / nrm, d[1] / nrm)   # row space of Dbar_ua
        v2 = (-v1[1], v1[0])            # ker(Dbar_ua): the uncontrolled direction of EIC, eq. (12b)
        p1.append(v1[0] * q1 + v1[1] * q2)
        p2.append(v2[0] * q1 + v2[1] * q2)
    return p1, p2


def add_error_bounds(out_dir, runs, kappa=3.0):
    """Estimated ultimate bound of the external error, Lemma 1 / Fig. 4(f).

    Per actuated coordinate i the external loop is e'' = -kp e - kd e' + o,
    eq. (26), with |o| <= o_max = kappa sqrt(max Sigma_a,i) / Dbar_ii (Lemma 1,
    eq. (18), kappa = 3 standing in for the RKHS-norm term; Dbar_ii = 0.15 for
    the leg nominal; max over the run's statistics window, after the reference ramp). For a stable linear loop
    driven by any |o| <= o_max the tight worst-case bounds are
    |e| <= o_max ||h||_1 and |e'| <= o_max ||h'||_1, h the impulse response
    from o to e (the L1 norms integrated numerically); the two coordinates
    combine in quadrature into the ellipse drawn in Fig. 4(f).
    """
    import numpy as np
    for r in runs:
        if r["controller"] != "peic-gp" or not r.get("gains"):
            continue
        c = read_columns(os.path.join(out_dir, r["csv"]))
        t = np.array(c["t"])
        keep = t >= r["settle_s"]  # the run's statistics window: after its reference ramp
        if r.get("diverged") and r.get("diverge_time_s"):
            keep &= t < r["diverge_time_s"]
        e2 = ed2 = 0.0
        for i in range(2):
            kp, kd = r["gains"]["kp1"][i]["k0"], r["gains"]["kd1"][i]["k0"]
            sig = max(np.array(c[f"var{i + 1}"])[keep].max(initial=0.0), 0.0)
            o = kappa * math.sqrt(sig) / 0.15
            # impulse response of e'' + kd e' + kp e = delta: x' = A x, x(0) = (0, 1)
            A = np.array([[0.0, 1.0], [-kp, -kd]])
            w, V = np.linalg.eig(A)
            T = 40.0 / min(abs(w.real))
            ts = np.linspace(0.0, T, 200001)
            x0 = np.linalg.solve(V, np.array([0.0, 1.0]))
            h = np.real((V[:, None, :] * (x0 * np.exp(np.outer(ts, w)))[None, :, :]).sum(axis=2))
            dt = ts[1] - ts[0]
            e2 += (o * np.abs(h[0]).sum() * dt) ** 2
            ed2 += (o * np.abs(h[1]).sum() * dt) ** 2
        r["error_bound"] = {"e": math.sqrt(e2), "edot": math.sqrt(ed2), "kappa": kappa,
                            "source": f"Lemma 1, kappa = {kappa:g}, GP variance"}


def figure_4(out_dir, runs, path):
    """Fig. 4: (a) motion and (b) errors under PEIC, (c) motion under EIC, (d)/(e) p_a under PEIC/EIC, (f) error plane."""
    plt = _plt()
    by = {(r["controller"], r["nominal"]): r for r in runs}
    peic, eic = by.get(("peic-gp", "leg")), by.get(("eic-gp", "leg"))
    fig, ax = plt.subplots(3, 2, figsize=(12, 11))
    ax = ax.flatten()
    if peic:
        c = read_columns(os.path.join(out_dir, peic["csv"]))
        t = c["t"]
        for i, (name, colr) in enumerate((("\\theta_1", "tab:blue"), ("\\theta_2", "tab:orange"))):
            ax[0].plot(t, c[f"q{i + 1}"], color=colr, lw=0.9, label=f"${name}$")
            ax[0].plot(t, c[f"ref{i + 1}"], color=colr, lw=0.9, ls="--", label=f"${name}^d$")
        ax[0].plot(t, c["q3"], color="tab:green", lw=0.9, label="$\\theta_3$")
        ax[0].plot(t, c["bem1"], color="tab:green", lw=0.9, ls=":", label="BEM $\\hat\\theta_3^e$")
        ax[1].plot(t, c["e1"], lw=0.9, label="$e_1$")
        ax[1].plot(t, c["e2"], lw=0.9, label="$e_2$")
        for b, ls in ((0.05, ":"), (0.1, "--")):
            ax[1].axhline(b, color="gray", ls=ls, lw=0.8)
            ax[1].axhline(-b, color="gray", ls=ls, lw=0.8)
        p1, p2 = leg_pa(c)
        ax[3].plot(t, p1, lw=0.9, label="$p_{a1}$")
        ax[3].plot(t, p2, lw=0.9, label="$p_{a2}$")
        # (f): ||e_a|| vs ||edot_a|| with an estimated bound (the run's own ultimate bound after settling)
        ea = [math.hypot(a, b) for a, b in zip(c["e1"], c["e2"])]
        # edot_a from the true velocities minus the reference rates (finite difference of the reference)
        dt = t[1] - t[0] if len(t) > 1 else 1.0
        edot = []
        for k in range(len(t)):
            k0, k1 = max(k - 1, 0), min(k + 1, len(t) - 1)
            r1 = (c["ref1"][k1] - c["ref1"][k0]) / ((k1 - k0) * dt or 1.0)
            r2 = (c["ref2"][k1] - c["ref2"][k0]) / ((k1 - k0) * dt or 1.0)
            edot.append(math.hypot(c["qd1"][k] - r1, c["qd2"][k] - r2))
        ax[5].plot(ea, edot, lw=0.5, color="tab:blue", label="error trajectory (PEIC)")
        bound = peic.get("error_bound")
        if bound:
            th = [i * math.pi / 100 for i in range(51)]
            ax[5].plot([bound["e"] * math.cos(a) for a in th], [bound["edot"] * math.sin(a) for a in th], "k--",
                       label=f"estimated bound ({bound['source']})")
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
        p1, p2 = leg_pa(c)
        ax[4].plot(t, p1, lw=0.9, label="$p_{a1}$")
        ax[4].plot(t, p2, lw=0.9, label="$p_{a2}$ (uncontrolled)")
    titles = ["motion profiles, PEIC", "tracking errors, PEIC", "motion profiles, EIC",
              "$p_a = V^T q_a$, PEIC", "$p_a = V^T q_a$, EIC", "error trajectory, PEIC"]
    ylabels = ["angle (rad)", "error (rad)", "angle (rad)", "$p_a$ (rad)", "$p_a$ (rad)", "$\\|\\dot e_a\\|$ (rad/s)"]
    for i, a in enumerate(ax):
        a.set_title(f"({'abcdef'[i]}) {titles[i]}", loc="left", fontsize=10)
        a.set_ylabel(ylabels[i])
        a.set_xlabel("$\\|e_a\\|$ (rad)" if i == 5 else "time (s)")
        a.grid(alpha=0.3)
        if a.lines:
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle("Fig. 4 — three-link robotic leg (simulation)")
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
