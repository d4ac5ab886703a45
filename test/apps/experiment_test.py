#!/usr/bin/python3
"""Shortened reproduction of the paper's experiments (ctest label `experiment`).

Runs `peic_experiment all` with shorter runs and checks the paper's orderings:
Furuta — the GP-enhanced EIC with S^n1 beats the model-based EIC on mean |e1|
and |e2| by at least 60 % (paper: 75 % and 65 %), S^n2 stays up; leg — PEIC is
bounded with |e1| <= 0.05 and |e2| <= 0.1 rad after the settle time, plain EIC
diverges (uncontrolled p_a2). Also checks the files the issue asks for.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

ARGS = None


class Experiment(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="peic_experiment_")
        env = dict(os.environ, PEIC_BIN_DIR=ARGS.bin)
        r = subprocess.run(["/usr/bin/python3", os.path.join(ARGS.repo, "apps", "peic_experiment"), "all",
                            "--out", cls.tmp, "--duration", str(ARGS.duration)], env=env, capture_output=True,
                           text=True)
        print(r.stdout)
        if r.returncode != 0:
            print(r.stderr, file=sys.stderr)
        cls.rc = r.returncode
        cls.results = {}
        cls.labels = {}
        for robot in ("furuta", "leg"):
            p = os.path.join(cls.tmp, robot, "results.json")
            if os.path.exists(p):
                with open(p) as f:
                    runs = json.load(f)["runs"]
                cls.results[robot] = {(x["controller"], x["nominal"]): x for x in runs
                                      if x["label"] != "peic_gp_paper_gains"}
                cls.labels[robot] = {x["label"]: x for x in runs}

    def test_runner_succeeded_and_wrote_everything(self):
        self.assertEqual(self.rc, 0)
        for f in ("table_i.md", "fig3.png", "fig4.png", "furuta/results.json", "leg/results.json"):
            self.assertTrue(os.path.exists(os.path.join(self.tmp, f)), f)
        for robot, runs in self.results.items():
            for run in runs.values():
                for key in ("controller", "nominal", "mode", "rate_hz", "duration_s", "diverged", "settle_s",
                            "e_abs_mean", "e_abs_std", "e_abs_max", "deadline_misses", "step_us", "wake_latency_us",
                            "safe_stops"):
                    self.assertIn(key, run)

    def test_furuta_gp_eic_beats_model_based(self):
        runs = self.results["furuta"]
        model, n1, n2 = runs[("eic-model", "physical")], runs[("eic-gp", "n1")], runs[("eic-gp", "n2")]
        for r in (model, n1, n2):
            self.assertFalse(r["diverged"], f"{r['controller']}/{r['nominal']}: {r['diverge_reason']}")
        for k in (0, 1):
            self.assertLess(n1["e_abs_mean"][k], 0.4 * model["e_abs_mean"][k], f"|e{k + 1}|")
            self.assertLess(n2["e_abs_mean"][k], model["e_abs_mean"][k], f"|e{k + 1}|")

    def test_leg_peic_bounded_and_eic_unstable(self):
        runs = self.results["leg"]
        peic, eic = runs[("peic-gp", "leg")], runs[("eic-gp", "leg")]
        self.assertFalse(peic["diverged"], peic["diverge_reason"])
        self.assertLessEqual(peic["e_abs_max"][0], 0.05)
        self.assertLessEqual(peic["e_abs_max"][1], 0.1)
        self.assertTrue(eic["diverged"])

    def test_leg_has_a_run_with_the_papers_gains_under_the_same_conditions(self):
        runs = self.labels["leg"]
        paper, tuned = runs["peic_gp_paper_gains"], runs["peic_gp"]
        self.assertEqual((paper["controller"], paper["nominal"]), ("peic-gp", "leg"))
        self.assertEqual([g["k0"] for g in paper["gains"]["kp1"]], [15.0, 15.0])  # Sec. V
        self.assertEqual([g["k0"] for g in paper["gains"]["kp2"]], [25.0])
        self.assertEqual(paper["reference_ramp_s"], tuned["reference_ramp_s"])

    def test_leg_peic_has_an_ultimate_bound_fitted_and_checked_on_different_halves(self):
        b = self.results["leg"][("peic-gp", "leg")]["error_bound"]
        (f0, f1), (c0, c1) = b["fit_window_s"], b["check_window_s"]
        self.assertLessEqual(f1, c0)  # fitted on one window, checked on another
        self.assertGreater(b["check_samples"], 100)
        self.assertTrue(0.0 <= b["inside_check"] <= 1.0)
        self.assertGreater(b["e_bound"], 0.0)
        self.assertIn("L1", b["method"])
        self.assertTrue(os.path.exists(os.path.join(self.tmp, "leg", b["csv"])))

    def test_leg_runs_carry_the_controllers_p_a_of_eq_8(self):
        # p_a = V^T q_a with V orthogonal: |p_a| = |q_a| row by row (the controller's measured q_a)
        for key in (("peic-gp", "leg"), ("eic-gp", "leg")):
            run = self.results["leg"][key]
            with open(os.path.join(self.tmp, "leg", run["csv"])) as f:
                rows = list(csv.DictReader(f))
            self.assertGreater(len(rows), 100)
            for r in rows:
                qa = math.hypot(float(r["q_meas1"]), float(r["q_meas2"]))
                self.assertAlmostEqual(math.hypot(float(r["pa1"]), float(r["pa2"])), qa, delta=1e-9 * (1 + qa))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--duration", type=float, default=15.0)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
