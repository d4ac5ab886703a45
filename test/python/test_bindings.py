"""import peic: the Python bindings against peic's own programs and the scikit-learn fixtures.

Run by ctest (test/python/extra.cmake) with PYTHONPATH=<build>/python, PEIC_BIN_DIR the
build's programs and PEIC_SOURCE_DIR the repository:
* GP predictions equal `peic_gp predict` (same model file) bit for bit, and with
  scikit-learn's fitted hyperparameters they equal scikit-learn's mean and latent variance
  (test/data/gp/*_sklearn.json) to 1e-12 of the output's largest value, or to 10 eps
  cond(K + noise I) where the kernel matrix's conditioning allows no better;
* `peic.fit` equals `peic_gp train` with the same options;
* `peic.run_closed_loop` equals `peic_closed_loop --csv` exactly (lockstep; the CSV's
  9 significant digits), and `Controller.step` fed the run's measured states gives its inputs;
* D(q), H(q, qd) of the paper's S^n1 are its closed form, and errors are Python exceptions
  with peic's messages.
"""
import csv
import json
import math
import os
import subprocess

import numpy as np
import pytest

import peic
import peic.programs

REPO = os.environ["PEIC_SOURCE_DIR"]
BIN = os.environ["PEIC_BIN_DIR"]
GP_DATA = os.path.join(REPO, "test", "data", "gp")


def tool(name):
    return peic.programs.find(name, BIN)


def read_csv(path):
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        rows = list(r)
    return header, rows


def columns(path, names):
    header, rows = read_csv(path)
    idx = [header.index(n) for n in names]
    return np.array([[float(row[i]) for i in idx] for row in rows])


def sklearn_case(name):
    with open(os.path.join(GP_DATA, f"{name}_sklearn.json")) as f:
        fixture = json.load(f)
    xs, ys = fixture["inputs"], [o["name"] for o in fixture["outputs"]]
    X = columns(os.path.join(GP_DATA, f"{name}_train.csv"), xs)
    Y = columns(os.path.join(GP_DATA, f"{name}_train.csv"), ys)
    Q = columns(os.path.join(GP_DATA, f"{name}_query.csv"), xs)
    return fixture, xs, ys, X, Y, Q


@pytest.mark.parametrize("case", ["sk2d", "sk3d"])
def test_sklearn_hyperparameters_give_sklearns_predictions(case):
    fixture, xs, ys, X, Y, Q = sklearn_case(case)
    hyper = [{k: o[k] for k in ("lengthscales", "signal_var", "noise_var")} for o in fixture["outputs"]]
    model = peic.fit(X, Y, hyper=hyper, optimize=False, input_names=xs, output_names=ys)
    mean, var = model.predict(Q)
    assert mean.shape == var.shape == (len(Q), len(ys))
    for c, o in enumerate(fixture["outputs"]):
        # Two independent Cholesky solves of K + noise I agree to about eps * cond(K + noise I):
        # 1e-12 where that allows it, else 10 eps cond (the a-priori bound; measured 1.8e-14 to 1.2e-11)
        d = (X[:, None, :] - X[None, :, :]) / np.array(o["lengthscales"])
        K = o["signal_var"] * np.exp(-0.5 * np.sum(d * d, axis=2)) + o["noise_var"] * np.eye(len(X))
        bound = max(1e-12, 10 * np.finfo(float).eps * np.linalg.cond(K))
        for what, want, got in (("mean", np.array(o["mean"]), mean[:, c]), ("var", np.array(o["var"]), var[:, c])):
            err = np.max(np.abs(got - want)) / np.max(np.abs(want))  # relative to the output's scale
            print(f"{case} {o['name']} {what}: {err:.2e} of max |sklearn| (bound {bound:.1e})")
            assert err <= bound, f"{case} {o['name']} {what}: error {err:.2e} of max |sklearn|, bound {bound:.1e}"


