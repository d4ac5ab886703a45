#!/usr/bin/python3
"""Prediction time of peic.GaussianProcess against scikit-learn's GaussianProcessRegressor, one run.

The same data, the same fixed kernel (ConstantKernel * RBF, the noise as alpha: both give the
same mean and latent std, test/python/test_estimator.py), exact GPs of N training points in 2
inputs. For each N, each is timed --repeats times (medians) on a batch of --rows query rows
(predict with return_std) and on single rows (the controller's case: one query per call, mean
only), with a floor of the batch measured in the same run: the mean alone in NumPy, K(Q, X) @ alpha
with the squared distances from one BLAS product (no variance). Prints the medians and the ratios scikit-learn / peic.

  PYTHONPATH=build/python bench/python_gp_bench.py [--sizes 200,1000] [--rows 1000] [--repeats 21]
"""
import argparse
import time

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

import peic


def median_s(f, repeats):
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return float(np.median(t))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="200,1000")
    ap.add_argument("--rows", type=int, default=1000)
    ap.add_argument("--single", type=int, default=200, help="single-row calls per repeat")
    ap.add_argument("--repeats", type=int, default=21)
    a = ap.parse_args()
    ls, sf2, noise = [0.9, 1.6], 0.6, 0.0025
    rng = np.random.default_rng(0)
    Q = rng.uniform(-3.5, 3.5, (a.rows, 2))
    print(f"peic {peic.__version__} (GP kernels: {peic.kernel_isa()}); {a.repeats} repeats, medians")
    print("N | batch of %d rows with std: peic, scikit-learn, ratio; floor K@alpha | single rows (mean): peic, "
          "scikit-learn, ratio" % a.rows)
    for n in (int(s) for s in a.sizes.split(",")):
        X = rng.uniform(-3, 3, (n, 2))
        y = np.sin(X[:, 0]) * np.cos(0.5 * X[:, 1]) + 0.05 * rng.standard_normal(n)
        ours = peic.GaussianProcess(lengthscales=ls, signal_var=sf2, noise_var=noise, optimize=False).fit(X, y)
        theirs = GaussianProcessRegressor(ConstantKernel(sf2, "fixed") * RBF(ls, "fixed"), alpha=noise,
                                          optimizer=None).fit(X, y)
        alpha = theirs.alpha_
        W = 1.0 / np.array(ls)

        Xw = X * W
        xx = np.sum(Xw * Xw, axis=1)

        def floor():  # squared distances through one matrix product (BLAS), as scikit-learn's cdist is not
            Qw = Q * W
            d2 = np.sum(Qw * Qw, axis=1)[:, None] + xx[None, :] - 2.0 * Qw @ Xw.T
            return (sf2 * np.exp(-0.5 * d2)) @ alpha

        tb_o = median_s(lambda: ours.predict(Q, return_std=True), a.repeats)
        tb_s = median_s(lambda: theirs.predict(Q, return_std=True), a.repeats)
        tb_f = median_s(floor, a.repeats)
        rows = [Q[i:i + 1] for i in range(a.single)]
        ts_o = median_s(lambda: [ours.predict(r) for r in rows], a.repeats) / a.single
        ts_s = median_s(lambda: [theirs.predict(r) for r in rows], a.repeats) / a.single
        print(f"{n} | {1e3 * tb_o:.2f} ms, {1e3 * tb_s:.2f} ms, {tb_s / tb_o:.1f}x; floor {1e3 * tb_f:.2f} ms | "
              f"{1e6 * ts_o:.1f} us, {1e6 * ts_s:.1f} us, {ts_s / ts_o:.1f}x")


if __name__ == "__main__":
    main()
