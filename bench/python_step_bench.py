#!/usr/bin/python3
"""The cost of peic's Python binding per Controller.step() against the C++ step, in one run.

For each case of bench/control_bench.cpp's BM_ControlStep (the same config, the GP trained as
peic_learn --seed 1 trains it, the sensor readings of the controller's own balanced 30 s
closed-loop run, replayed with a reset when they wrap), times every one of `--calls` calls of
peic.Controller.step (time.perf_counter_ns around each call: the loop's own ~0.1 us is
included, as steady_clock's ~20 ns is in the C++ figures), then runs peic_bench's
BM_ControlStep/<case> right after on the same machine and prints both medians, the
difference (the binding's overhead per call) and the ratio.

  PYTHONPATH=build/python bench/python_step_bench.py --bench build/bench/peic_bench
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import peic

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
CASES = {"leg_peic_model": "configs/leg_peic_physical.yaml", "furuta_eic_gp": "configs/furuta_eic_gp_n1.yaml"}


def percentiles(ns):
    a = np.sort(np.asarray(ns, dtype=float)) * 1e-3
    return {q: a[int(q * (len(a) - 1))] for q in (0.5, 0.99, 0.999)}


def python_case(name, config, calls, tmp):
    gp = ""
    if "_gp" in name:
        gp = os.path.join(tmp, name + ".gpm")
        peic.learn(config, out=gp, seed=1)
    run = peic.run_closed_loop(config, gp_model=gp, duration=30)
    if run["failed"]:
        raise SystemExit(f"{name}: its closed-loop run fell ({run['fail_reason']})")
    t, q, qd = run["t"], run["q_meas"], run["qd_meas"]
    rows = [(float(t[k]), q[k], qd[k]) for k in range(len(t))]  # row views: no copy in the binding
    ctl = peic.Controller(config, gp_model=gp)
    times = []
    clock = time.perf_counter_ns
    k = 0
    for _ in range(calls):
        if k == len(rows):
            ctl.reset()
            k = 0
        tk, qk, qdk = rows[k]
        t0 = clock()
        ctl.step(tk, qk, qdk)
        times.append(clock() - t0)
        k += 1
    return percentiles(times)


def cpp_cases(bench, names):
    filt = "BM_ControlStep/(" + "|".join(names) + ")/iterations"
    with tempfile.NamedTemporaryFile(suffix=".json") as f:
        subprocess.run([bench, f"--benchmark_filter={filt}", f"--benchmark_out={f.name}",
                        "--benchmark_out_format=json"], check=True, cwd=REPO, stdout=subprocess.DEVNULL)
        out = json.load(open(f.name))
    return {b["name"].split("/")[1]: b for b in out["benchmarks"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench", default=os.path.join(REPO, "build", "bench", "peic_bench"), help="peic_bench")
    ap.add_argument("--calls", type=int, default=200000, help="timed calls per case (default 200000, as peic_bench)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated: " + ", ".join(CASES))
    a = ap.parse_args()
    names = a.cases.split(",")
    for n in names:
        if n not in CASES:
            ap.error(f"unknown case '{n}' (expected {', '.join(CASES)})")
    os.chdir(REPO)
    py = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in names:
            print(f"[python_step_bench] {n}: {a.calls} calls of peic.Controller.step ...", file=sys.stderr)
            py[n] = python_case(n, CASES[n], a.calls, tmp)
    print("[python_step_bench] peic_bench BM_ControlStep for the same cases ...", file=sys.stderr)
    cpp = cpp_cases(a.bench, names)
    print(f"GP kernels: {peic.kernel_isa()}")
    print("| case | C++ step p50 (us) | Python step p50 (us) | overhead p50 (us) | ratio | C++ p99 | Python p99 |")
    print("|---|---|---|---|---|---|---|")
    for n in names:
        c, p = cpp[n], py[n]
        print(f"| {n} | {c['p50_us']:.2f} | {p[0.5]:.2f} | {p[0.5] - c['p50_us']:.2f} | {p[0.5] / c['p50_us']:.2f} | "
              f"{c['p99_us']:.2f} | {p[0.99]:.2f} |")


if __name__ == "__main__":
    main()
