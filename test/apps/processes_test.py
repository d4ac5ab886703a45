#!/usr/bin/python3
"""Plant and controller as two processes over LCM (ctest labels integration, timing).

Run one case: processes_test.py --bin BUILD/apps --repo SRC Case.test_name
"""

import argparse
import csv
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

ARGS = None
from peic import launch, programs  # noqa: E402 (PYTHONPATH: the build's package, test/apps/extra.cmake)


def tool(name):
    return programs.find(name, ARGS.bin)


def config(name):
    return os.path.join(ARGS.repo, "configs", name)


def read_csv(path):
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        return list(r)


def decode_log(path):
    out = subprocess.run([tool("peic_lcm_log"), path], capture_output=True, text=True, check=True).stdout
    rows = list(csv.reader(out.splitlines()))
    return [dict(zip(rows[0], r[:8] + [",".join(r[8:])])) for r in rows[1:]]


def peic_children(marker):
    """Processes still running whose command line names marker (this test's own directory)."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if marker in cmd:
            found.append(f"{pid}: {cmd.strip()}")
    return found


class Run:
    """Controller and plant on an LCM URL of their own, with lcm-logger recording
    (peic.launch: readiness files, teardown of every child in finally)."""

    def __init__(self, tmp, cfg, mode, duration, plant_args=(), controller_args=(), proxy_args=None):
        """proxy_args: the plant gets a URL of its own and peic_lcm_fault_proxy (with these
        options) forwards between it and the controller's URL, where the logger records."""
        self.files = {k: os.path.join(tmp, k) for k in
                      ("ctl.csv", "ctl.json", "truth.csv", "plant.json", "log.lcm", "ctl.err", "plant.err",
                       "proxy.json", "proxy.err")}
        self.launch = launch.Run(tmp)
        self.url = self.launch.url
        try:
            self.launch.start_logger(self.files["log.lcm"])
            self.ctl = self.launch.start(
                "controller", [tool("peic_controller"), "--config", cfg, "--lcm-url", self.url,
                               "--trigger", "state" if mode == "lockstep" else "arrival",
                               "--realtime", "preferred" if mode == "realtime" else "ignore",
                               "--log-csv", self.files["ctl.csv"], "--results", self.files["ctl.json"]]
                + list(controller_args), log_path=self.files["ctl.err"]).proc
            plant_url = self.url
            if proxy_args is not None:
                _, plant_url = self.launch.new_url()
                self.launch.start("proxy", [tool("peic_lcm_fault_proxy"), "--plant-url", plant_url,
                                            "--controller-url", self.url, "--summary", self.files["proxy.json"]]
                                  + list(proxy_args), log_path=self.files["proxy.err"])
            # the plant is ready once it publishes: wait for it in realtime runs (the tests time from there)
            self.plant = self.launch.start(
                "plant", [tool("peic_plant"), "--config", cfg, "--lcm-url", plant_url, f"--{mode}",
                          "--duration", str(duration), "--truth-csv", self.files["truth.csv"],
                          "--summary", self.files["plant.json"]] + list(plant_args),
                log_path=self.files["plant.err"], wait_ready=mode == "realtime").proc
        except BaseException:
            self.launch.close()
            raise

    def finish(self, stop_controller=True):
        """Waits for the plant; the controller ends with it (the plant's end-of-run state)
        or, with stop_controller, is stopped after 10 s. Returns both exit statuses."""
        try:
            plant_rc = self.launch.wait("plant", timeout=120)
            ctl_rc = self.launch.wait("controller", timeout=10)
            if ctl_rc is None and stop_controller:
                ctl_rc = self.launch.stop("controller")
            if "proxy" in self.launch.children:
                self.launch.stop("proxy")
        finally:
            self.launch.close()
        return plant_rc, ctl_rc if ctl_rc is not None else self.ctl.returncode

    def wait_answered(self, sequence):
        """Returns once the controller has answered state `sequence` (a point in the run on the
        plant's clock, seen on the controller's URL): synchronisation, not a count."""
        return self.launch.wait_sequence("PEIC_COMMAND", sequence, timeout=60)

    def json(self, key):
        with open(self.files[key]) as f:
            return json.loads(f.read(), parse_constant=refuse_constant)

    def text(self, key):
        with open(self.files[key]) as f:
            return f.read()


def refuse_constant(name):
    raise ValueError(f"not JSON: {name}")


