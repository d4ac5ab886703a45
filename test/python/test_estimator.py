"""peic.GaussianProcess (the scikit-learn estimator) and peic.Plant (the plant stepped from Python).

* scikit-learn's estimator checks (sklearn.utils.estimator_checks), every one that applies;
  SKIPPED names the one left out and why;
* with a fixed kernel, the exact GP's mean, std and covariance equal GaussianProcessRegressor's
  (ConstantKernel * RBF, the noise as alpha) to 1e-9 of the output's scale; its log marginal
  likelihood too;
* clone, pickle, a Pipeline and cross-validation; SoD and VFE fits;
* a loop closed in Python with peic.Controller and peic.Plant equals peic.run_closed_loop to
  the last bit, for a robot whose model coordinates are its joints (Furuta) and one whose are
  not (leg, J != I).
"""
import os
import pickle
import warnings

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel
from sklearn.model_selection import cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import check_estimator

import peic

REPO = os.environ["PEIC_SOURCE_DIR"]
GP_DATA = os.path.join(REPO, "test", "data", "gp")

# The checks that do not apply, and why (every other check scikit-learn generates runs).
SKIPPED = {
    # the check wants n_iter_ of any estimator with a max_iter parameter; peic's fit runs Ceres'
    # L-BFGS max_iter times at most per start and output and does not report a count
    "check_non_transformer_estimators_n_iter":
        "peic's fit does not report its L-BFGS iteration count (max_iter bounds each start of each output)",
}


def data(n=80, seed=0, outputs=1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, (n, 2))
    Y = np.column_stack([np.sin(X[:, 0]) * np.cos(X[:, 1]), 0.5 * X[:, 0] ** 2 - 0.2 * X[:, 1]][:outputs])
    Y = Y + 0.05 * rng.standard_normal(Y.shape)
    return X, (Y[:, 0] if outputs == 1 else Y)


def test_scikit_learn_estimator_checks():
    ran, failed = [], {}
    for est, check in check_estimator(peic.GaussianProcess(), generate_only=True):
        name = getattr(check, "func", check).__name__
        if name in SKIPPED:
            continue
        ran.append(name)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                check(est)
        except Exception as e:  # noqa: BLE001 (a check's own assertion or error)
            failed[name] = f"{type(e).__name__}: {e}"
    print(f"{len(set(ran))} checks ran, {len(failed)} failed; skipped: {SKIPPED}")
    assert len(set(ran)) >= 35, sorted(set(ran))  # scikit-learn 1.2 generates 40 for a regressor
    assert not failed, failed


def fixture(name):
    import json
    with open(os.path.join(GP_DATA, f"{name}_sklearn.json")) as f:
        fx = json.load(f)
    def cols(path, names):
        with open(path) as f:
            header = f.readline().strip().split(",")
            rows = [[float(v) for v in line.split(",")] for line in f if line.strip()]
        return np.array(rows)[:, [header.index(n) for n in names]]
    ys = [o["name"] for o in fx["outputs"]]
    X = cols(os.path.join(GP_DATA, f"{name}_train.csv"), fx["inputs"])
    Y = cols(os.path.join(GP_DATA, f"{name}_train.csv"), ys)
    Q = cols(os.path.join(GP_DATA, f"{name}_query.csv"), fx["inputs"])
    return fx, X, Y, Q


@pytest.mark.parametrize("case", ["sk2d", "sk3d", "random"])
def test_exact_gp_equals_gaussian_process_regressor_with_the_same_kernel(case):
    if case == "random":
        X, y = data(120, seed=3)
        Q = np.random.default_rng(4).uniform(-2.5, 2.5, (50, 2))
        outputs = [(y, {"lengthscales": [0.8, 1.3], "signal_var": 0.7, "noise_var": 0.01})]
    else:
        fx, X, Y, Q = fixture(case)  # scikit-learn's fitted hyperparameters of each output
        outputs = [(Y[:, c], o) for c, o in enumerate(fx["outputs"])]
    for y, h in outputs:
        ours = peic.GaussianProcess(lengthscales=h["lengthscales"], signal_var=h["signal_var"],
                                    noise_var=h["noise_var"], optimize=False).fit(X, y)
        kernel = ConstantKernel(h["signal_var"], "fixed") * RBF(h["lengthscales"], "fixed")
        theirs = GaussianProcessRegressor(kernel, alpha=h["noise_var"], optimizer=None).fit(X, y)
        m, s = ours.predict(Q, return_std=True)
        m2, s2 = theirs.predict(Q, return_std=True)
        _, c = ours.predict(Q, return_cov=True)
        _, c2 = theirs.predict(Q, return_cov=True)
        scale = np.max(np.abs(m2))
        err = {"mean": np.max(np.abs(m - m2)) / scale, "std": np.max(np.abs(s - s2)) / max(np.max(s2), 1e-300),
               "cov": np.max(np.abs(c - c2)) / np.max(np.abs(c2))}
        lml, lml2 = ours.log_marginal_likelihood(), theirs.log_marginal_likelihood()
        print(f"{case}: relative to scikit-learn's scale: " + ", ".join(f"{k} {v:.1e}" for k, v in err.items())
              + f"; log marginal likelihood {lml:.10g} vs {lml2:.10g}")
        assert max(err.values()) <= 1e-9, err
        assert abs(lml - lml2) <= 1e-9 * abs(lml2)


