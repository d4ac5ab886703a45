#!/usr/bin/python3
"""The benchmark programs beside peic_bench (bench/README.md): peic_lcm_pingpong answers and
reports in every mode, and both it and peic_gp_study follow the programs' conventions (--help,
usage errors, bad input). No timing is graded here: the figures live in the benchmarks.
Run one case: bench_programs_test.py --bin BUILD/bench --repo SRC Case.test_name
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import unittest

import cli_test  # the programs' usage-error conventions (run_usage)

ARGS = None
MODES = ("thread", "handle", "poll", "socket")


def tool(name):
    return os.path.join(ARGS.bin, name)


class Usage(unittest.TestCase):
    run_usage = cli_test.Usage.run_usage  # exit 2, one line `PROG: what (see --help)`
    check_help = cli_test.Usage.check_help  # exit 0, usage and exit statuses on stdout

    def test_help_exits_0_on_stdout(self):
        for name in ("peic_lcm_pingpong", "peic_gp_study"):
            with self.subTest(program=name):
                self.check_help(name)

    def test_bad_values_are_usage_errors(self):
        for name, args, expect in (
                ("peic_lcm_pingpong", ["--mode", "socket"], "--role"),
                ("peic_lcm_pingpong", ["--role", "ping", "--mode", "sometimes"], "--mode"),
                ("peic_lcm_pingpong", ["--role", "ping", "--mode", "poll", "--period-us", "10"], "--period-us"),
                ("peic_lcm_pingpong", ["--role", "ping", "--mode", "poll", "--duration", "nan"], "--duration"),
                ("peic_lcm_pingpong", ["--role", "ping", "--mode", "poll", "--realtime", "always"], "--realtime"),
                ("peic_gp_study", ["--out", "x"], "--config"),
                ("peic_gp_study", ["--config", "c.yaml", "--out", "x", "--active", "9"], "--active"),
                ("peic_gp_study", ["--config", "c.yaml", "--out", "x", "--basis", "64,x"], "--basis")):
            with self.subTest(program=name, args=args):
                self.assertIn(expect, self.run_usage(name, args))

    def test_bad_input_says_what_is_wrong(self):
        with tempfile.TemporaryDirectory() as tmp:
            r = subprocess.run([tool("peic_lcm_pingpong"), "--role", "ping", "--mode", "socket", "--lcm-url", "memq://",
                                "--duration", "0.1"], capture_output=True, text=True, timeout=30)
            self.assertEqual(r.returncode, 1, r.stderr)
            self.assertIn("needs a udpm://GROUP:PORT URL", r.stderr)
            cfg = os.path.join(ARGS.repo, "configs", "furuta_eic_physical.yaml")
            r = subprocess.run([tool("peic_gp_study"), "--config", cfg, "--out", os.path.join(tmp, "s")],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 1, r.stderr)
            self.assertIn("not a GP controller config", r.stderr)


class PingPong(unittest.TestCase):
    def test_every_mode_answers_and_reports_its_threads(self):
        sys.path.insert(0, os.path.join(ARGS.repo, "python"))
        from peic import launch
        for mode in MODES:
            with self.subTest(mode=mode), tempfile.TemporaryDirectory() as tmp, launch.Run(tmp) as run:
                ping_json, pong_json = os.path.join(tmp, "ping.json"), os.path.join(tmp, "pong.json")
                run.start("pong", [tool("peic_lcm_pingpong"), "--role", "pong", "--mode", mode, "--lcm-url", run.url,
                                   "--json", pong_json])
                run.start("ping", [tool("peic_lcm_pingpong"), "--role", "ping", "--mode", mode, "--lcm-url", run.url,
                                   "--json", ping_json, "--duration", "1", "--warmup", "5", "--substep-us", "500"])
                self.assertEqual(run.wait("ping", timeout=60), 0, run.children["ping"].log_tail())
                self.assertEqual(run.wait("pong", timeout=30), 0, run.children["pong"].log_tail())  # ping's end of run
                with open(ping_json) as f:
                    ping = json.load(f)
                with open(pong_json) as f:
                    pong = json.load(f)
                self.assertEqual(ping["mode"], mode)
                self.assertEqual(ping["timed"], 400)  # 1 s at 2.5 ms
                self.assertGreater(ping["answered"], 0)
                self.assertEqual(ping["lost"], ping["timed"] - ping["answered"])
                self.assertEqual(ping["round_trip_us"]["count"], ping["answered"])
                self.assertGreater(ping["round_trip_us"]["p50"], 0.0)
                self.assertGreater(pong["answered"], 0)
                # LCM's own receive thread exists except where the caller reads the socket itself
                self.assertEqual(len(pong["threads"]), {"thread": 3, "handle": 2, "poll": 2, "socket": 1}[mode])
                for t in pong["threads"]:
                    self.assertIn(t["policy"], ("other", "fifo", "rr"))
                    self.assertTrue(t["cpus"])


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    cli_test.ARGS = ARGS  # its tool() finds the programs in --bin
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