class Lockstep(unittest.TestCase):
    def test_lockstep_matches_in_process_simulation(self):
        """Furuta GP-EIC (S^n1), same inputs and seeds: the LCM run's errors equal the in-process run's to 1e-6 rad."""
        cfg = config("furuta_eic_gp_n1.yaml")
        with tempfile.TemporaryDirectory() as tmp:
            gp = os.path.join(tmp, "n1.gpm")
            subprocess.run([tool("peic_learn"), "--config", cfg, "--out", gp, "--repo", ARGS.repo, "--quiet"],
                           check=True, capture_output=True)
            inproc = os.path.join(tmp, "inproc.csv")
            subprocess.run([tool("peic_closed_loop"), cfg, "--csv", inproc, "--duration", "10", "--gp-model", gp,
                            "--bem-time-budget-ms", "0"], check=True, capture_output=True)
            run = Run(tmp, cfg, "lockstep", 10, controller_args=["--gp-model", gp])
            plant_rc, ctl_rc = run.finish()
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            a = read_csv(inproc)
            truth = {int(r["sequence"]): r for r in read_csv(run.files["truth.csv"])}
            ctl = {int(r["sequence"]): r for r in read_csv(run.files["ctl.csv"])}
            self.assertEqual(len(ctl), len(a))
            worst = 0.0
            for k, row in enumerate(a):
                e1_in = float(row["q0"]) - float(row["qa_ref0"])
                e2_in = float(row["q1"]) - float(row["qe0"])
                e1 = float(truth[k]["q1"]) - float(ctl[k]["ref1"])
                e2 = float(truth[k]["q2"]) - float(ctl[k]["bem1"])
                worst = max(worst, abs(e1 - e1_in), abs(e2 - e2_in))
            print(f"max |e_lcm - e_inprocess| over {len(a)} steps: {worst:.3g} rad")
            self.assertLess(worst, 1e-6)

    def test_nan_in_state_gives_safe_command(self):
        """A NaN reading in one state: the command answering it is the safe one, then control resumes."""
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "lockstep", 3, plant_args=["--inject-nan-at", "1.0"])
            plant_rc, ctl_rc = run.finish()
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            ctl = run.json("ctl.json")
            self.assertEqual(ctl["states"]["non_finite"], 1)
            self.assertGreaterEqual(ctl["safe_stops"], 1)
            # The plant's own record (lockstep: the input applied in period k answers state k, and
            # is in truth row k + 1): the answer to the NaN state 400 is zero, control resumes after it.
            truth = {int(r["sequence"]): r for r in read_csv(run.files["truth.csv"])}
            self.assertEqual(float(truth[401]["u1"]), 0.0, "the NaN state was answered by a non-zero input")
            self.assertTrue(all(float(truth[k]["u1"]) != 0.0 for k in range(402, 1200)), "control did not resume")
            # ... and the controller's: every later state answered by a control step
            self.assertEqual(ctl["telemetry_dropped"], 0)
            stepped = {int(r["sequence"]) for r in read_csv(run.files["ctl.csv"])}
            self.assertEqual(len(stepped & set(range(401, 1200))), 799, "a later state went unanswered")
            self.assertNotIn(400, stepped)
            # Whatever lcm-logger (a best-effort listener) caught agrees with both; how much it
            # caught is the host's business, not peic's.
            events = decode_log(run.files["log.lcm"])
            commands = [e for e in events if e["type"] == "command"]
            for e in commands:
                seq, mode = int(e["sequence"]), int(e["mode_or_status"])
                if seq == 400:
                    self.assertEqual(mode, 1, e)  # MODE_SAFE_STOP
                    self.assertTrue(all(float(v) == 0.0 for v in e["values"].split()), e)
                elif 401 <= seq < 1200:
                    self.assertEqual(mode, 0, e)  # MODE_RUN
            self.assertFalse(run.json("plant.json")["diverged"])

    def test_recorded_log_decodes_with_generated_types(self):
        """The recorded traffic decodes with the generated types and agrees with the processes' own
        records: the plant's record of every state it published (--state-log) exactly, and whatever
        lcm-logger caught (a best-effort listener: what it holds, not how much). (Exact decoding
        counts of every type: the LogDecode unit test and the Java test write their own logs.)"""
        with tempfile.TemporaryDirectory() as tmp:
            state_log = os.path.join(tmp, "states.lcmlog")
            run = Run(tmp, config("furuta_eic_physical.yaml"), "lockstep", 1, plant_args=["--state-log", state_log])
            plant_rc, ctl_rc = run.finish()
            self.assertEqual((plant_rc, ctl_rc), (0, 0), run.text("ctl.err") + run.text("plant.err"))
            plant = run.json("plant.json")
            truth = {int(r["sequence"]): r for r in read_csv(run.files["truth.csv"])}
            stepped = {int(r["sequence"]): r for r in read_csv(run.files["ctl.csv"])}
            self.assertEqual(plant["periods"], 400)
            self.assertEqual(set(truth), set(range(400)))
            self.assertEqual(set(stepped), set(range(400)))
            # the plant's record: each period's state once, in order, as the controller read it, then
            # the end-of-run states
            published = decode_log(state_log)
            self.assertTrue(all(e["type"] == "state" and e["status"] == "ok" for e in published))
            seqs = [int(e["sequence"]) for e in published]
            self.assertEqual(seqs[:400], list(range(400)))
            self.assertTrue(len(seqs) > 400 and all(int(e["mode_or_status"]) & 32 for e in published[400:]))
            for e in published[:400]:
                q = [float(v) for v in e["values"].split()]
                row = stepped[int(e["sequence"])]
                self.assertEqual(q, [float(row["q1"]), float(row["q2"])], e)
            # lcm-logger's file: decodes with 0 malformed; every state in it is one the plant published
            # (or its end-of-run repeat), every control command the one the controller logged (%.17g)
            out = subprocess.run([tool("peic_lcm_log"), run.files["log.lcm"], "--summary"], capture_output=True,
                                 text=True, check=True).stdout
            for line in out.splitlines():
                if line.startswith(("PEIC_STATE:", "PEIC_COMMAND:", "PEIC_STATUS:")):  # not the logger's probe
                    self.assertIn(" 0 malformed", line)
            for e in decode_log(run.files["log.lcm"]):
                if e["type"] == "state":
                    seq = int(e["sequence"])
                    self.assertTrue(seq in truth or int(e["mode_or_status"]) & 32, e)  # STATUS_END_OF_RUN
                elif e["type"] == "command" and int(e["mode_or_status"]) == 0:
                    u = float(e["values"].split()[0])
                    self.assertAlmostEqual(u, float(stepped[int(e["sequence"])]["u1"]), delta=1e-12 * max(1.0, abs(u)))