def test_fit_and_predict_equal_the_peic_gp_program(tmp_path):
    fixture, xs, ys, X, Y, Q = sklearn_case("sk2d")
    cli_model = tmp_path / "cli.gpm"
    subprocess.run([tool("peic_gp"), "train", "--data", os.path.join(GP_DATA, "sk2d_train.csv"), "--x", ",".join(xs),
                    "--y", ",".join(ys), "--out", str(cli_model), "--restarts", "2", "--seed", "3"], check=True)
    py_model = peic.fit(X, Y, restarts=2, seed=3, input_names=xs, output_names=ys)
    pred = tmp_path / "pred.csv"
    subprocess.run([tool("peic_gp"), "predict", "--model", str(cli_model), "--data",
                    os.path.join(GP_DATA, "sk2d_query.csv"), "--out", str(pred)], check=True)
    want = columns(str(pred), [f"{y}_{k}" for y in ys for k in ("mean", "var")])  # %.17g: exact
    for model in (peic.GpModel.load(str(cli_model)), py_model):
        mean, var = model.predict(Q)
        got = np.column_stack([a[:, c] for c in range(len(ys)) for a in (mean, var)])
        np.testing.assert_array_equal(got, want)
    assert [h["lengthscales"].tolist() for h in py_model.hyper] == \
        [h["lengthscales"].tolist() for h in peic.GpModel.load(str(cli_model)).hyper]


def test_save_load_and_export_header(tmp_path):
    fixture, xs, ys, X, Y, Q = sklearn_case("sk2d")
    model = peic.fit(X, Y, sparse="vfe", basis=20, restarts=1, input_names=xs, output_names=ys)
    model.save(str(tmp_path / "m.gpm"))
    again = peic.GpModel.load(str(tmp_path / "m.gpm"))
    assert (again.input_names, again.output_names, again.input_dim, again.num_outputs) == (xs, ys, 2, 2)
    for a, b in zip(model.predict(Q), again.predict(Q)):
        np.testing.assert_array_equal(a, b)
    model.export_header(str(tmp_path / "m.hpp"), namespace="my_robot_gp")
    text = (tmp_path / "m.hpp").read_text()
    assert "namespace my_robot_gp" in text
    assert json.loads(model.info_json())["n_basis"] == 20


def test_closed_loop_equals_peic_closed_loop_and_step_reproduces_it(tmp_path):
    config = os.path.join(REPO, "configs", "furuta_eic_physical.yaml")
    csv_path = tmp_path / "run.csv"
    subprocess.run([tool("peic_closed_loop"), config, "--duration", "3", "--bem-time-budget-ms", "0",
                    "--csv", str(csv_path)], check=True, capture_output=True)
    header, rows = read_csv(str(csv_path))
    run = peic.run_closed_loop(config, duration=3, bem_time_budget_ms=0)
    assert not run["failed"] and run["n"] == 1 and run["m"] == 1
    assert len(rows) == len(run["t"]) == 1200
    # every column, formatted as write_csv formats it (9 significant digits): equal strings
    series = {"q": run["q"], "qd": run["qd"], "q_meas": run["q_meas"], "qd_meas": run["qd_meas"],
              "qa_ref": run["qa_ref"], "qe": run["qe"], "u": run["u"], "var": run["var"],
              "qdd": run["qdd"], "qdd_cmd": run["qdd_cmd"]}
    fmt = lambda x: f"{x:.9g}"
    compared = 0
    for name, a in series.items():
        for i in range(a.shape[1]):
            col = header.index(f"{name}{i}")
            for k, row in enumerate(rows):
                assert row[col] == fmt(a[k, i]), f"{name}{i} at step {k}: {row[col]} != {fmt(a[k, i])}"
                compared += 1
    assert [r[0] for r in rows] == [fmt(t) for t in run["t"]]
    assert compared == 1200 * 17  # 17 columns of 2 coordinates
    # Controller.step on the states the run's controller saw gives the run's inputs
    ctl = peic.Controller(config, bem_time_budget_ms=0)
    for k in range(len(run["t"])):
        u = ctl.step(run["t"][k], run["q_meas"][k], run["qd_meas"][k])
        assert u[0] == run["u"][k, 0], f"step {k}"
    assert ctl.stats["steps"] == 1200 and ctl.bem.shape == (1,)


