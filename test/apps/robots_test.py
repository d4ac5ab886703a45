#!/usr/bin/python3
"""Robots described as data (test/data/robots/<robot>/robot.yaml, an URDF, an MJCF and the
experiment files beside them), run by the unchanged programs:

  * the physical-model EIC tracks the sinusoidal actuated reference and keeps its balance for
    the whole 20 s run;
  * the learning pipeline trains a GP on top of the robot file's rough-URDF nominal model, and
    the GP-EIC keeps its balance with smaller tracking errors than the physical-model EIC on the
    same plant, with the same gains and reference;
  * no file under src/, include/ or apps/ names either robot.

Statistics from t = 3 s (after the 2 s reference ramp), in-process closed loops (deterministic).
"""
import argparse
import csv
import math
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import unittest

from peic import programs  # PYTHONPATH: the build's package (test/apps/extra.cmake)

ARGS = None
ROBOTS = ("cartpole", "pendubot")
STATS_FROM = 3.0


def tool(name):
    return programs.find(name, ARGS.bin)


def robot_dir(robot):
    return os.path.join(ARGS.repo, "test", "data", "robots", robot)


def run_closed_loop(config, csv_path, *extra):
    # no wall-clock budget on the BEM solve: the run does not depend on how busy the host is
    p = subprocess.run([tool("peic_closed_loop"), config, "--csv", csv_path, "--repo", ARGS.repo,
                        "--bem-time-budget-ms", "0", *extra],
                       capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout + p.stderr


def errors(csv_path, n):
    """mean and std of |e_a| (actuated tracking) and |e_u| (q_u - its BEM estimate) from t = 3 s,
    the largest |q_u|, the reference amplitude and the correlation of q_a with its reference."""
    with open(csv_path) as f:
        rows = [r for r in csv.DictReader(f) if float(r["t"]) >= STATS_FROM]
    out = {"rows": len(rows)}
    ea = [abs(float(r["q0"]) - float(r["qa_ref0"])) for r in rows]
    eu = [abs(float(r[f"q{n}"]) - float(r["qe0"])) for r in rows]
    for key, v in (("ea", ea), ("eu", eu)):
        mean = sum(v) / len(v)
        out[key] = (mean, math.sqrt(sum((x - mean) ** 2 for x in v) / len(v)))
    out["qu_max"] = max(abs(float(r[f"q{n}"])) for r in rows)
    ref = [float(r["qa_ref0"]) for r in rows]
    qa = [float(r["q0"]) for r in rows]
    out["amplitude"] = max(abs(x) for x in ref)
    mr, mq = sum(ref) / len(ref), sum(qa) / len(qa)
    cov = sum((a - mr) * (b - mq) for a, b in zip(ref, qa))
    out["corr"] = cov / math.sqrt(sum((a - mr) ** 2 for a in ref) * sum((b - mq) ** 2 for b in qa))
    return out


def show(robot, what, e):
    return (f"{robot} {what}: |e_a| {e['ea'][0]:.4f} +- {e['ea'][1]:.4f}, |e_u| {e['eu'][0]:.4f} +- "
            f"{e['eu'][1]:.4f}, max |q_u| {e['qu_max']:.4f}, reference amplitude {e['amplitude']:.3f}, "
            f"corr(q_a, reference) {e['corr']:.3f}")


class RobotAsData(unittest.TestCase):
    def physical(self, robot, tmp):
        path = os.path.join(tmp, "physical.csv")
        rc, out = run_closed_loop(os.path.join(robot_dir(robot), "eic_physical.yaml"), path)
        self.assertEqual(rc, 0, out)  # bounded: no fall, no joint range left, for the whole run
        self.assertIn("bounded", out)
        self.assertIn("(20.00 s)", out)
        return errors(path, 1)

    def check_physical(self, robot):
        with tempfile.TemporaryDirectory() as tmp:
            e = self.physical(robot, tmp)
            print(show(robot, "physical-model EIC", e))
            self.assertGreater(e["rows"], 100)
            # tracks the sinusoid: follows it (correlation) within half its amplitude on average
            self.assertGreater(e["corr"], 0.9)
            self.assertLess(e["ea"][0], 0.5 * e["amplitude"])
            self.assertLess(e["qu_max"], 0.5)  # the robot files' balance limit

    def check_gp(self, robot):
        with tempfile.TemporaryDirectory() as tmp:
            base = self.physical(robot, tmp)
            model = os.path.join(tmp, f"{robot}_rough.gpm")
            config = os.path.join(robot_dir(robot), "eic_gp.yaml")
            p = subprocess.run([tool("peic_learn"), "--config", config, "--out", model, "--repo", ARGS.repo,
                                "--quiet"], capture_output=True, text=True, timeout=900)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)  # accepted by its held-out validation
            print(p.stdout.strip())
            path = os.path.join(tmp, "gp.csv")
            rc, out = run_closed_loop(config, path, "--gp-model", model)
            self.assertEqual(rc, 0, out)
            e = errors(path, 1)
            print(show(robot, "physical-model EIC", base))
            print(show(robot, "GP-EIC (rough URDF + GP)", e))
            self.assertLess(e["ea"][0], base["ea"][0])
            self.assertLess(e["eu"][0], base["eu"][0])
            self.assertLess(e["qu_max"], 0.5)

    def test_cartpole_physical_eic_tracks_and_balances_20s(self):
        self.check_physical("cartpole")

    def test_pendubot_physical_eic_tracks_and_balances_20s(self):
        self.check_physical("pendubot")

    def test_cartpole_gp_eic_beats_the_physical_model(self):
        self.check_gp("cartpole")

    def test_pendubot_gp_eic_beats_the_physical_model(self):
        self.check_gp("pendubot")

    def test_tutorial_commands_run_as_written(self):
        # docs/new-robot.md: every "$ " command of its shell blocks, from the repository root, with
        # /tmp/cartpole a fresh directory and build/apps this build's programs; each must succeed, and
        # each "  |e_" statistics line the page shows must be what the command prints: exactly for a
        # run without a GP (lockstep runs are deterministic on any x86-64 host), and for a run with a
        # GP model number by number within 20 % or one unit of the page's last digit (its GP kernels
        # are chosen for the CPU and differ by rounding, docs/results.md "GP runs: the last digit";
        # the page's timings are not compared)
        doc = pathlib.Path(ARGS.repo, "docs", "new-robot.md").read_text()
        blocks, block, fence = [], None, False
        for line in doc.splitlines():
            if line.startswith("```"):
                if fence and block is not None:
                    blocks.append("\n".join(block))
                block = [] if not fence and line == "```" else None  # an unlabelled block: shell
                fence = not fence
            elif fence and block is not None:
                block.append(line)
        with tempfile.TemporaryDirectory() as tmp:
            work = os.path.join(tmp, "cartpole")
            ran = 0
            for block in blocks:
                lines = block.splitlines()
                for k, line in enumerate(lines):
                    if not line.startswith("$ "):
                        continue
                    shown = []
                    for out in lines[k + 1:]:
                        if out.startswith("$ "):
                            break
                        shown.append(out)
                    cmd = line[2:].replace("/tmp/cartpole", work).replace("build/apps", ARGS.bin).replace(
                        "build/python", os.path.join(ARGS.bin, "..", "python"))
                    p = subprocess.run(cmd, shell=True, cwd=ARGS.repo, capture_output=True, text=True, timeout=900)
                    self.assertEqual(p.returncode, 0, f"{line}\n{p.stdout}{p.stderr}")
                    printed = (p.stdout + p.stderr).splitlines()
                    for want in shown:
                        if not want.startswith("  |e_"):
                            continue
                        if "--gp-model" not in cmd:
                            self.assertIn(want, printed, f"{line}: the page shows a line the command did not print")
                            continue
                        label = want.split("=")[0]
                        got = [x for x in printed if x.split("=")[0] == label]
                        self.assertEqual(len(got), 1, f"{line}: printed no single {label.strip()} line:\n" + "\n".join(printed))
                        nums = lambda text: re.findall(r"\d+\.\d+", text)
                        page, now = nums(want), nums(got[0])
                        self.assertEqual(len(page), len(now), f"{want}\n{got[0]}")
                        for a, b in zip(page, now):
                            unit = 10.0 ** -len(a.split(".")[1])  # one unit of the page's last digit
                            self.assertLessEqual(abs(float(b) - float(a)), max(0.20 * float(a), unit * 1.0001),
                                                 f"{line}: the page shows {want!r}, the command printed {got[0]!r}")
                        print(f"page {want.strip()!r}, here {got[0].strip()!r}")
                    ran += 1
            self.assertGreaterEqual(ran, 6)

    def test_the_papers_robots_as_data_run_as_the_built_ins(self):
        # models/<robot>/robot.yaml in place of `robot: furuta|leg`, with the experiment file's
        # plant, input limits, balance limit and encoders left to the robot file: the same run
        with tempfile.TemporaryDirectory() as tmp:
            for name, robot in (("furuta_eic_physical", "furuta"), ("leg_peic_physical", "leg")):
                text = pathlib.Path(ARGS.repo, "configs", name + ".yaml").read_text()
                data = text.replace(f"robot: {robot}\n", f"robot: {ARGS.repo}/models/{robot}/robot.yaml\n")
                data = re.sub(r"\nplant:\n(  .*\n)+", "\n", data)
                data = re.sub(r"\n(input_limits|balance_loss_limit):.*", "", data)
                data = re.sub(r"\nsensors:\n(  .*\n?)+", "\nsensors:\n  noise_std: 0.0\n  seed: 1\n", data)
                for key in ("plant:", "input_limits", "balance_loss_limit", "counts_per_rev", f"robot: {robot}\n"):
                    self.assertNotIn(key, data)
                cfg = os.path.join(tmp, name + ".yaml")
                pathlib.Path(cfg).write_text(data)
                a, b = os.path.join(tmp, name + ".builtin.csv"), os.path.join(tmp, name + ".file.csv")
                for config, path in ((os.path.join(ARGS.repo, "configs", name + ".yaml"), a), (cfg, b)):
                    rc, out = run_closed_loop(config, path, "--duration", "5")
                    self.assertEqual(rc, 0, out)
                self.assertEqual(pathlib.Path(a).read_bytes(), pathlib.Path(b).read_bytes(), name)

    def test_no_source_file_names_the_test_robots(self):
        pattern = re.compile(r"cart[-_ ]?pole|pendubot", re.IGNORECASE)
        found = []
        for top in ("src", "include", "apps"):
            for f in pathlib.Path(ARGS.repo, top).rglob("*"):
                if f.is_file():
                    for i, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
                        if pattern.search(line):
                            found.append(f"{f.relative_to(ARGS.repo)}:{i}: {line.strip()}")
        self.assertEqual(found, [], "\n".join(found))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
