#!/usr/bin/python3
"""Reference fixtures for the peic GP tests, made with scikit-learn.

Run with Debian's interpreter (python3-sklearn, python3-numpy):
    /usr/bin/python3 scripts/make_gp_fixtures.py
It writes, under test/data/gp/, for each small dataset NAME:
    NAME_train.csv   inputs and targets (header row)
    NAME_query.csv   query inputs
    NAME_sklearn.json  per output: sklearn's optimized hyperparameters
        (ConstantKernel * RBF(length_scale=[...]) + WhiteKernel, alpha=0, zero mean),
        its log marginal likelihood, and mean / latent variance (without the white
        noise) at the query points with those hyperparameters.
The tests read these committed files; ctest does not need scikit-learn.
"""
import json
import os

import numpy as np
import sklearn
from scipy.linalg import solve_triangular
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "test", "data", "gp")


def write_csv(path, names, data):
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in data:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


def reference(X, y, Xq, nx, seed):
    kernel = (ConstantKernel(1.0, (1e-6, 1e6)) * RBF(length_scale=[1.0] * nx, length_scale_bounds=(1e-4, 1e4))
              + WhiteKernel(1e-2, (1e-8, 1e4)))
    gpr = GaussianProcessRegressor(kernel=kernel, alpha=0.0, normalize_y=False, n_restarts_optimizer=8,
                                   random_state=seed)
    gpr.fit(X, y)
    k = gpr.kernel_
    sf2 = float(k.k1.k1.constant_value)
    ls = [float(v) for v in np.atleast_1d(k.k1.k2.length_scale)]
    noise = float(k.k2.noise_level)
    mean = gpr.predict(Xq)
    # latent variance: k1(x*, x*) - v^T v with sklearn's own Cholesky factor L_
    Ks = k.k1(Xq, gpr.X_train_)
    v = solve_triangular(gpr.L_, Ks.T, lower=True)
    var = k.k1.diag(Xq) - np.einsum("ij,ij->j", v, v)
    return {
        "lengthscales": ls, "signal_var": sf2, "noise_var": noise,
        "log_marginal_likelihood": float(gpr.log_marginal_likelihood_value_),
        "mean": [float(m) for m in mean], "var": [float(s) for s in var],
    }


def dataset(name, X, Y, Xq, xnames, ynames, seed):
    write_csv(os.path.join(OUT, name + "_train.csv"), xnames + ynames, np.hstack([X, Y]))
    write_csv(os.path.join(OUT, name + "_query.csv"), xnames, Xq)
    outs = []
    for j, yn in enumerate(ynames):
        r = reference(X, Y[:, j], Xq, X.shape[1], seed)
        r["name"] = yn
        outs.append(r)
    with open(os.path.join(OUT, name + "_sklearn.json"), "w") as f:
        json.dump({"sklearn_version": sklearn.__version__, "inputs": xnames, "outputs": outs}, f, indent=1)
    print(name, [(o["name"], o["log_marginal_likelihood"]) for o in outs])


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(42)
    # 2 inputs, 2 outputs (like H_a^e, H_u^e), different scales per input
    X = np.column_stack([rng.uniform(-2, 2, 60), rng.uniform(-5, 5, 60)])
    Y = np.column_stack([np.sin(1.3 * X[:, 0]) * np.cos(0.4 * X[:, 1]) + 0.05 * rng.standard_normal(60),
                         0.5 * X[:, 0] ** 2 - 0.2 * X[:, 1] + 0.1 * rng.standard_normal(60)])
    Xq = np.column_stack([rng.uniform(-2.5, 2.5, 30), rng.uniform(-6, 6, 30)])
    dataset("sk2d", X, Y, Xq, ["q", "qd"], ["ha", "hu"], 0)
    # 3 inputs, 1 output, offset inputs and a non-zero-mean target
    X = np.column_stack([rng.uniform(0, 1, 80), rng.uniform(10, 12, 80), rng.uniform(-1, 1, 80)])
    y = 2.0 + np.exp(-X[:, 0]) * np.sin(3 * (X[:, 1] - 11)) + 0.3 * X[:, 2] + 0.02 * rng.standard_normal(80)
    Xq = np.column_stack([rng.uniform(0, 1, 25), rng.uniform(10, 12, 25), rng.uniform(-1, 1, 25)])
    dataset("sk3d", X, y[:, None], Xq, ["a", "b", "c"], ["f"], 1)


if __name__ == "__main__":
    main()
