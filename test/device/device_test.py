#!/usr/bin/python3
"""The device seam through a real operating-system interface (ctest labels integration, timing).

peic_simulated_device runs the Furuta in MuJoCo behind a UNIX-domain stream socket, as a
microcontroller on a serial port would (the same frames; a tty's bytes would reach their
reader through a normal-priority kworker, whose wait under CPU load is the kernel's, not
peic's: examples/device_driver/README.md); peic_device_driver (examples/device_driver)
opens it as its port and is the plant side of the run; peic_controller runs the law over
LCM. All three in real time, started by peic.launch on readiness files, each measuring on
its own clock.

Run one case: device_test.py --bin BUILD/apps --repo SRC Device.test_name
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import unittest

ARGS = None
from peic import launch, programs  # noqa: E402 (PYTHONPATH: the build's package, test/device/extra.cmake)
RATE = 400.0
PERIOD_MS = 1e3 / RATE


def tool(name):
    return programs.find(name, ARGS.bin)


def config(name):
    return os.path.join(ARGS.repo, "configs", name)


def load(path):
    with open(path) as f:
        return json.loads(f.read(), parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))


class Rig:
    """The simulated device, the controller and the driver of one run; finish() waits for the
    driver to end its run and the others to follow it."""

    def __init__(self, tmp, cfg, seconds, device_args=(), controller_args=()):
        self.tmp = tmp
        self.files = {k: os.path.join(tmp, k) for k in ("device.json", "driver.json", "ctl.json", "port", "device.sock",
                                                           "device.log", "driver.log", "ctl.log")}
        self.run = launch.Run(tmp)
        try:
            # the device: ready once its socket listens (the path in the port file)
            self.run.start("device", [tool("peic_simulated_device"), "--config", cfg, "--port-file", self.files["port"],
                                      "--unix-socket", self.files["device.sock"],
                                      "--duration", str(seconds + 30), "--summary", self.files["device.json"],
                                      "--repo", ARGS.repo] + list(device_args), log_path=self.files["device.log"])
            with open(self.files["port"]) as f:
                port = f.read().strip()
            self.run.start("controller", [tool("peic_controller"), "--config", cfg, "--lcm-url", self.run.url,
                                          "--trigger", "arrival", "--realtime", "preferred",
                                          "--results", self.files["ctl.json"], "--repo", ARGS.repo]
                           + list(controller_args), log_path=self.files["ctl.log"])
            self.run.start("driver", [tool("peic_device_driver"), "--config", cfg, "--port", port,
                                      "--counts-per-rev", "4096,4096", "--lcm-url", self.run.url,
                                      "--duration", str(seconds), "--summary", self.files["driver.json"]],
                           log_path=self.files["driver.log"])
        except BaseException:
            self.run.close()
            raise

    def finish(self, seconds):
        try:
            driver = self.run.wait("driver", timeout=seconds + 60)
            ctl = self.run.wait("controller", timeout=10)
            if ctl is None:
                ctl = self.run.stop("controller")
            device = self.run.wait("device", timeout=10)  # it ends when the driver closes the port
        finally:
            self.run.close()
        self.rc = {"driver": driver, "controller": ctl, "device": device}
        self.device, self.driver, self.ctl = (load(self.files[k]) for k in ("device.json", "driver.json", "ctl.json"))
        self.text = {}
        for k in ("device.log", "driver.log", "ctl.log"):
            with open(self.files[k]) as f:
                self.text[k] = f.read()
        return self

    def logs(self):
        return "\n".join(f"--- {k}\n{v}" for k, v in self.text.items())

    def figures(self):
        d, c, v = self.driver, self.ctl, self.device
        return (f"exit: driver {self.rc['driver']}, controller {self.rc['controller']} ({c['exit_reason']}), device "
                f"{self.rc['device']}; device: {v['duration_s']:.2f} s, diverged at {v['diverge_time_s']} s "
                f"{v['diverge_reason']!r}, max |q_u| {v['max_abs_qu']:.4f} "
                f"(after {v['settle_s']} s: {v['max_abs_qu_settled']:.4f}), frames {v['frames']}; driver: "
                f"{d['periods']} periods, frames {d['frames']}, serial round trip p50/p99/max {d['reply_us']['p50']}/"
                f"{d['reply_us']['p99']}/{d['reply_us']['max']} us, readings {d.get('readings')}, step lateness p99 "
                f"{d['step_lateness_us']['p99']} us max {d['step_lateness_us']['max']} us, device physics late max "
                f"{v['step_lateness_max_us']:.0f} us, round trip p50/p99 "
                f"{d['round_trip_us']['p50']}/{d['round_trip_us']['p99']} us, watchdog periods "
                f"{d['watchdog_periods']}; controller: {c['steps']} steps, {c['deadline_misses']} deadline misses, "
                f"{c['safe_stops']} safe stops ({', '.join(sorted(set(e['reason'] for e in c['safety_events'])))}), wake p99/max {c['wake_latency_us']['p99']}/"
                f"{c['wake_latency_us']['max']} us, state age p50 {c['state_age_us']['p50']} us")

    def skip_if_the_host_froze(self, test):
        """A run that failed while its host froze beyond what a 400 Hz loop rides out is reported
        as a skip with the figures, as the other real-time process tests do: measured by the
        senders on their own clocks, their SCHED_FIFO threads ran more than a period late (the
        controller's wake-up, the driver's substeps, the device's physics). Nothing else skips:
        a link that is slow while its ends run on time fails the case."""
        wake = self.ctl["wake_latency_us"]["max"] or 0.0
        late = self.driver["step_lateness_us"]["max"] or 0.0
        physics = self.device["step_lateness_max_us"]
        if max(wake, late, physics) > PERIOD_MS * 1e3:
            test.skipTest(f"the host froze: controller woke up to {wake / 1e3:.1f} ms late, the driver ran up to "
                          f"{late / 1e3:.1f} ms late, the device's physics up to {physics / 1e3:.1f} ms (period "
                          f"{PERIOD_MS} ms); {self.figures()}")


class Device(unittest.TestCase):
    def test_furuta_gp_eic_balances_30_s_through_the_serial_port_and_a_corrupt_frame_is_dropped(self):
        cfg = config("furuta_eic_gp_n1.yaml")
        with tempfile.TemporaryDirectory() as tmp:
            gp = os.path.join(tmp, "n1.gpm")
            subprocess.run([tool("peic_learn"), "--config", cfg, "--out", gp, "--repo", ARGS.repo, "--quiet"],
                           check=True, capture_output=True)
            rig = Rig(tmp, cfg, 30, device_args=["--corrupt-reply-at", "10"],
                      controller_args=["--gp-model", gp]).finish(30)
            print(rig.figures())
            if rig.rc != {"driver": 0, "controller": 0, "device": 0} or rig.device["diverged"]:
                rig.skip_if_the_host_froze(self)
            self.assertEqual(rig.rc, {"driver": 0, "controller": 0, "device": 0}, rig.logs())
            self.assertEqual(rig.ctl["exit_reason"], "the plant ended the run")
            self.assertEqual(rig.driver["periods"], 30 * 400)
            self.assertFalse(rig.device["diverged"], rig.device["diverge_reason"])
            self.assertGreaterEqual(rig.device["duration_s"], 30.0)
            # the corrupt frame: one reply with a flipped bit, dropped by the driver's CRC check and
            # counted, its period a lost state (the controller held its command)
            self.assertEqual(rig.device["frames"]["corrupted"], 1)
            self.assertEqual(rig.driver["frames"]["crc_errors"], 1)
            self.assertGreaterEqual(rig.driver["readings"]["missed"], 1)
            self.assertEqual(rig.device["frames"]["crc_errors"], 0)  # nothing broken the other way

    def silent_run(self, seconds, silent_for, expect):
        """The device silent from 2 s of its time on (for silent_for s, 0: for good); expect: the
        exit statuses of a run that goes as it should (else skipped if the host froze)."""
        cfg = config("furuta_eic_physical.yaml")
        with tempfile.TemporaryDirectory() as tmp:
            rig = Rig(tmp, cfg, seconds, device_args=["--silent-at", "2", "--silent-for", str(silent_for)]).finish(seconds)
        print(rig.figures())
        d = rig.driver
        # the outage whose last reading was the device's last before its silence (at 2 s of its
        # time, which starts with the driver's first request, a few ms before the driver's loop)
        # and that lasted the silence (a reading missed twice in a row elsewhere is an outage too,
        # with the same reaction, and counted)
        periods = int(silent_for * RATE) - 2 if silent_for > 0 else 100
        outages = [o for o in (d.get("readings") or {}).get("outages", [])
                   if 1.9 <= o["t_s"] < 2.05 and o["periods"] >= periods]
        if rig.rc != expect or len(outages) != 1 or outages[0]["safe_command_ms"] is None:
            rig.skip_if_the_host_froze(self)
        self.assertEqual(rig.rc, expect, rig.logs())
        self.assertEqual(len(outages), 1, d.get("readings"))
        outage = outages[0]
        print(f"silence at 2 s: sensor fault flagged {outage['flagged_ms']:.2f} ms after the last reading, planned at "
              f"{outage['planned_ms']:.2f} ms (3 periods = {3 * PERIOD_MS} ms); the controller's zero command "
              f"{outage['safe_command_ms']} ms after it; zero input at the device "
              f"{rig.device['silence']['zero_input_after_last_reply_ms']} ms after its last reply")
        # The driver's schedule: the second period without a reading flags the sensor fault and
        # zeroes the input, within 3 periods of the last reading; how late the host wakes the
        # processes for it adds to the figures above, which are reported.
        self.assertLessEqual(outage["planned_ms"], 3 * PERIOD_MS)
        self.assertGreater(outage["planned_ms"], PERIOD_MS)
        self.assertIsNotNone(outage["safe_command_ms"], "the controller never answered with zero input")
        self.assertIsNotNone(rig.device["silence"]["zero_input_after_last_reply_ms"],
                             "the amplifier never got zero input")
        self.assertGreater(rig.ctl["safe_stops"], 0)
        return rig, outage

    def test_a_device_that_goes_silent_gets_a_safe_stop_and_every_process_exits_cleanly(self):
        rig, outage = self.silent_run(5, 0, {"driver": 5, "controller": 3, "device": 0})
        self.assertFalse(outage["resumed"])
        # the controller: zero input, then its clean safety exit after the grace period; the
        # driver: its own exit once the device has been silent for safety.device_lost_s; the
        # device: done when the driver closed the port. Nothing crashed.
        self.assertEqual(rig.rc["controller"], 3, rig.logs())
        self.assertIn("for longer than the grace period", rig.ctl["exit_reason"])
        # the flagged state (plant_fault), or the state's age if the flagged state came late (stale)
        self.assertIn(rig.ctl["safety_events"][0]["reason"], ("plant_fault", "stale"))
        self.assertEqual(rig.rc["driver"], 5, rig.logs())
        self.assertEqual(rig.driver["exit_reason"], "the device stayed silent")
        self.assertEqual(rig.rc["device"], 0, rig.logs())
        self.assertEqual(rig.device["ended"], "host closed the port")

    def test_a_device_that_comes_back_gets_a_safe_stop_and_the_run_resumes(self):
        rig, outage = self.silent_run(5, 0.03, {"driver": 0, "controller": 0, "device": 0})
        if rig.device["diverged"]:
            rig.skip_if_the_host_froze(self)
        self.assertTrue(outage["resumed"])
        self.assertEqual(rig.rc, {"driver": 0, "controller": 0, "device": 0}, rig.logs())
        self.assertEqual(rig.ctl["exit_reason"], "the plant ended the run")
        # the law ran again after the silence: its 800 states before it and most of the 1200 after
        # (a state the link delayed past the driver's deadline is a missed one, not stepped on)
        self.assertGreater(rig.ctl["steps"], 800 + 600)
        self.assertFalse(rig.device["diverged"], rig.device["diverge_reason"])


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