def test_clone_pickle_pipeline_and_cross_validation():
    X, y = data(100, seed=5)
    gp = peic.GaussianProcess(restarts=2, random_state=3).fit(X, y)
    assert clone(gp).get_params() == gp.get_params()
    assert not hasattr(clone(gp), "model_")
    again = pickle.loads(pickle.dumps(gp))
    np.testing.assert_array_equal(again.predict(X[:10]), gp.predict(X[:10]))
    gp.set_params(sparse="vfe", n_basis=30)
    assert gp.get_params()["n_basis"] == 30
    scores = cross_val_score(make_pipeline(StandardScaler(), peic.GaussianProcess(restarts=1)), X, y, cv=4)
    print("4-fold R^2 of StandardScaler + GaussianProcess:", np.round(scores, 4))
    assert np.all(scores > 0.9)


@pytest.mark.parametrize("sparse", ["sod", "vfe"])
def test_sparse_fits_and_two_outputs(sparse):
    X, Y = data(300, seed=6, outputs=2)
    Xq, Yq = data(100, seed=7, outputs=2)
    gp = peic.GaussianProcess(sparse=sparse, n_basis=40, restarts=1).fit(X, Y)
    mean, std = gp.predict(Xq, return_std=True)
    assert mean.shape == std.shape == (100, 2) and np.all(std >= 0)
    # at most M (SoD's greedy selection stops once the rest adds no variance)
    assert all(1 <= b <= 40 for b in gp.model_.num_basis) and gp.model_.sparse == sparse
    print(f"{sparse}, {gp.model_.num_basis} of 300 points: R^2 {gp.score(Xq, Yq):.4f}")
    assert gp.score(Xq, Yq) > 0.95


def test_bad_parameters_say_what_is_wrong():
    X, y = data(30)
    with pytest.raises(ValueError, match="sparse must be one of none, sod, vfe"):
        peic.GaussianProcess(sparse="fitc").fit(X, y)
    with pytest.raises(ValueError, match="optimize=False needs lengthscales, signal_var and noise_var"):
        peic.GaussianProcess(optimize=False).fit(X, y)
    with pytest.raises(ValueError, match="together"):
        peic.GaussianProcess(lengthscales=1.0).fit(X, y)
    with pytest.raises(NotImplementedError, match="fitted hyperparameters"):
        peic.GaussianProcess().fit(X, y).log_marginal_likelihood(theta=np.zeros(4))


def python_loop(config, duration):
    """The loop of run_closed_loop, closed in Python: sense, step the controller, hold u a period."""
    plant = peic.Plant(config)
    ctl = peic.Controller(config, bem_time_budget_ms=0)
    obs = plant.reset()
    rows = {k: [] for k in ("t", "q", "q_meas", "qd_meas", "u", "qe")}
    for _ in range(int(round(duration * plant.rate_hz))):
        u = ctl.step(obs.t, obs.q, obs.qd)  # what the robot's sensors give, nothing else
        for k, v in (("t", obs.t), ("q", obs.q_true), ("q_meas", obs.q), ("qd_meas", obs.qd), ("u", u),
                     ("qe", ctl.bem)):
            rows[k].append(v)
        obs = plant.step(u)
        if obs.failed:
            break
    return {k: np.array(v) for k, v in rows.items()}, obs


@pytest.mark.parametrize("config", ["furuta_eic_physical.yaml", "leg_peic_physical.yaml"])
def test_a_loop_closed_in_python_equals_run_closed_loop(config):
    path = os.path.join(REPO, "configs", config)
    ref = peic.run_closed_loop(path, duration=4, bem_time_budget_ms=0)
    got, last = python_loop(path, 4)
    assert not ref["failed"] and not last.failed
    for k in ("t", "q", "q_meas", "qd_meas", "u", "qe"):
        a = got[k].reshape(ref[k].shape)
        np.testing.assert_array_equal(a, ref[k], err_msg=k)  # to the last bit
    print(f"{config}: {len(got['t'])} periods, every sample equal")


def test_plant_of_a_robot_file_and_bad_input():
    robot = os.path.join(REPO, "test", "data", "robots", "cartpole", "robot.yaml")
    with pytest.raises(ValueError, match="rate_hz: a robot file needs the control rate"):
        peic.Plant(robot)
    plant = peic.Plant(robot, rate_hz=200)
    assert (plant.n, plant.m, plant.rate_hz) == (1, 1, 200)
    obs = plant.reset()
    assert obs.t == 0 and obs.q.shape == (2,)
    obs = plant.step(np.array([1.0]))
    assert obs.t == 0.005 and obs.q_true[0] > 0  # pushed the cart forward
    with pytest.raises(ValueError, match="u: expected 1 entries, got 2"):
        plant.step(np.zeros(2))
    with pytest.raises(ValueError, match="rate_hz: an experiment file gives its rate"):
        peic.Plant(os.path.join(REPO, "configs", "furuta_eic_physical.yaml"), rate_hz=100)
    with pytest.raises(peic.FileError, match="no_such.yaml"):
        peic.Plant(os.path.join(REPO, "no_such.yaml"))
