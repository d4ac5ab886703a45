#!/usr/bin/python3
"""The programs' command lines (CLI11), their JSON files (nlohmann-json), the
readiness file and the end of a run (ctest label integration).

Run one case: cli_test.py --bin BUILD/apps --repo SRC Case.test_name
"""

import argparse
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

from peic import programs as peic_programs  # PYTHONPATH: the build's package (test/apps/extra.cmake)

ARGS = None
END_OF_RUN = "the plant ended the run"


def tool(name):
    return peic_programs.find(name, ARGS.bin)


def config(name):
    return os.path.join(ARGS.repo, "configs", name)


GROUP = "239.255.76.67"


def free_port():
    """A UDP port for a private LCM URL (parallel tests never cross-talk)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("", 0))
        return s.getsockname()[1]


def lcm_url(port):
    return f"udpm://{GROUP}:{port}?ttl=0&recv_buf_size=2097152"


def strict_json(text):
    """json.loads that refuses NaN and Infinity (not JSON)."""
    return json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))


def read_strict(path):
    with open(path) as f:
        return strict_json(f.read())


def wait_for_file(path, proc, timeout=30.0):
    """Waits until path exists (a --ready-file); fails when proc exits first."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(path):
            return
        if proc.poll() is not None:
            raise AssertionError(f"{proc.args[0]} exited with {proc.returncode} before writing {path}")
        time.sleep(0.01)
    raise AssertionError(f"{path} did not appear within {timeout:g} s")


def stop(proc, timeout=10):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def lockstep_run(tmp, cfg, duration, controller_args=(), plant_args=()):
    """Controller (--trigger state) and plant (--lockstep) on a private URL, the controller
    waited for through its --ready-file. Returns (plant rc, controller rc, files)."""
    url = lcm_url(free_port())
    files = {k: os.path.join(tmp, k) for k in ("ctl.json", "plant.json", "ctl.ready", "ctl.err", "plant.err")}
    with open(files["ctl.err"], "w") as cerr, open(files["plant.err"], "w") as perr:
        ctl = subprocess.Popen([tool("peic_controller"), "--config", cfg, "--lcm-url", url, "--trigger", "state",
                                "--realtime", "ignore", "--repo", ARGS.repo, "--results", files["ctl.json"],
                                "--ready-file", files["ctl.ready"]] + list(controller_args),
                               stdout=cerr, stderr=cerr)
        try:
            wait_for_file(files["ctl.ready"], ctl)
            plant_rc = subprocess.run([tool("peic_plant"), "--config", cfg, "--lcm-url", url, "--lockstep",
                                       "--duration", str(duration), "--repo", ARGS.repo,
                                       "--summary", files["plant.json"]] + list(plant_args),
                                      stdout=perr, stderr=perr, timeout=120).returncode
            ctl_rc = ctl.wait(timeout=10)
        finally:
            stop(ctl)
    return plant_rc, ctl_rc, files


def text(path):
    with open(path) as f:
        return f.read()


class LcmLog(unittest.TestCase):
    def test_summary_flag_before_or_after_the_log(self):
        """--summary is a flag: before or after LOGFILE, the same summary."""
        with tempfile.TemporaryDirectory() as tmp:
            log = os.path.join(tmp, "states.lcmlog")  # the plant's own record: every state it published
            plant_rc, ctl_rc, files = lockstep_run(tmp, config("furuta_eic_physical.yaml"), 0.2,
                                                   plant_args=["--state-log", log])
            self.assertEqual(plant_rc, 0, text(files["plant.err"]))
            before = subprocess.run([tool("peic_lcm_log"), "--summary", log], capture_output=True, text=True,
                                    timeout=30)
            after = subprocess.run([tool("peic_lcm_log"), log, "--summary"], capture_output=True, text=True,
                                   timeout=30)
            self.assertEqual(before.returncode, 0, before.stderr)
            self.assertEqual(after.returncode, 0, after.stderr)
            self.assertRegex(before.stdout, r"PEIC_STATE: \d+ events, \d+ decoded, 0 malformed")
            self.assertEqual(before.stdout, after.stdout)