def host_froze(test, c, p, what):
    """Skips (reports, not fails) a real-time run that failed while its host froze beyond what a
    controller at this rate can ride out: the controller's loop thread (SCHED_FIFO) woke more than
    a period late, the plant's physics (SCHED_FIFO) ran more than a period behind the wall clock,
    or the plant's host stalled longer than the controller's grace period. All
    are peic's own measurements on their own clocks; on an idle host none happens, and the
    case asserts in full."""
    period_us = 1e6 / c["rate_hz"]
    wake_max = c["wake_latency_us"]["max"]
    plant_late = (p.get("step_lateness_us") or {}).get("max") or 0.0
    stall_ms = p.get("host_stalls", {}).get("longest_ms", 0.0)
    if wake_max > period_us or plant_late > period_us or stall_ms > c["grace_s"] * 1e3:
        test.skipTest(f"{what}: the host froze: controller woke up to {wake_max / 1e3:.1f} ms late, the plant's "
                      f"physics ran up to {plant_late / 1e3:.1f} ms behind the wall clock (period "
                      f"{period_us / 1e3:g} ms, {c['deadline_misses']} deadline misses), plant host stalls "
                      f"{p.get('host_stalls')}; exit {c['exit_code']} ({c['exit_reason']})")


class Realtime(unittest.TestCase):
    def check_rate(self, cfg, seconds, rate):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config(cfg), "realtime", seconds)
            plant_rc, ctl_rc = run.finish()
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            c, p = run.json("ctl.json"), run.json("plant.json")
            print(f"{cfg}: {c['cycles']} cycles, {c['deadline_misses']} deadline misses, "
                  f"step p50/p99/max {c['step_us']['p50']:.0f}/{c['step_us']['p99']:.0f}/{c['step_us']['max']:.0f} us, "
                  f"wake p50/p99/max {c['wake_latency_us']['p50']:.0f}/{c['wake_latency_us']['p99']:.0f}/"
                  f"{c['wake_latency_us']['max']:.0f} us, round trip p50/p99 {p['round_trip_us']['p50']:.0f}/"
                  f"{p['round_trip_us']['p99']:.0f} us, safety reactions {c['safe_stops']}, host stalls "
                  f"{p['host_stalls']}, exit {ctl_rc} ({c['exit_reason']}), fifo {c['realtime']['fifo']}")
            if ctl_rc != 0 or p["diverged"] or c["deadline_misses"] > 0.01 * c["cycles"]:
                host_froze(self, c, p, cfg)
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            self.assertEqual(c["exit_reason"], "the plant ended the run")
            self.assertEqual(p["periods"], seconds * rate)
            self.assertGreaterEqual(c["cycles"], 0.95 * seconds * rate)
            # The figure is 0.1 %; a shared VM stalls for 10+ ms now and then (wake-up
            # max above), each stall costing a miss or two, so the ctest bound is a generous 1 %
            # and the precise figures go to the benchmarks (bench/loop).
            self.assertLessEqual(c["deadline_misses"], 0.01 * c["cycles"])
            self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_furuta_400hz_10s_holds_its_rate(self):
        self.check_rate("furuta_eic_physical.yaml", 10, 400)

    def test_leg_200hz_10s_holds_its_rate(self):
        self.check_rate("leg_peic_physical.yaml", 10, 200)