def test_dynamics_of_the_papers_nominal_model_and_a_urdf():
    n1 = peic.nominal_model("furuta_n1", "furuta")
    for q2 in (-0.4, 0.0, 0.7):
        q, qd = np.array([0.3, q2]), np.array([1.0, -2.0])
        c2 = math.cos(q2)
        np.testing.assert_allclose(n1.mass(q), [[0.05, -0.02 * c2], [-0.02 * c2, 0.02]], rtol=0, atol=1e-15)
        np.testing.assert_allclose(n1.bias(q, qd), [0.0, -math.sin(q2)], rtol=0, atol=1e-15)
    phys = peic.physical_model(os.path.join(REPO, "models", "furuta", "furuta.urdf"), "furuta")
    D = phys.mass(np.array([0.1, 0.2]))
    assert (phys.dof, phys.num_actuated, phys.name) == (2, 1, "furuta-physical")
    np.testing.assert_allclose(D, D.T, rtol=0, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(D) > 0)
    ctl = peic.Controller(os.path.join(REPO, "configs", "furuta_eic_physical.yaml"))
    np.testing.assert_array_equal(ctl.model.mass(np.array([0.1, 0.2])), D)  # the controller's model is that URDF's


def test_errors_are_python_exceptions_with_peics_messages(tmp_path):
    with pytest.raises(peic.FileError, match="no_such.gpm"):
        peic.GpModel.load(str(tmp_path / "no_such.gpm"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobot: furuta\ncontroler: {}\n")
    with pytest.raises(peic.FileError, match="bad.yaml"):
        peic.Controller(str(bad))
    assert issubclass(peic.FileError, peic.Error) and issubclass(peic.Error, RuntimeError)
    with pytest.raises(peic.Error, match="unknown nominal model"):
        peic.nominal_model("no_such_model", "furuta")
    n1 = peic.nominal_model("furuta_n1", "furuta")
    with pytest.raises(ValueError, match="q: expected 2 entries, got 3"):
        n1.mass(np.zeros(3))
    fixture, xs, ys, X, Y, Q = sklearn_case("sk2d")
    model = peic.fit(X[:30], Y[:30], restarts=1)
    with pytest.raises(ValueError, match="takes 2 inputs"):
        model.predict(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="rows"):
        peic.fit(X, Y[:5])
    with pytest.raises(ValueError, match="optimize=False needs hyper"):
        peic.fit(X, Y, optimize=False)
    ctl = peic.Controller(os.path.join(REPO, "configs", "furuta_eic_physical.yaml"))
    with pytest.raises(ValueError, match="qd: expected 2 entries"):
        ctl.step(0.0, np.zeros(2), np.zeros(1))


def test_the_pure_python_part_imports_without_the_compiled_module(tmp_path):
    # the source tree's package alone (peic_experiment's case): peic.launch imports, and a
    # compiled name says how to get the module instead of failing obscurely
    code = ("from peic import launch; import peic\n"
            "try:\n    peic.fit\nexcept ImportError as e:\n    print('ImportError:', e)\n")
    p = subprocess.run(["/usr/bin/python3", "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=os.path.join(REPO, "python")))
    assert p.returncode == 0, p.stderr
    assert "ImportError: peic.fit needs the compiled module peic._peic" in p.stdout
    assert "PYTHONPATH" in p.stdout


def vfe_mean(X, y, Z, Q, h):
    """Titsias' VFE predictive mean as GPflow's SGPR computes it, NumPy: L = chol(K_mm),
    A = L^-1 K_mn, B = I + A A^T / noise, mu = K_qm L^-T B^-1 A y / noise (a model fitted elsewhere)."""
    def k(P, R):
        d = (P[:, None, :] - R[None, :, :]) / np.array(h["lengthscales"])
        return h["signal_var"] * np.exp(-0.5 * np.sum(d * d, axis=2))
    L = np.linalg.cholesky(k(Z, Z))
    A = np.linalg.solve(L, k(Z, X))
    B = np.eye(len(Z)) + A @ A.T / h["noise_var"]
    return k(Q, Z) @ np.linalg.solve(L.T, np.linalg.solve(B, A @ y) / h["noise_var"])


@pytest.mark.parametrize("case", ["sk2d", "sk3d"])
def test_imported_hyperparameters_and_inducing_points(case, tmp_path):
    # peic_gp train --hyper (scikit-learn's fit) --no-optimize: scikit-learn's predictive mean to 1e-9
    fixture, xs, ys, X, Y, Q = sklearn_case(case)
    hyper = [{k: o[k] for k in ("lengthscales", "signal_var", "noise_var")} for o in fixture["outputs"]]
    (tmp_path / "hyper.json").write_text(json.dumps({"outputs": [dict(h, name=y) for h, y in zip(hyper, ys)]}))
    train = os.path.join(GP_DATA, f"{case}_train.csv")
    common = [tool("peic_gp"), "train", "--data", train, "--x", ",".join(xs), "--y", ",".join(ys),
              "--hyper", str(tmp_path / "hyper.json"), "--no-optimize"]
    subprocess.run(common + ["--out", str(tmp_path / "exact.gpm")], check=True)
    mean, _ = peic.GpModel.load(str(tmp_path / "exact.gpm")).predict(Q)
    for c, o in enumerate(fixture["outputs"]):
        err = np.max(np.abs(mean[:, c] - o["mean"])) / np.max(np.abs(o["mean"]))
        print(f"{case} {o['name']}: exact GP with scikit-learn's hyperparameters, mean {err:.1e} of max |sklearn|")
        assert err <= 1e-9
    # --inducing Z.csv (every eighth training input: cond(K_mm) <= 2.3e7 for every channel, where
    # two implementations can agree to 1e-9; X[::3] reaches 5e14): the VFE predictive mean of those
    # inducing points and hyperparameters, as another tool computes it, to 1e-9
    Z = X[::8]
    with open(tmp_path / "Z.csv", "w") as f:
        f.write(",".join(xs) + "\n" + "".join(",".join(repr(v) for v in row) + "\n" for row in Z))
    subprocess.run(common + ["--sparse", "vfe", "--inducing", str(tmp_path / "Z.csv"), "--out", str(tmp_path / "z.gpm")],
                   check=True)
    cli = peic.GpModel.load(str(tmp_path / "z.gpm"))
    py = peic.fit(X, Y, sparse="vfe", inducing=Z, hyper=hyper, optimize=False, input_names=xs, output_names=ys)
    for model in (cli, py):
        mean, _ = model.predict(Q)
        for c, h in enumerate(hyper):
            ref = vfe_mean(X - X.mean(axis=0), Y[:, c], Z - X.mean(axis=0), Q - X.mean(axis=0), h)
            err = np.max(np.abs(mean[:, c] - ref)) / np.max(np.abs(ref))
            print(f"{case} {ys[c]}: VFE with {len(Z)} imported inducing points, mean {err:.1e} of max |reference|")
            assert err <= 1e-9
    np.testing.assert_array_equal(cli.predict(Q)[0], py.predict(Q)[0])
    assert json.loads(cli.info_json())["n_basis"] == len(Z)
    p = subprocess.run(common + ["--inducing", str(tmp_path / "Z.csv"), "--out", str(tmp_path / "bad.gpm")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "--inducing needs --sparse vfe" in p.stderr, p.stderr
    with pytest.raises(ValueError, match="inducing has shape"):
        peic.fit(X, Y, sparse="vfe", inducing=Z[:, :1], hyper=hyper, optimize=False)