def programs(tmp):
    """Each program with arguments it would accept as far as the parser goes."""
    cfg = config("furuta_eic_physical.yaml")
    urdf = os.path.join(ARGS.repo, "models", "leg", "leg.urdf")
    log = os.path.join(tmp, "none.lcm")
    return {
        "peic_gp": (["train", "--data", "a.csv", "--x", "a", "--y", "b", "--out", os.path.join(tmp, "m.gpm")],
                    "--seed", "2"),
        "peic_closed_loop": ([cfg], "--duration", "1"),
        "peic_model_info": (["--urdf", urdf], "--tolerance", "0.1"),
        "peic_plant": (["--config", cfg], "--duration", "1"),
        "peic_controller": (["--config", cfg], "--grace-s", "1"),
        "peic_learn": (["--config", config("furuta_eic_gp_n1.yaml")], "--seed", "2"),
        "peic_design": ([cfg], "--variants", "2"),
        "peic_lcm_log": ([log], "--channel", "PEIC_STATE"),
        "peic_lcm_inject": (["--channel", "PEIC_STATE", "--kind", "garbage"], "--count", "1"),
        "peic_error_bound": (["--config", cfg, "--run", os.path.join(tmp, "run.csv")], "--eta", "0.9"),
        "peic_replay": ([tmp], "--fps", "10"),
        "peic_lcm_fault_proxy": (["--plant-url", "udpm://239.255.76.67:7601?ttl=0",
                                  "--controller-url", "udpm://239.255.76.67:7602?ttl=0"], "--drop", "0.1"),
    }


