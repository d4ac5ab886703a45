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


def tool(name):
    return os.path.join(ARGS.bin, name)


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


class Run:
    """Controller and plant on an LCM URL of their own, with lcm-logger recording."""

    def __init__(self, tmp, cfg, mode, duration, plant_args=(), controller_args=(), proxy_args=None):
        """proxy_args: the plant gets a URL of its own and peic_lcm_fault_proxy (with these
        options) forwards between it and the controller's URL, where the logger records."""
        sys.path.insert(0, os.path.join(ARGS.repo, "apps"))
        self.tmp = tmp
        import peic_lcm_procs as procs
        port = procs.free_port()
        self.url = procs.url(port)
        self.files = {k: os.path.join(tmp, k) for k in
                      ("ctl.csv", "ctl.json", "truth.csv", "plant.json", "log.lcm", "ctl.err", "plant.err",
                       "proxy.json", "proxy.err")}
        self.plant_url, self.proxy = self.url, None
        self.logger = subprocess.Popen(procs.logger_command(self.url, self.files["log.lcm"]),
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        procs.wait_for_logger(self.logger, self.files["log.lcm"], port)
        self.ctl_err = open(self.files["ctl.err"], "w")
        self.plant_err = open(self.files["plant.err"], "w")
        self.ctl = subprocess.Popen([tool("peic_controller"), "--config", cfg, "--lcm-url", self.url,
                                     "--trigger", "state" if mode == "lockstep" else "clock",
                                     "--realtime", "preferred" if mode == "realtime" else "ignore",
                                     "--log-csv", self.files["ctl.csv"], "--results", self.files["ctl.json"]]
                                    + list(controller_args), stderr=self.ctl_err, stdout=self.ctl_err)
        procs.wait_for_controller(self.ctl, self.files["ctl.err"])
        if proxy_args is not None:
            self.plant_url = procs.url(procs.free_port())
            self.proxy_err = open(self.files["proxy.err"], "w")
            self.proxy = subprocess.Popen([tool("peic_lcm_fault_proxy"), "--plant-url", self.plant_url,
                                           "--controller-url", self.url, "--summary", self.files["proxy.json"]]
                                          + list(proxy_args), stderr=self.proxy_err, stdout=self.proxy_err)
            time.sleep(0.2)
        self.plant = subprocess.Popen([tool("peic_plant"), "--config", cfg, "--lcm-url", self.plant_url, f"--{mode}",
                                       "--duration", str(duration), "--truth-csv", self.files["truth.csv"],
                                       "--summary", self.files["plant.json"]] + list(plant_args),
                                      stderr=self.plant_err, stdout=self.plant_err)

    def finish(self, stop_controller=True):
        plant_rc = self.plant.wait(timeout=120)
        if stop_controller and self.ctl.poll() is None:
            time.sleep(0.05)
            self.ctl.send_signal(signal.SIGTERM)
        ctl_rc = self.ctl.wait(timeout=30)
        if self.proxy is not None:
            self.proxy.send_signal(signal.SIGTERM)
            self.proxy.wait(timeout=10)
            self.proxy_err.close()
        time.sleep(0.1)
        self.logger.send_signal(signal.SIGINT)
        self.logger.wait(timeout=10)
        self.ctl_err.close()
        self.plant_err.close()
        return plant_rc, ctl_rc

    def json(self, key):
        with open(self.files[key]) as f:
            return json.load(f)

    def text(self, key):
        with open(self.files[key]) as f:
            return f.read()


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
            events = decode_log(run.files["log.lcm"])
            answer = [e for e in events if e["type"] == "command" and int(e["sequence"]) == 400]
            self.assertTrue(answer, "no command answered the NaN state")
            self.assertTrue(all(int(e["mode_or_status"]) == 1 for e in answer), answer)  # MODE_SAFE_STOP
            self.assertTrue(all(float(v) == 0.0 for e in answer for v in e["values"].split()), answer)
            # Every later state answered by a control step: the controller's own log (lcm-logger,
            # a UDP listener, may miss a few messages of a full-speed lockstep run on a loaded machine).
            ctl = run.json("ctl.json")
            self.assertEqual(ctl["telemetry_dropped"], 0)
            stepped = {int(r["sequence"]) for r in read_csv(run.files["ctl.csv"])}
            self.assertEqual(len(stepped & set(range(401, 1001))), 600, "a later state went unanswered")
            later = [e for e in events if e["type"] == "command" and 401 <= int(e["sequence"]) <= 1000]
            self.assertGreater(len({int(e["sequence"]) for e in later}), 540, "the log lost most later commands")
            self.assertTrue(all(int(e["mode_or_status"]) == 0 for e in later), "control did not resume")
            self.assertGreaterEqual(ctl["safe_stops"], 1)
            self.assertEqual(ctl["states"]["non_finite"], 1)
            self.assertFalse(run.json("plant.json")["diverged"])

    def test_recorded_log_decodes_with_generated_types(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "lockstep", 1)
            run.finish()
            out = subprocess.run([tool("peic_lcm_log"), run.files["log.lcm"], "--summary"], capture_output=True,
                                 text=True, check=True).stdout
            lines = {l.split(":")[0]: l for l in out.splitlines()}
            self.assertIn("PEIC_STATE", lines)
            self.assertIn("PEIC_COMMAND", lines)
            import re
            for ch, typ in (("PEIC_STATE", "state"), ("PEIC_COMMAND", "command")):
                self.assertIn(" 0 malformed", lines[ch])
                n = int(re.search(rf" {typ} (\d+)", lines[ch]).group(1))
                # 400 states in 1 s, and the logger was recording before the plant started
                self.assertGreaterEqual(n, 400, lines[ch])


class Realtime(unittest.TestCase):
    def check_rate(self, cfg, seconds, rate):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config(cfg), "realtime", seconds)
            plant_rc, ctl_rc = run.finish()
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            c, p = run.json("ctl.json"), run.json("plant.json")
            print(f"{cfg}: {c['cycles']} cycles, {c['deadline_misses']} deadline misses, "
                  f"step p50/p99/max {c['step_us']['p50']:.0f}/{c['step_us']['p99']:.0f}/{c['step_us']['max']:.0f} us, "
                  f"wake p50/p99/max {c['wake_latency_us']['p50']:.0f}/{c['wake_latency_us']['p99']:.0f}/"
                  f"{c['wake_latency_us']['max']:.0f} us, round trip p50/p99 {p['round_trip_us']['p50']:.0f}/"
                  f"{p['round_trip_us']['p99']:.0f} us, safety reactions {c['safe_stops']}, fifo {c['realtime']['fifo']}")
            self.assertGreaterEqual(c["cycles"], 0.95 * seconds * rate)
            # The figure is 0.1 %; this VM stalls for 10+ ms now and then
            # (wake-up max above), each stall costing a miss or two, so the ctest
            # bound is a generous 1 % and the precise figures go to the benchmarks.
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
            time.sleep(2.0)
            run.plant.kill()
            plant_rc, ctl_rc = run.finish(stop_controller=False)
            self.assertEqual(ctl_rc, 3, run.text("ctl.err"))
            self.assertIn("stale", run.text("ctl.err"))
            events = decode_log(run.files["log.lcm"])
            # On the controller's own clock (the commands' controller_utime), not the logger's
            # receive times, which a descheduled lcm-logger delays: from the command answering the
            # last state (sent one phase offset, 0.3 ms, after that state came) to the first zero one.
            last_seq = max(int(e["sequence"]) for e in events if e["type"] == "state")
            answered = [int(e["sender_us"]) for e in events
                        if e["type"] == "command" and int(e["sequence"]) == last_seq and int(e["mode_or_status"]) == 0]
            self.assertTrue(answered, "the last state was not answered")
            safe = [int(e["sender_us"]) for e in events
                    if e["type"] == "command" and int(e["mode_or_status"]) != 0 and int(e["sender_us"]) > min(answered)]
            self.assertTrue(safe, "no safe command after the plant died")
            delay_ms = (min(safe) - min(answered)) / 1e3 + 0.3
            print(f"first zero command {delay_ms:.2f} ms after the last state (3 periods = 7.5 ms)")
            self.assertLessEqual(delay_ms, 7.5)
            self.assertTrue(run.json("ctl.json")["safe_stops"] >= 1)

    def test_killed_controller_plant_watchdog_zeroes_input(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", 4, plant_args=["--watchdog-ms", "20"])
            time.sleep(2.0)
            run.ctl.kill()
            plant_rc, _ = run.finish(stop_controller=False)
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            events = decode_log(run.files["log.lcm"])
            last_cmd = max(int(e["log_us"]) for e in events if e["type"] == "command")
            flagged = [e for e in events if e["type"] == "state" and int(e["mode_or_status"]) & 1]
            self.assertTrue(flagged, "the plant never flagged its watchdog")
            delay_ms = (int(flagged[0]["log_us"]) - last_cmd) / 1e3
            print(f"watchdog zeroed the input {delay_ms:.2f} ms after the last command (timeout 20 ms + 1 period)")
            self.assertLessEqual(delay_ms, 20 + 2.5 + 5)  # 5 ms of scheduling slack on a shared machine
            truth = read_csv(run.files["truth.csv"])
            zeroed = [r for r in truth if int(r["status"]) & 1]
            self.assertTrue(all(float(r["u1"]) == 0.0 for r in zeroed))
            self.assertGreater(run.json("plant.json")["watchdog_periods"], 0)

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
            for p in inject:
                p.wait(timeout=30)
            plant_rc, ctl_rc = run.finish()
            self.assertEqual(plant_rc, 0, run.text("plant.err"))
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            c, p = run.json("ctl.json"), run.json("plant.json")
            print(f"controller dropped {c['states']['malformed']} malformed states; plant dropped "
                  f"{p['commands']['malformed']} malformed and {p['commands']['non_finite']} non-finite commands")
            self.assertGreater(c["states"]["malformed"], 100)
            self.assertGreater(p["commands"]["malformed"], 100)
            self.assertGreater(p["commands"]["non_finite"], 50)
            self.assertFalse(p["diverged"], p["diverge_reason"])


class HostStall(unittest.TestCase):
    """A frozen host: SIGSTOP the plant and the controller for 150 ms (as a VM stall
    freezes both), Furuta at 400 Hz in real time. The plant sees its physics step
    150 ms late and counts a host stall; with --stall-policy pause (default) the
    simulated world waits for its host, so the pendulum is where it was."""

    def freeze(self, policy):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", 5, plant_args=["--stall-policy", policy])
            time.sleep(2.0)
            run.plant.send_signal(signal.SIGSTOP)
            run.ctl.send_signal(signal.SIGSTOP)
            time.sleep(0.15)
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
            return p, c, truth

    def test_pause_keeps_the_world_with_its_host(self):
        p, c, _ = self.freeze("pause")
        self.assertFalse(p["diverged"], p["diverge_reason"])
        # the watchdog's clock paused too: at most a few periods of zero input after the freeze
        self.assertLess(p["watchdog_periods"], 20)
        # whole periods: the plant's states keep their phase, so the controller's phase lock
        # (0.3 ms after a state comes) still holds after the freeze
        self.assertLess(c["state_age_us"]["p50"], 1000.0)

    def test_catch_up_simulates_the_frozen_time_with_zero_input(self):
        p, c, truth = self.freeze("catch-up")
        # The frozen 150 ms (60 periods) are simulated at once with zero input: the watchdog's
        # (no command for 20 ms), or the controller's safe stop when it resumed first and found
        # the state stale; which of the two is a race between the resumed processes.
        zero = sum(1 for r in truth if float(r["u1"]) == 0.0)
        print(f"catch-up: {zero} periods of zero input")
        self.assertGreater(zero, 40)


class FaultProxy(unittest.TestCase):
    """Faults between the processes (peic_lcm_fault_proxy), Furuta at 400 Hz in real time for 5 s:
    the controller never sends a non-finite command or one beyond the actuator limit, and its
    reaction is the documented one and counted (README, "Faults and reactions")."""

    def run_faults(self, *proxy_args, seconds=5):
        with tempfile.TemporaryDirectory() as tmp:
            run = Run(tmp, config("furuta_eic_physical.yaml"), "realtime", seconds, proxy_args=list(proxy_args))
            plant_rc, ctl_rc = run.finish()
            c, p, x = run.json("ctl.json"), run.json("plant.json"), run.json("proxy.json")
            commands = [e for e in decode_log(run.files["log.lcm"]) if e["type"] == "command"]
            values = [float(v) for e in commands for v in e["values"].split()]
            print(f"{' '.join(proxy_args)}: {c['cycles']} cycles, {c['steps']} steps, no new state {c['no_new_state']}, "
                  f"states {c['states']}, safe stops {c['safe_stops']} ({c['safe_cycles']} cycles), "
                  f"plant: diverged {p['diverged']}, watchdog periods {p['watchdog_periods']}, commands "
                  f"{p['commands']}; proxy {x}")
            self.assertEqual(ctl_rc, 0, run.text("ctl.err"))
            self.assertGreater(len(commands), 0.9 * 400 * seconds)
            self.assertTrue(all(math.isfinite(v) and abs(v) <= 10.0 for v in values), "a bad command went out")
            return c, p, x

    def test_drop_1_percent_holds_and_stays_up(self):
        c, p, x = self.run_faults("--drop", "0.01")
        self.assertGreater(x["state"]["dropped"], 0)
        self.assertGreater(c["no_new_state"], 0)        # cycles without a new state: command not re-computed
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_drop_10_percent_holds_and_stays_up(self):
        c, p, x = self.run_faults("--drop", "0.1")
        self.assertGreater(c["no_new_state"], 0.05 * c["cycles"])
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_duplicates_and_reordering_are_ignored(self):
        c, p, x = self.run_faults("--duplicate", "0.1", "--reorder", "0.1")
        self.assertGreater(c["states"]["out_of_order"], 0.5 * (x["state"]["duplicated"] + x["state"]["reordered"]))
        self.assertGreater(p["commands"]["out_of_order"], 0)
        self.assertFalse(p["diverged"], p["diverge_reason"])

    def test_delay_of_4_periods_trips_the_stale_state_reaction(self):
        # every state 10 ms late (4 periods at 400 Hz, above the controller's stale limit)
        c, p, x = self.run_faults("--delay-ms", "10", "--direction", "state", seconds=3)
        self.assertGreater(c["safe_stops"], 0)

    def test_flipped_bits_are_dropped_or_range_checked(self):
        c, p, x = self.run_faults("--flip", "0.01")
        self.assertGreater(x["state"]["flipped"] + x["command"]["flipped"], 0)
        self.assertGreater(c["states"]["malformed"] + c["states"]["non_finite"] + c["safe_stops"]
                           + p["commands"]["malformed"] + p["commands"]["non_finite"], 0)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
