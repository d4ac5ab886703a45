"""peic_learn --from-log: a run recorded through LCM (peic's own lcm-logger file) and the same
run collected in-process give the same training set and so the same GP model; a robot's CSV
with a gap or a missing column is refused with the reason.

The run is configs/furuta_eic_physical.yaml in lockstep (deterministic), 30 s: through LCM
by peic_experiment run (peic_plant + peic_controller; the plant's --state-log), in-process by
peic.run_closed_loop, written as the CSV a robot's logger would give (t, q, qd, u in joint
coordinates, full precision). Both are trained with configs/furuta_eic_gp_n1.yaml's
nominal model and learning settings.
"""
import os
import subprocess

import numpy as np
import pytest

import peic

REPO = os.environ["PEIC_SOURCE_DIR"]
BIN = os.environ["PEIC_BIN_DIR"]
RUN = os.path.join(REPO, "configs", "furuta_eic_physical.yaml")
LEARN = os.path.join(REPO, "configs", "furuta_eic_gp_n1.yaml")


def learn(log, out, *extra):
    return subprocess.run([os.path.join(BIN, "peic_learn"), "--config", LEARN, "--from-log", str(log), "--out", str(out),
                           "--repo", REPO, *extra], capture_output=True, text=True, timeout=600)


def write_csv(path, run, rows=None, drop=()):
    rows = range(len(run["t"])) if rows is None else rows
    cols = ["t", "q1", "q2", "qd1", "qd2", "u1"]
    with open(path, "w") as f:
        f.write(",".join(c for c in cols if c not in drop) + "\n")
        for k in rows:  # the Furuta's joints are its model coordinates (J = I)
            vals = {"t": run["t"][k], "q1": run["q_meas"][k, 0], "q2": run["q_meas"][k, 1],
                    "qd1": run["qd_meas"][k, 0], "qd2": run["qd_meas"][k, 1], "u1": run["u"][k, 0]}
            f.write(",".join(repr(float(vals[c])) for c in cols if c not in drop) + "\n")


def test_an_lcm_log_and_the_in_process_run_give_the_same_model(tmp_path):
    env = dict(os.environ, PEIC_BIN_DIR=BIN)
    p = subprocess.run(["/usr/bin/python3", os.path.join(REPO, "apps", "peic_experiment"), "run", RUN,
                        "--out", str(tmp_path / "lcm")], env=env, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    # the plant's own record of every state it sent (peic_plant --state-log): complete by
    # construction, where the lcm-logger beside the run is a best-effort UDP listener
    lcmlog = tmp_path / "lcm" / "furuta_eic_physical.states.lcmlog"
    run = peic.run_closed_loop(RUN, bem_time_budget_ms=0)
    assert not run["failed"]
    write_csv(tmp_path / "inproc.csv", run)
    # a run without excitation: the pole channel's held-out error is 0.56 of its target (the
    # config's bound 0.5 would refuse both fits alike); 0.8 lets the two models be compared
    bounds = ("--max-validation-error", "0.25,0.8")
    a = learn(lcmlog, tmp_path / "lcm.gpm", *bounds)
    b = learn(tmp_path / "inproc.csv", tmp_path / "inproc.gpm", *bounds)
    assert a.returncode == 0, a.stderr
    assert b.returncode == 0, b.stderr
    print(a.stderr.splitlines()[0])
    ma, mb = peic.GpModel.load(str(tmp_path / "lcm.gpm")), peic.GpModel.load(str(tmp_path / "inproc.gpm"))
    for ha, hb in zip(ma.hyper, mb.hyper):
        np.testing.assert_array_equal(ha["lengthscales"], hb["lengthscales"])
        assert (ha["signal_var"], ha["noise_var"]) == (hb["signal_var"], hb["noise_var"])
    X = np.column_stack([run["q_meas"], run["qd_meas"], run["qdd_cmd"]])[::50]
    for ya, yb in zip(ma.predict(X), mb.predict(X)):
        np.testing.assert_array_equal(ya, yb)


def test_a_csv_with_a_gap_or_a_missing_column_is_refused(tmp_path):
    run = peic.run_closed_loop(RUN, duration=25, bem_time_budget_ms=0)
    K = len(run["t"])
    write_csv(tmp_path / "gap.csv", run, rows=[k for k in range(K) if k != 4000])
    p = learn(tmp_path / "gap.csv", tmp_path / "x.gpm")
    assert p.returncode == 1 and "samples 3999 and 4000 are 0.005 s apart" in p.stderr, p.stderr
    write_csv(tmp_path / "no_u.csv", run, drop=("u1",))
    p = learn(tmp_path / "no_u.csv", tmp_path / "x.gpm")
    assert p.returncode == 1 and "no_u.csv" in p.stderr and "u1" in p.stderr, p.stderr
    write_csv(tmp_path / "half_qd.csv", run, drop=("qd2",))
    p = learn(tmp_path / "half_qd.csv", tmp_path / "x.gpm")
    assert p.returncode == 1 and "1 of the 2 velocity columns" in p.stderr, p.stderr
    assert not (tmp_path / "x.gpm").exists()