class Usage(unittest.TestCase):
    def run_usage(self, name, args):
        r = subprocess.run([tool(name)] + args, capture_output=True, text=True, timeout=60)
        lines = r.stderr.splitlines()
        self.assertEqual(r.returncode, 2, f"{name} {args}: {r.stderr}")
        self.assertEqual(len(lines), 1, f"{name} {args}: {r.stderr}")
        self.assertTrue(lines[0].startswith(name), lines[0])
        self.assertTrue(lines[0].endswith("(see --help)"), lines[0])
        return lines[0]

    def test_repeated_single_value_option_is_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            for name, (args, option, value) in programs(tmp).items():
                with self.subTest(program=name):
                    line = self.run_usage(name, args + [option, value, option, value])
                    self.assertIn(option, line)
                    self.assertIn("given 2 times", line)

    def test_unknown_option_is_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            for name, (args, _, _) in programs(tmp).items():
                with self.subTest(program=name):
                    sub = ["train"] if name == "peic_gp" else []
                    line = self.run_usage(name, sub + ["--no-such-option", "1"])
                    self.assertIn("unknown option --no-such-option", line)

    def check_help(self, name):
        """--help: the usage and the exit statuses on stdout, nothing on stderr, exit 0."""
        r = subprocess.run([tool(name), "--help"], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stderr, "")
        self.assertIn("sage", r.stdout)
        self.assertIn("xit status", r.stdout)
        return r.stdout

    def test_help_exits_0_on_stdout(self):
        with tempfile.TemporaryDirectory() as tmp:
            for name in programs(tmp):
                with self.subTest(program=name):
                    out = self.check_help(name)
                    if name in ("peic_plant", "peic_controller", "peic_lcm_fault_proxy"):
                        self.assertIn("--ready-file", out)

    def test_every_program_takes_quiet_and_verbose(self):
        # the C++ programs (cli::App) and the Python ones (peic.progress) alike
        scripts = [[sys.executable, os.path.join(ARGS.repo, *p)] for p in
                   (("apps", "peic_experiment"), ("scripts", "soak"), ("scripts", "plant-sweep"), ("scripts", "envelope"),
                    ("bench", "loop"))]
        with tempfile.TemporaryDirectory() as tmp:
            commands = [[tool(name)] for name in programs(tmp)] + scripts + [[os.path.join(ARGS.repo, "scripts",
                                                                                          "stall-sweep")]]
        for cmd in commands:
            with self.subTest(program=cmd[-1]):
                sub = ["run"] if cmd[-1].endswith("peic_experiment") else []  # its commands take them
                r = subprocess.run(cmd + sub + ["--help"], capture_output=True, text=True, timeout=60)
                self.assertEqual(r.returncode, 0, r.stderr)
                for flag in ("-q", "--quiet", "-v", "--verbose"):
                    self.assertIn(flag, r.stdout)
        line = self.run_usage("peic_plant", ["--config", config("furuta_eic_physical.yaml"), "-q", "-v"])
        self.assertIn("excludes", line)
        r = subprocess.run(scripts[0] + ["run", config("furuta_eic_physical.yaml"), "-q", "-v"], capture_output=True,
                           text=True, timeout=60)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("not allowed with argument", r.stderr)
        # real runs: errors only with -q, progress and summary lines without, the details with -v
        with tempfile.TemporaryDirectory() as tmp:
            out = {}
            for flag in ("-q", None, "-v"):
                r = subprocess.run(scripts[0] + ["run", config("furuta_eic_physical.yaml"), "--duration", "4",
                                                 "--out", tmp] + ([flag] if flag else []),
                                   capture_output=True, text=True, timeout=120)
                self.assertEqual(r.returncode, 0, r.stderr)
                out[flag] = r.stdout + r.stderr
            self.assertEqual(out["-q"], "")
            self.assertIn("LCM URL", out[None])
            self.assertNotIn("peic_controller --config", out[None])
            self.assertIn("peic_controller --config", out["-v"])
            bound = [tool("peic_error_bound"), "--config", config("furuta_eic_physical.yaml"), "--run",
                     os.path.join(tmp, "furuta_eic_physical.csv"), "--settle", "0", "--out",
                     os.path.join(tmp, "b.json"), "--out-csv", os.path.join(tmp, "b.csv")]
            train = [tool("peic_gp"), "train", "--data", os.path.join(ARGS.repo, "test", "data", "gp", "sk2d_train.csv"),
                     "--x", "q,qd", "--y", "ha", "--out", os.path.join(tmp, "m.gpm"), "--restarts", "1"]
            for cmd, flag, printed in ((bound, "-q", False), (bound, None, True), (train, None, False),
                                       (train, "-v", True)):
                r = subprocess.run(cmd + ([flag] if flag else []), capture_output=True, text=True, timeout=120)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertEqual(bool(r.stdout + r.stderr), printed, f"{cmd[0]} {flag}: {r.stdout}{r.stderr}")

    def test_excluded_and_checked_values_are_usage_errors(self):
        cfg = config("furuta_eic_physical.yaml")
        for name, args, expect in (
                ("peic_plant", ["--config", cfg, "--lockstep", "--realtime"], "excludes"),
                ("peic_plant", ["--config", cfg, "--stall-ms", "0"], "--stall-ms"),
                ("peic_controller", ["--config", cfg, "--progress-s", "-1"], "--progress-s"),
                ("peic_controller", ["--config", cfg, "--trigger", "sometimes"], "--trigger"),
                ("peic_learn", ["--config", cfg, "--duration", "nan"], "--duration"),
                ("peic_learn", ["--config", config("furuta_eic_gp_n1.yaml"), "--max-validation-error", "-1"],
                 "--max-validation-error: each bound must be finite and >= 0"),
                ("peic_learn", ["--config", config("furuta_eic_gp_n1.yaml"), "--max-validation-error", "0.1,0.2,0.3"],
                 "--max-validation-error: expected one value or 2"),
                ("peic_learn", ["--config", cfg, "--fit-attempts", "0"], "--fit-attempts"),
                ("peic_learn", ["--config", cfg, "--rounds", "0"], "--rounds"),
                ("peic_learn", ["--config", cfg, "--episodes", "0"], "--episodes"),
                ("peic_design", [cfg, "--spread", "nan"], "--spread"),
                ("peic_design", [cfg, "--variants", "-1"], "--variants"),
                ("peic_design", [cfg, "--law", "pid"], "--law"),
                ("peic_design", [cfg, "--gain-margin", "0.5"], "--gain-margin"),
                ("peic_design", [cfg, "--disturbance-margin", "1"], "--disturbance-margin"),
                ("peic_lcm_fault_proxy", ["--plant-url", "a", "--controller-url", "b", "--drop", "1.5"], "--drop"),
                ("peic_closed_loop", [cfg, "--stall", "1,x,2"], "--stall expects T,HOLD,ZERO")):
            with self.subTest(program=name, args=args):
                self.assertIn(expect, self.run_usage(name, args))


