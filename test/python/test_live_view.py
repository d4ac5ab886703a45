"""Live views: peic_experiment prints the LCM URL of its run, --lcm-url gives it one of yours, and an
LCM subscriber attached through the printed URL sees the run (peic.launch.wait_sequence: it only
waits for a message; how many datagrams a listener caught is never graded). scripts/lcm-spy
starts lcm-spy with peic's jar on this Java (17)."""
import os
import re
import subprocess
import sys

import pytest

from peic import launch

REPO = os.environ["PEIC_SOURCE_DIR"]
CONFIG = os.path.join(REPO, "configs", "furuta_eic_physical.yaml")


def start(tmp_path, *extra):
    return subprocess.Popen([sys.executable, os.path.join(REPO, "apps", "peic_experiment"), "run", CONFIG,
                             "--realtime", "--duration", "4", "--out", str(tmp_path), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def printed_url(p):
    line = p.stdout.readline()  # printed before the run's processes start
    m = re.search(r"LCM URL (\S+)", line)
    assert m, line
    return m.group(1)


def alive(p):
    def check():
        if p.poll() is not None:
            raise AssertionError(f"peic_experiment ended ({p.returncode}) before a message was seen: {p.stdout.read()}")
    return check


def finish(p):
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 0, out
    return out


def test_a_subscriber_attaches_to_a_live_run_through_the_printed_url(tmp_path):
    p = start(tmp_path)
    try:
        url = printed_url(p)
        port = launch.port_of(url)
        # a state, then a command answering a state 1 s into the run (plant's clock, 400 Hz)
        seq = launch.wait_sequence(port, "PEIC_STATE", 1, timeout=60, check=alive(p))
        answered = launch.wait_sequence(port, "PEIC_COMMAND", max(seq, 400), timeout=60, check=alive(p))
        print(f"attached to {url}: state {seq}, then the command answering state {answered}")
    finally:
        if p.poll() is None:
            finish(p)
    assert p.returncode == 0


def test_lcm_url_runs_on_the_given_url_and_prints_it(tmp_path):
    port = launch.free_port()
    url = f"udpm://{launch.GROUP}:{port}?ttl=0"
    p = start(tmp_path, "--lcm-url", url)
    try:
        assert printed_url(p) == url
        seq = launch.wait_sequence(port, "PEIC_STATE", 1, timeout=60, check=alive(p))
        print(f"{url}: state {seq} seen")
    finally:
        finish(p)
    with pytest.raises(ValueError, match="expected udpm://239.255.76.67:PORT"):
        launch.port_of("udpm://239.255.76.68:7667")


def test_lcm_spy_starts_on_this_java_with_peics_jar():
    env = dict(os.environ, PEIC_LCM_TYPES_JAR=os.environ["PEIC_LCM_TYPES_JAR"])
    p = subprocess.run([os.path.join(REPO, "scripts", "lcm-spy"), "--help"], capture_output=True, text=True,
                       timeout=120, env=env)
    # the JVM took the options and found lcm.spy.Spy (whose --help exits 1); Debian's wrapper here:
    # "Unrecognized VM option 'Xincgc'"
    out = p.stdout + p.stderr
    assert "usage: lcm-spy" in out and "Unrecognized VM option" not in out and p.returncode in (0, 1), out
    env["PEIC_LCM_TYPES_JAR"] = "/nonexistent/peic_lcm_types.jar"
    p = subprocess.run([os.path.join(REPO, "scripts", "lcm-spy")], capture_output=True, text=True, env=env)
    assert p.returncode == 1 and "jar not found (/nonexistent/peic_lcm_types.jar)" in p.stderr, p.stderr
