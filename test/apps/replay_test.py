#!/usr/bin/python3
"""Videos of runs (peic_replay, peic_experiment --video), decoded again with ffmpeg:

  * 2 s of a run give exactly 2 s x fps frames of the asked size, and consecutive frames
    differ where the robot is (the scene below and beside the text overlays);
  * a robot at rest gives frames that do not differ there (so the check above can fail).
    Both render losslessly (--crf 0): what is compared is the renderer's output, not the
    codec's artefacts around the changing clock;
  * a run whose simulation became non-finite plays up to its last finite state;
  * peic_experiment run --video writes LABEL.mp4 of the whole run;
  * bad input is an error that says what to do, and leaves no video behind.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from peic import programs  # PYTHONPATH: the build's package (test/apps/extra.cmake)

ARGS = None
W, H, FPS = 320, 240, 30


def tool(name):
    return programs.find(name, ARGS.bin)


def experiment(*args):
    env = dict(os.environ, PEIC_BIN_DIR=ARGS.bin)
    return subprocess.run([sys.executable, os.path.join(ARGS.repo, "apps", "peic_experiment"), *args],
                          capture_output=True, text=True, timeout=300, env=env)


def replay(*args, env=None):
    return subprocess.run([tool("peic_replay"), "--repo", ARGS.repo, *args], capture_output=True, text=True,
                          timeout=300, env=env)


def decoded(path):
    """The video's frames, grey, as an array frames x H x W; its stream's own frame count and size."""
    probe = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                            "stream=nb_read_frames,width,height,codec_name", "-of", "json", path],
                           capture_output=True, text=True, check=True)
    stream = json.loads(probe.stdout)["streams"][0]
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt", "gray", "pipe:1"],
                         capture_output=True, check=True).stdout
    w, h = int(stream["width"]), int(stream["height"])
    return np.frombuffer(raw, dtype=np.uint8).reshape(-1, h, w), stream


def scene(frames):
    """Where the robot is: the rows between the overlays' text (top three lines, bottom two)."""
    h = frames.shape[1]
    return frames[:, int(0.3 * h):int(0.85 * h), :].astype(np.int16)


def step_changes(frames):
    """Per consecutive pair: how many scene pixels changed by more than 8 grey levels."""
    s = scene(frames)
    return [int((np.abs(s[k + 1] - s[k]) > 8).sum()) for k in range(len(s) - 1)]