class Design(unittest.TestCase):
    """peic_design: a design that meets its limits is written and loads; one that cannot says which
    limit and by how much and writes nothing; a file it cannot design for is refused."""

    def design(self, *args):
        return subprocess.run([tool("peic_design")] + list(args) + ["--repo", ARGS.repo, "--quiet"],
                              capture_output=True, text=True, timeout=300)

    def test_a_feasible_design_is_written_and_runs(self):
        with tempfile.TemporaryDirectory() as tmp:
            out, rep = os.path.join(tmp, "d.yaml"), os.path.join(tmp, "d.json")
            r = self.design(config("furuta_eic_physical.yaml"), "--out", out, "--report", rep)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("every limit met", r.stdout)
            with open(rep) as f:
                j = strict_json(f.read())
            self.assertTrue(j["feasible"])
            self.assertTrue(all(c["met"] for c in j["checks"]))
            self.assertLess(j["margins"]["spectral_radius"], 1.0)
            # the copy is an experiment file every program reads: in-process, 2 s
            run = subprocess.run([tool("peic_closed_loop"), out, "--repo", ARGS.repo, "--duration", "2",
                                  "--bem-time-budget-ms", "0"], capture_output=True, text=True, timeout=60)
            self.assertEqual(run.returncode, 0, run.stdout + run.stderr)

    def test_an_unmeetable_limit_is_named_with_its_excess_and_nothing_written(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "d.yaml")
            # an RMS input from encoder noise of at most 1e-6 of the limit: no gains give that
            r = self.design(config("furuta_eic_physical.yaml"), "--out", out, "--noise-fraction", "1e-6")
            self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
            self.assertRegex(r.stdout, r"NOT MET: .*RMS \|u_1\| from encoder noise .* against the limit 1e-05 \([0-9.e+]+ % beyond\)")
            self.assertFalse(os.path.exists(out))

    def test_a_filtered_bem_derivative_and_a_missing_file_are_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "f.yaml")
            with open(config("furuta_eic_physical.yaml")) as f, open(cfg, "w") as g:
                g.write(f.read().replace("derivative: neglect", "derivative: filtered"))
            r = self.design(cfg)
            self.assertEqual(r.returncode, 1)
            self.assertIn("controller.bem.derivative: filtered", r.stderr)
            r = self.design(os.path.join(tmp, "none.yaml"))
            self.assertEqual(r.returncode, 1)
            self.assertIn("none.yaml", r.stderr)


class ErrorBound(unittest.TestCase):
    """peic_error_bound refuses a run that is not the config's, and a file without a column it needs."""

    def run_bound(self, tmp, rows, header="t,q1,q2,qd1,qd2,ref1"):
        path = os.path.join(tmp, "run.csv")
        with open(path, "w") as f:
            f.write(header + "\n" + "".join(",".join(repr(x) for x in r) + "\n" for r in rows))
        return subprocess.run([tool("peic_error_bound"), "--config", config("furuta_eic_physical.yaml"), "--run", path,
                               "--repo", ARGS.repo], capture_output=True, text=True, timeout=60)

    def test_a_reference_other_than_the_configs_is_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            rows = [(k * 0.0025, 0.0, 0.0, 0.0, 0.0, 0.0) for k in range(4000)]  # ref 0: not the config's sines
            r = self.run_bound(tmp, rows)
            self.assertEqual(r.returncode, 1, r.stderr)
            self.assertIn("is not the config's trajectory", r.stderr)
            self.assertFalse(os.path.exists(os.path.join(tmp, "run.bound.json")))

    def test_a_missing_column_is_named(self):
        with tempfile.TemporaryDirectory() as tmp:
            r = self.run_bound(tmp, [(0.0, 0.0, 0.0, 0.0, 0.0)], header="t,q1,q2,qd1,qd2")
            self.assertEqual(r.returncode, 1, r.stderr)
            self.assertIn("ref1", r.stderr)