class Faults(unittest.TestCase):
    def test_killed_plant_gives_zero_command_within_3_periods_and_exit(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", 10)
            run.wait_answered(800)  # 2 s into the run on the plant's clock, the controller answering
            run.plant.kill()
            plant_rc, ctl_rc = run.finish(stop_controller=False)
            self.assertEqual(ctl_rc, 3, run.text("ctl.err"))
            self.assertIn("stale", run.text("ctl.err"))
            c = run.json("ctl.json")
            # On the controller's own clock, the reaction to the last state's arrival. What peic
            # guarantees is its schedule: the cycle that reacts is planned within 3 periods of that
            # arrival (the arrival trigger's watchdog cycle at 1.5 periods, then each period), and
            # it reacts to the first state it sees older than the stale limit (2 periods). How late
            # the host then wakes the loop and lets it publish adds to the total, which is reported.
            first = c["safety_events"][0]
            print(f"first zero command {first['reaction_ms']:.2f} ms after the last state: planned at "
                  f"{first['planned_ms']:.2f} ms (3 periods = 7.5 ms), woken {first['wake_late_ms']:.2f} ms late, "
                  f"state age {first['age_ms']:.2f} ms; wake-up max {c['wake_latency_us']['max']:.0f} us")
            self.assertEqual(first["reason"], "stale")
            self.assertLessEqual(first["planned_ms"], 7.5)
            self.assertGreater(first["age_ms"], 5.0)  # the stale limit: 2 periods
            self.assertGreaterEqual(first["reaction_ms"], first["age_ms"])
            self.assertGreaterEqual(c["safe_stops"], 1)

    def test_killed_controller_plant_watchdog_zeroes_input(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", 4, plant_args=["--watchdog-ms", "20"])
            run.wait_answered(800)
            run.ctl.kill()
            plant_rc, _ = run.finish(stop_controller=False)
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            p = run.json("plant.json")
            # On the plant's own clock: from the last command's arrival to the period of zero input
            # (the last trip: the first may be at the start, before the controller's first command).
            trip = p["watchdog"]["last_trip"]
            print(f"watchdog zeroed the input {trip['after_last_command_ms']:.2f} ms after the last command, "
                  f"planned at {trip['planned_after_last_command_ms']:.2f} ms (timeout 20 ms + 1 physics step), "
                  f"at t = {trip['t_s']:.3f} s; {p['watchdog']['trips']} trips")
            self.assertGreater(trip["after_last_command_ms"], 20.0)
            # The plant's guarantee is its schedule: the physics step that zeroes the input is the
            # first whose check sees the silence, planned at most one step (here under a period)
            # after the timeout; how late the host wakes the plant for it adds to the total above.
            self.assertLessEqual(trip["planned_after_last_command_ms"], 20.0 + 2.5)
            truth = read_csv(run.files["truth.csv"])
            zeroed = [r for r in truth if int(r["status"]) & 1]
            self.assertTrue(zeroed, "the plant never flagged its watchdog")
            self.assertTrue(all(float(r["u1"]) == 0.0 for r in zeroed))
            self.assertTrue(all(int(r["status"]) & 1 for r in truth if float(r["t"]) > trip["t_s"] + 0.003),
                            "the input came back after the controller was killed")
            self.assertGreater(p["watchdog_periods"], 0)
            # the recorded traffic agrees: the last trip follows every recorded command's state
            events = decode_log(run.files["log.lcm"])
            answered = [int(e["sequence"]) for e in events if e["type"] == "command"]
            if answered:
                self.assertGreater(trip["t_s"], max(answered) / 400.0)

    def test_garbage_on_both_channels_is_dropped_and_counted(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", 4)
            inject = []
            for channel, kind in (("PEIC_STATE", "garbage"), ("PEIC_STATE", "truncated-state"),
                                  ("PEIC_COMMAND", "garbage"), ("PEIC_COMMAND", "truncated-command"),
                                  ("PEIC_COMMAND", "nan-command")):
                inject.append(subprocess.Popen([tool("peic_lcm_inject"), "--lcm-url", run.url, "--channel", channel,
                                                "--kind", kind, "--count", "200", "--rate", "100", "--sender-id", "1",
                                                "--joints", "2" if channel == "PEIC_STATE" else "1"]))
            for q in inject:
                q.wait(timeout=30)
            plant_rc, ctl_rc = run.finish()
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            c, p = run.json("ctl.json"), run.json("plant.json")
            print(f"controller dropped {c['states']['malformed']} malformed states; plant dropped "
                  f"{p['commands']['malformed']} malformed and {p['commands']['non_finite']} non-finite commands")
            self.assertTrue(all(q.returncode == 0 for q in inject))
            # Every bad message that reached a process was dropped and counted, none applied: the
            # counters never exceed what was sent (UDP may lose some), and the robot stayed up.
            self.assertGreater(c["states"]["malformed"], 0)
            self.assertLessEqual(c["states"]["malformed"], 400)
            self.assertGreater(p["commands"]["malformed"], 0)
            self.assertLessEqual(p["commands"]["malformed"], 400)
            self.assertGreater(p["commands"]["non_finite"], 0)
            self.assertLessEqual(p["commands"]["non_finite"], 200)
            self.assertFalse(p["diverged"], p["diverge_reason"])


class HostStall(unittest.TestCase):
    """A frozen host: SIGSTOP the plant and the controller for 150 ms (as a VM stall
    freezes both), Furuta at 400 Hz in real time. The plant sees its physics step
    150 ms late and counts a host stall; with --stall-policy pause (default) the
    simulated world waits for its host, so the pendulum is where it was."""

    def freeze(self, policy):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", 5, plant_args=["--stall-policy", policy])
            run.wait_answered(800)
            run.plant.send_signal(signal.SIGSTOP)
            run.ctl.send_signal(signal.SIGSTOP)
            time.sleep(0.15)  # at least 150 ms: the assertions below hold for any longer freeze too
            run.ctl.send_signal(signal.SIGCONT)
            run.plant.send_signal(signal.SIGCONT)
            plant_rc, ctl_rc = run.finish()
            p, c = run.json("plant.json"), run.json("ctl.json")
            truth = read_csv(run.files["truth.csv"])
            print(f"{policy}: host stalls {p['host_stalls']}, plant step lateness {p['step_lateness_us']}, "
                  f"watchdog periods {p['watchdog_periods']}, controller safe stops {c['safe_stops']}, "
                  f"state age p50 {c['state_age_us']['p50']:.0f} us, "
                  f"diverged {p['diverged']}, max |q_u| {max(abs(float(r['q2'])) for r in truth):.4f}")
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            self.assertEqual(p["host_stalls"]["policy"], policy)
            self.assertGreaterEqual(p["host_stalls"]["count"], 1)
            self.assertGreaterEqual(p["host_stalls"]["longest_ms"], 100.0)
            self.assertEqual(p["periods"], 5 * 400)
            return p, c, truth

    def test_pause_keeps_the_world_with_its_host(self):
        p, c, _ = self.freeze("pause")
        if p["host_stalls"]["count"] > 1:  # the host froze on its own too: not the one freeze asserted on
            self.skipTest(f"the host stalled besides the induced freeze: {p['host_stalls']}")
        self.assertFalse(p["diverged"], p["diverge_reason"])
        # the world paused for the whole freeze, by whole periods
        self.assertGreaterEqual(p["host_stalls"]["paused_ms"], p["host_stalls"]["longest_ms"])
        self.assertAlmostEqual(p["host_stalls"]["paused_ms"] / 2.5, round(p["host_stalls"]["paused_ms"] / 2.5), places=6)
        # the watchdog's clock paused too: at most a few periods of zero input after the freeze
        self.assertLess(p["watchdog_periods"], 20)
        # whole periods: the plant's states keep their phase, so the controller's phase lock
        # (0.3 ms after a state comes) still holds after the freeze
        self.assertLess(c["state_age_us"]["p50"], 1000.0)

    def test_catch_up_simulates_the_frozen_time_with_zero_input(self):
        p, c, truth = self.freeze("catch-up")
        # No pause: plant time stayed locked to the wall clock, and the frozen time was simulated
        # at once after the freeze; the periods simulated late are the plant's count, and during
        # them no fresh command can have come from the frozen controller.
        self.assertEqual(p["host_stalls"]["paused_ms"], 0.0)
        late = p["host_stalls"]["caught_up_periods"]
        print(f"catch-up: {late} periods simulated late")
        self.assertGreaterEqual(late, 40)  # 150 ms frozen = 60 periods, less the stall threshold


class FaultProxy(unittest.TestCase):
    """Faults between the processes (peic_lcm_fault_proxy), Furuta at 400 Hz in real time for 5 s:
    the controller never sends a non-finite command or one beyond the actuator limit, and its
    reaction is the documented one and counted (docs/lcm.md, "Faults and reactions")."""

    def run_faults(self, *proxy_args, seconds=5):
        # The faults end 0.5 s before the plant does: the run's end (the plant's end-of-run
        # states, after which the controller exits 0) is checked apart from them.
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", seconds,
                      proxy_args=list(proxy_args) + ["--until-s", str(seconds - 0.5)])
            plant_rc, ctl_rc = run.finish()
            c, p, x = run.json("ctl.json"), run.json("plant.json"), run.json("proxy.json")
            commands = [e for e in decode_log(run.files["log.lcm"]) if e["type"] == "command"]
            values = [float(v) for e in commands for v in e["values"].split()]
            print(f"{' '.join(proxy_args)}: {c['cycles']} cycles, {c['steps']} steps, no new state {c['no_new_state']}, "
                  f"states {c['states']}, safe stops {c['safe_stops']} ({c['safe_cycles']} cycles), "
                  f"plant: diverged {p['diverged']}, watchdog periods {p['watchdog_periods']}, commands "
                  f"{p['commands']}; proxy {x}")
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            if ctl_rc != 0 or p["diverged"]:
                host_froze(self, c, p, " ".join(proxy_args))
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            self.assertEqual(c["exit_reason"], "the plant ended the run")
            self.assertTrue(all(math.isfinite(v) and abs(v) <= 10.0 for v in values), "a bad command was recorded")
            self.assertEqual(p["periods"], 400 * seconds)
            return c, p, x

    def test_drop_1_percent_holds_and_stays_up(self):
        c, p, x = self.run_faults("--drop", "0.01")
        self.assertGreater(x["state"]["dropped"], 0)
        self.assertGreater(c["no_new_state"], 0)        # cycles without a new state: command not re-computed
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_drop_10_percent_holds_and_stays_up(self):
        c, p, x = self.run_faults("--drop", "0.1")
        self.assertGreaterEqual(c["no_new_state"], x["state"]["dropped"] - x["state"]["duplicated"] - 10)
        self.assertGreater(x["state"]["dropped"], 0.05 * p["periods"])
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_duplicates_and_reordering_are_ignored(self):
        c, p, x = self.run_faults("--duplicate", "0.1", "--reorder", "0.1")
        self.assertGreater(c["states"]["out_of_order"], 0.5 * (x["state"]["duplicated"] + x["state"]["reordered"]))
        self.assertGreater(p["commands"]["out_of_order"], 0)
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_delay_of_4_periods_trips_the_stale_state_reaction(self):
        # From 1 s on every state 10 ms late (4 periods at 400 Hz): the delay's onset leaves a
        # 10 ms gap, above the controller's stale limit (2 periods), and control resumes after it.
        # The onset on the plant's clock: the utime of the first delayed state (the proxy's window
        # opens 1 s after the first state reached it, which may itself have come late); the
        # event's t_s is the plant time of the last state before the gap.
        c, p, x = self.run_faults("--delay-ms", "10", "--direction", "state", "--after-s", "1", seconds=3)
        onset = x["state"]["window_first_utime"] * 1e-6
        # 1 s on the proxy's clock; the plant's clock lags it by the time it paused for host stalls
        self.assertGreater(onset, 0.9 - p["host_stalls"]["paused_ms"] * 1e-3)
        stale = [e for e in c["safety_events"] if e["reason"] == "stale" and onset - 4 * 0.0025 <= e["t_s"] < onset]
        if not stale:  # a host freeze's own stale events may fill the report's first 16 (kEventsKept)
            host_froze(self, c, p, "a delay of 4 periods")
        self.assertTrue(stale, f"onset t = {onset:.4f} s; {c['safety_events']}")
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_flipped_bits_are_dropped_or_range_checked(self):
        c, p, x = self.run_faults("--flip", "0.01")
        self.assertGreater(x["state"]["flipped"] + x["command"]["flipped"], 0)
        self.assertGreater(c["states"]["malformed"] + c["states"]["non_finite"] + c["safe_stops"]
                           + p["commands"]["malformed"] + p["commands"]["non_finite"], 0)


class Runner(unittest.TestCase):
    """peic_experiment run: results.json and every summary are strict JSON (no NaN), for any
    config file name and for a run whose statistics are undefined (null)."""

    def run_experiment(self, tmp, cfg, *args):
        env = dict(os.environ, PEIC_BIN_DIR=ARGS.bin)
        r = subprocess.run(["/usr/bin/python3", os.path.join(ARGS.repo, "apps", "peic_experiment"), "run", cfg,
                            "--out", os.path.join(tmp, "out")] + list(args), env=env, capture_output=True, text=True,
                           timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        loaded = {}
        for f in sorted(os.listdir(os.path.join(tmp, "out"))):
            if f.endswith(".json"):
                with open(os.path.join(tmp, "out", f)) as h:
                    loaded[f] = json.loads(h.read(), parse_constant=refuse_constant)
        return loaded

    def test_results_are_strict_json_for_any_config_name(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, 'q"uote\\back.yaml')
            with open(config("furuta_eic_physical.yaml")) as f, open(cfg, "w") as g:
                g.write(f.read())
            out = self.run_experiment(tmp, cfg, "--duration", "0.5", "--settle", "0")  # statistics over the whole 0.5 s
            self.assertEqual(set(out), {"results.json", 'q"uote\\back.controller.json', 'q"uote\\back.plant.json',
                                        'q"uote\\back.bound.json'})
            run = out["results.json"]["runs"][0]
            self.assertEqual(run["config"], os.path.realpath(cfg))
            self.assertTrue(all(math.isfinite(x) for x in run["e_abs_mean"]))
            self.assertTrue(os.path.getsize(os.path.join(tmp, "out", 'q"uote\\back.png')) > 10000)  # its figure

    def test_a_robot_file_runs_over_lcm_with_its_figure(self):
        # a robot no source file names (test/data/robots/cartpole): plant and controller processes
        # take it from the experiment file, and the figure labels its coordinates in its units
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(ARGS.repo, "test", "data", "robots", "cartpole", "eic_physical.yaml")
            out = self.run_experiment(tmp, cfg, "--duration", "3")
            run = out["results.json"]["runs"][0]
            self.assertEqual(run["robot_name"], "cartpole")
            self.assertEqual(run["joints"], ["cart", "pole"])
            self.assertEqual(run["coordinate_units"], ["m", "rad"])
            self.assertEqual(run["input_limits"], [15.0])
            self.assertFalse(run["diverged"])
            self.assertEqual(run["steps"], 600)
            self.assertTrue(os.path.getsize(os.path.join(tmp, "out", "eic_physical.png")) > 10000)

    def test_paper_file_errors_name_the_key(self):
        # configs/paper.yaml holds the paper's runs as data; a broken one is refused before any run
        env = dict(os.environ, PEIC_BIN_DIR=ARGS.bin)
        with tempfile.TemporaryDirectory() as tmp:
            for text, key in (("furuta: {runs: [{label: a, config: c.yaml, gp: n9}]}", "furuta.runs[0].gp"),
                              ("furuta: {runs: [], outputs: [figure_9]}", "furuta.outputs"),
                              ("furuta: {runz: []}", "furuta: expected"),
                              ("leg: {runs: []}", "no experiments for furuta")):
                path = os.path.join(tmp, "paper.yaml")
                with open(path, "w") as f:
                    f.write(text + "\n")
                r = subprocess.run(["/usr/bin/python3", os.path.join(ARGS.repo, "apps", "peic_experiment"), "furuta",
                                    "--paper", path, "--out", os.path.join(tmp, "out")], env=env,
                                   capture_output=True, text=True, timeout=60)
                self.assertEqual(r.returncode, 1, r.stderr)
                self.assertIn(key, r.stderr)
                self.assertIn(path, r.stderr)
                self.assertFalse(os.path.exists(os.path.join(tmp, "out", "furuta", "results.json")))

    def test_a_run_that_failed_before_its_window_has_no_statistics(self):
        # the physical-model leg EIC leaves its joint range at ~0.4 s, before its 1 s ramp ends:
        # no sample in t >= 1 s, so every statistic is null (never the statistics of another window)
        with tempfile.TemporaryDirectory() as tmp:
            out = self.run_experiment(tmp, config("leg_eic_physical.yaml"), "--duration", "3", "--name", "fell")
            run = out["results.json"]["runs"][0]
            self.assertTrue(run["diverged"])
            self.assertLess(run["diverge_time_s"], run["settle_s"])
            self.assertEqual(run["window_samples"], 0)
            self.assertGreater(run["samples"], 0)
            for key in ("e_abs_mean", "e_abs_std", "e_abs_max"):
                self.assertEqual(run[key], [None, None, None], key)
            self.assertNotIn("error_bound", run)

    def test_undefined_statistics_are_null(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = self.run_experiment(tmp, config("furuta_eic_physical.yaml"), "--duration", "0", "--name", "empty")
            run = out["results.json"]["runs"][0]
            self.assertEqual(run["samples"], 0)
            self.assertEqual(run["e_abs_mean"], [None, None])
            self.assertIsNone(run["step_us"]["p50"])
            self.assertEqual(out["empty.controller.json"]["steps"], 0)
            self.assertTrue(os.path.exists(os.path.join(tmp, "out", "empty.png")))  # an empty figure, not a crash


class Launcher(unittest.TestCase):
    """peic.launch (through peic_experiment run): no peic process or lcm-logger outlives a run."""

    def experiment(self, tmp, *args, **kw):
        env = dict(os.environ, PEIC_BIN_DIR=ARGS.bin)
        return subprocess.Popen(["/usr/bin/python3", os.path.join(ARGS.repo, "apps", "peic_experiment"), "run"]
                                + list(args) + ["--out", tmp], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, **kw)

    def assert_nothing_left(self, marker):
        deadline = time.monotonic() + 5.0
        while peic_children(marker) and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertEqual(peic_children(marker), [])

    def test_controller_failing_at_start_leaves_no_process(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "missing_gp.yaml")
            with open(config("furuta_eic_gp_n1.yaml")) as f:
                text = f.read()
            with open(cfg, "w") as f:
                f.write(text)
            p = self.experiment(tmp, cfg, "--gp-model", os.path.join(tmp, "absent.gpm"), "--name", "run")
            out, err = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 1, err)
            self.assertIn("controller exited at start", err)
            self.assertIn("absent.gpm", err)
            self.assert_nothing_left(tmp)

    def test_missing_config_leaves_no_process(self):
        with tempfile.TemporaryDirectory() as tmp:
            p = self.experiment(tmp, os.path.join(tmp, "absent.yaml"))
            out, err = p.communicate(timeout=60)
            self.assertEqual(p.returncode, 1, err)
            self.assertIn("absent.yaml", err)
            self.assert_nothing_left(tmp)

    def interrupted(self, sig):
        with tempfile.TemporaryDirectory() as tmp:
            p = self.experiment(tmp, config("furuta_eic_physical.yaml"), "--realtime", "--duration", "60",
                                "--name", "run")
            ready = os.path.join(tmp, "run.plant.ready")
            deadline = time.monotonic() + 60
            while not os.path.exists(ready):
                self.assertIsNone(p.poll(), p.stderr.read() if p.poll() is not None else "")
                self.assertLess(time.monotonic(), deadline, "the run never started")
                time.sleep(0.02)
            self.assertTrue(peic_children(tmp), "no child to tear down")
            p.send_signal(sig)  # the runner alone, as a supervisor's signal (Ctrl-C in a terminal also hits the children)
            out, err = p.communicate(timeout=60)
            self.assertNotEqual(p.returncode, 0)
            self.assert_nothing_left(tmp)

    def test_ctrl_c_tears_down_every_child(self):
        self.interrupted(signal.SIGINT)

    def test_sigterm_tears_down_every_child(self):
        self.interrupted(signal.SIGTERM)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