class Replay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="peic_replay_test_")
        cls.run_dir = os.path.join(cls.tmp, "run")
        # The shipped config without its CPU-time budget per BEM solve: the run's states, and so its
        # frames, do not depend on how busy the host is (lockstep does the rest).
        with open(os.path.join(ARGS.repo, "configs", "furuta_eic_physical.yaml")) as f:
            text = f.read()
        budget = "time_budget_s: 5.0e-4"
        if budget not in text:
            raise AssertionError(f"configs/furuta_eic_physical.yaml: no '{budget}' to lift")
        config = os.path.join(cls.tmp, "furuta.yaml")
        with open(config, "w") as f:
            f.write(text.replace(budget, "time_budget_s: 0"))
        r = experiment("run", config, "--duration", "3", "--out", cls.run_dir, "--name", "furuta", "--video")
        if r.returncode != 0:
            raise AssertionError(f"peic_experiment run failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
        cls.experiment_output = r.stdout

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_two_seconds_give_their_frames_and_the_robot_moves_in_each(self):
        out = os.path.join(self.tmp, "two_seconds.mp4")
        r = replay(self.run_dir, "--from", "0.5", "--duration", "2", "--fps", str(FPS), "--size", f"{W}x{H}",
                   "--crf", "0", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        frames, stream = decoded(out)
        self.assertEqual(stream["codec_name"], "h264")
        self.assertEqual((int(stream["width"]), int(stream["height"])), (W, H))
        self.assertEqual(int(stream["nb_read_frames"]), 2 * FPS)
        self.assertEqual(len(frames), 2 * FPS)
        changes = step_changes(frames)
        self.assertGreater(min(changes), 0, f"pixels changed per frame: {changes}")
        self.assertGreater(frames.std(), 5.0, "the frames are blank")

    def altered_run(self, name, change):
        """A directory holding only NAME.truth.csv: the run's true states with change(row) applied to
        each data row (a dict column -> text), and no other record of the run beside it."""
        d = os.path.join(self.tmp, name)
        os.makedirs(d, exist_ok=True)
        with open(os.path.join(self.run_dir, "furuta.truth.csv")) as f:
            lines = f.read().splitlines()
        header = lines[0].split(",")
        first = dict(zip(header, lines[1].split(",")))
        rows = [lines[0]]
        for line in lines[1:]:
            row = change(dict(zip(header, line.split(","))), first)
            rows.append(",".join(row[h] for h in header))
        with open(os.path.join(d, f"{name}.truth.csv"), "w") as f:
            f.write("\n".join(rows) + "\n")
        return d

    def test_a_robot_at_rest_gives_still_frames(self):
        # every q held at its first value: nothing moves but the clock
        keep = ("t", "sequence")
        still = self.altered_run("rest", lambda row, first: {h: v if h in keep else first[h] for h, v in row.items()})
        out = os.path.join(self.tmp, "rest.mp4")
        r = replay(still, "--config", os.path.join(ARGS.repo, "configs", "furuta_eic_physical.yaml"),
                   "--from", "0.5", "--duration", "2", "--fps", str(FPS), "--size", f"{W}x{H}", "--crf", "0",
                   "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("not the tracking error", r.stderr)  # no merged record beside this truth file
        frames, _ = decoded(out)
        self.assertEqual(len(frames), 2 * FPS)
        self.assertEqual(max(step_changes(frames)), 0)

    def test_a_run_that_became_non_finite_plays_to_its_last_finite_state(self):
        # the simulation's state is NaN from t = 1 s on
        keep = ("t", "sequence", "status")
        gone = self.altered_run("gone", lambda row, first: row if float(row["t"]) < 1.0 else
                                {h: v if h in keep else "nan" for h, v in row.items()})
        out = os.path.join(self.tmp, "gone.mp4")
        r = replay(gone, "--config", os.path.join(ARGS.repo, "configs", "furuta_eic_physical.yaml"),
                   "--size", f"{W}x{H}", "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("the state is not finite from t = 1.0000 s", r.stderr)
        frames, _ = decoded(out)
        self.assertEqual(len(frames), 30)  # 0 .. 0.9975 s at 30 fps

    def test_experiment_video_covers_the_whole_run(self):
        path = os.path.join(self.run_dir, "furuta.mp4")
        self.assertIn(f"wrote {path}", self.experiment_output)
        frames, stream = decoded(path)
        self.assertEqual(int(stream["nb_read_frames"]), 3 * 30)  # 3 s at the default 30 fps
        self.assertEqual((int(stream["width"]), int(stream["height"])), (640, 480))

    def test_bad_input_says_what_to_do_and_writes_nothing(self):
        bad = os.path.join(self.tmp, "bad")
        os.makedirs(bad, exist_ok=True)
        out = os.path.join(self.tmp, "bad.mp4")
        cfg = os.path.join(ARGS.repo, "configs", "furuta_eic_physical.yaml")
        with open(os.path.join(bad, "broken.truth.csv"), "w") as f:
            f.write("t,sequence,q1,q2\n0,0,0,0\n0.0025,1,x,0\n")
        no_ffmpeg = dict(os.environ, PATH=os.path.join(self.tmp, "empty"))
        cases = [  # (arguments, what the error says, environment)
            ((bad, "--run", "broken", "--config", cfg), "row 3, column 3 ('q1'): non-numeric value 'x'", None),
            ((bad, "--run", "other", "--config", cfg), "no run 'other'", None),
            ((bad, "--config", cfg), "holds several runs: choose one with --run (broken, good)", None),
            ((self.run_dir, "--from", "5"), "the run's states span", None),
            ((self.run_dir, "--size", "321x240"), "width must be even", None),
            ((os.path.join(self.tmp, "nowhere"),), "no such run directory", None),
            ((self.run_dir,), "install the Debian package ffmpeg", no_ffmpeg),
        ]
        with open(os.path.join(bad, "good.truth.csv"), "w") as f:
            f.write("t,sequence,q1,q2\n0,0,0,0\n0.0025,1,0,0\n")
        for args, message, env in cases:
            with self.subTest(args=args):
                r = replay(*args, "--out", out, env=env)
                self.assertEqual(r.returncode, 1, r.stderr)
                self.assertIn(message, r.stderr)
                self.assertTrue(r.stderr.startswith("peic_replay: "), r.stderr)
                self.assertFalse(os.path.exists(out))
        self.assertEqual([f for f in os.listdir(self.tmp) if ".part." in f], [])


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--bin", required=True)
    p.add_argument("--repo", required=True)
    ARGS, rest = p.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest)