class Json(unittest.TestCase):
    def test_quote_and_backslash_in_the_config_name_round_trip(self):
        """A config named q"uote\\back: --results and --summary are strict JSON, the name exact."""
        name = 'q"uote\\back'
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "quoted.yaml")
            with open(config("furuta_eic_physical.yaml")) as f:
                lines = f.read().splitlines(keepends=True)
            with open(cfg, "w") as f:
                for line in lines:
                    f.write("name: 'q\"uote\\back'\n" if line.startswith("name:") else line)
            plant_rc, ctl_rc, files = lockstep_run(tmp, cfg, 0.5)
            self.assertEqual(plant_rc, 0, text(files["plant.err"]))
            self.assertEqual(ctl_rc, 0, text(files["ctl.err"]))
            c, p = read_strict(files["ctl.json"]), read_strict(files["plant.json"])
            self.assertEqual(c["config"], name)
            self.assertEqual(c["exit_reason"], END_OF_RUN)
            self.assertEqual(p["periods"], 200)
            self.assertFalse(p["diverged"])
            self.assertEqual(p["diverge_time_s"], -1)

    def test_no_state_gives_strict_json_with_nulls(self):
        """A controller that never gets a state, a plant that never gets a command: strict JSON,
        null for the statistics of what never happened."""
        with tempfile.TemporaryDirectory() as tmp:
            results, summary = os.path.join(tmp, "ctl.json"), os.path.join(tmp, "plant.json")
            r = subprocess.run([tool("peic_controller"), "--config", config("furuta_eic_physical.yaml"),
                                "--lcm-url", lcm_url(free_port()), "--realtime", "ignore", "--wait-first-s", "0.3",
                                "--results", results], capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 3, r.stderr)
            c = read_strict(results)
            self.assertIn("no state", c["exit_reason"])
            # the default trigger times its wake-up from a state's arrival: none arrived
            for key in ("step_us", "state_age_us", "wake_latency_us"):
                self.assertEqual(c[key]["count"], 0)
                self.assertEqual({k: c[key][k] for k in ("mean", "p50", "p99", "p999", "max")},
                                 dict.fromkeys(("mean", "p50", "p99", "p999", "max")), key)
            self.assertGreater(c["cycles"], 0)  # the watchdog's cycles, each period
            r = subprocess.run([tool("peic_plant"), "--config", config("furuta_eic_physical.yaml"),
                                "--lcm-url", lcm_url(free_port()), "--lockstep", "--duration", "5",
                                "--watchdog-ms", "50", "--exit-after-silence", "0.3", "--summary", summary],
                               capture_output=True, text=True, timeout=60)
            self.assertEqual(r.returncode, 3, r.stderr)
            s = read_strict(summary)
            self.assertEqual(s["round_trip_us"]["count"], 0)
            self.assertIsNone(s["round_trip_us"]["p50"])
            self.assertEqual(s["exit_code"], 3)

    def test_fault_proxy_ready_file_and_summary(self):
        with tempfile.TemporaryDirectory() as tmp:
            ready, summary = os.path.join(tmp, "proxy.ready"), os.path.join(tmp, "proxy.json")
            proxy = subprocess.Popen([tool("peic_lcm_fault_proxy"), "--plant-url", lcm_url(free_port()),
                                      "--controller-url", lcm_url(free_port()), "--ready-file", ready,
                                      "--summary", summary], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            try:
                wait_for_file(ready, proxy)
                self.assertEqual(read_strict(ready), {"program": "peic_lcm_fault_proxy", "pid": proxy.pid})
                self.assertFalse(os.path.exists(ready + ".tmp"))
            finally:
                rc = stop(proxy)
            self.assertEqual(rc, 0, proxy.stderr.read())
            s = read_strict(summary)
            self.assertEqual(s["state"]["channel"], "PEIC_STATE")
            self.assertEqual(s["command"]["received"], 0)


class EndOfRun(unittest.TestCase):
    def test_controller_exits_with_the_plant(self):
        """Real time, 2 s: the plant's end of run is not a dead peer; the controller exits 0 by
        itself, with the end-of-run reason, soon after the plant. (How many of the periods a
        controller without SCHED_FIFO steps on is the host's business, not asserted.)"""
        url = lcm_url(free_port())
        cfg = config("furuta_eic_physical.yaml")
        with tempfile.TemporaryDirectory() as tmp:
            f = {k: os.path.join(tmp, k) for k in ("ctl.json", "ctl.ready", "plant.ready", "truth.csv", "plant.json",
                                                   "ctl.err", "plant.err")}
            with open(f["ctl.err"], "w") as cerr, open(f["plant.err"], "w") as perr:
                ctl = subprocess.Popen([tool("peic_controller"), "--config", cfg, "--lcm-url", url,
                                        "--trigger", "clock", "--realtime", "ignore", "--results", f["ctl.json"],
                                        "--ready-file", f["ctl.ready"]], stdout=cerr, stderr=cerr)
                try:
                    wait_for_file(f["ctl.ready"], ctl)
                    self.assertEqual(read_strict(f["ctl.ready"]), {"program": "peic_controller", "pid": ctl.pid})
                    plant = subprocess.Popen([tool("peic_plant"), "--config", cfg, "--lcm-url", url, "--realtime",
                                              "--duration", "2", "--ready-file", f["plant.ready"],
                                              "--truth-csv", f["truth.csv"], "--summary", f["plant.json"]],
                                             stdout=perr, stderr=perr)
                    plant_rc = plant.wait(timeout=60)
                    try:
                        ctl_rc = ctl.wait(timeout=2.0)
                    except subprocess.TimeoutExpired:
                        self.fail("the controller did not exit within 2 s of the plant")
                finally:
                    stop(ctl)
            self.assertEqual(plant_rc, 0, text(f["plant.err"]))
            self.assertEqual(read_strict(f["plant.ready"]), {"program": "peic_plant", "pid": plant.pid})
            self.assertEqual(ctl_rc, 0, text(f["ctl.err"]))
            c = read_strict(f["ctl.json"])
            self.assertEqual(c["exit_code"], 0)
            self.assertEqual(c["exit_reason"], END_OF_RUN)
            # the plant ran its whole 2 s (it catches up after a stall), the controller stepped on
            # its states, and on no more states than the plant sent
            p = read_strict(f["plant.json"])
            self.assertEqual(p["periods"], 2 * 400)
            self.assertGreater(c["steps"], 0)
            self.assertLessEqual(c["steps"], p["periods"])


class Learn(unittest.TestCase):
    """peic_learn's held-out validation: a refused fit exits 1 with one message naming the
    channel, its error and the bound, and writes no model; an accepted one writes it."""

    def small_config(self, tmp):
        """The Furuta S^n1 config with a small GP (seconds to fit); its paths stay relative to --repo."""
        with open(config("furuta_eic_gp_n1.yaml")) as f:
            text = f.read()
        for key, value in (("max_points", 400), ("num_basis", 40), ("restarts", 1), ("max_iterations", 40)):
            text, n = re.subn(rf"^  {key}: *[0-9]+", f"  {key}: {value}", text, flags=re.M)
            self.assertEqual(n, 1, key)
        path = os.path.join(tmp, "small.yaml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def learn(self, tmp, out, extra):
        report = os.path.join(tmp, "report.json")
        r = subprocess.run([tool("peic_learn"), "--config", self.small_config(tmp), "--repo", ARGS.repo,
                            "--duration", "20", "--out", out, "--report", report, "--quiet"] + extra,
                           capture_output=True, text=True, timeout=300)
        return r, read_strict(report)

    def test_refused_fit_writes_no_model_and_an_accepted_one_does(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "sub", "model.gpm")
            r, rep = self.learn(tmp, out, ["--max-validation-error", "1e9,0", "--fit-attempts", "1"])
            self.assertEqual(r.returncode, 1, r.stderr)
            lines = r.stderr.splitlines()
            self.assertEqual(len(lines), 1, r.stderr)
            self.assertTrue(lines[0].startswith("peic_learn: model refused: channel He_u0:"), lines[0])
            self.assertIn("beyond the bound 0,", lines[0])
            self.assertIn("No model file was written", lines[0])
            self.assertNotIn("He_a0", lines[0])
            self.assertEqual(r.stdout, "")
            self.assertFalse(os.path.exists(out))
            self.assertEqual(sorted(os.listdir(tmp)), ["report.json", "small.yaml"])  # no partial file, no directory
            self.assertFalse(rep["accepted"])
            self.assertIsNone(rep["model"])
            self.assertEqual(rep["validation"]["bound"], [1e9, 0.0])
            self.assertEqual(rep["validation"]["fits"], [1, 1])
            err = rep["validation"]["error"]
            self.assertIn("%.3g" % err[1], lines[0])

            r, rep = self.learn(tmp, out, ["--max-validation-error", "1e9"])
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertTrue(os.path.getsize(out) > 0)
            self.assertTrue(rep["accepted"])
            self.assertEqual(rep["model"], out)
            # the same first fit, now accepted: the same held-out errors
            self.assertEqual(rep["validation"]["error"], err)
            self.assertIn("validation error He_a0 %.3f, He_u0 %.3f" % tuple(err), r.stdout)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
