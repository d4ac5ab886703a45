"""The Java LCM types (build/lcm_types/peic_lcm_types.jar) decode a log event by event exactly as
peic_lcm_log does: the same events, channels, types, header fields and values, to the last bit.

Every log here is written deterministically, never by a best-effort listener, so every count is
exact: a log written with lcm::LogFile by java_sample_log (states, commands, statuses, a non-finite
state, broken and foreign messages), with the row peic_lcm_log is to print for each event written
beside it, and the plant's own record of every state it published (peic_plant --state-log) in a 2 s
lockstep run. test/java/DecodeLog.java, compiled against lcm.jar and the jar, prints every event;
peic_lcm_log prints values at %.17g and Java's Double.toString parses back to the same double, so
equal values are equal doubles. The same check fed a log with one value altered fails.
"""
import math
import os
import re
import struct
import subprocess
import sys

import pytest

REPO, BIN, JAR, LCM_JAR, SAMPLE = (os.environ[k] for k in ("PEIC_SOURCE_DIR", "PEIC_BIN_DIR", "PEIC_LCM_TYPES_JAR",
                                                          "PEIC_LCM_JAR", "PEIC_JAVA_SAMPLE_LOG"))
KINDS = ("state", "command", "status")
SYNC = 0xEDA1DA01  # an LCM log event's sync word


@pytest.fixture(scope="module")
def java(tmp_path_factory):
    """DecodeLog compiled once: a function LOG -> its lines."""
    d = tmp_path_factory.mktemp("java")
    cp = os.pathsep.join([str(d), LCM_JAR, JAR])
    subprocess.run(["javac", "-cp", cp, "-d", str(d), os.path.join(REPO, "test", "java", "DecodeLog.java")],
                   check=True)

    def decode(log, *args):
        return subprocess.run(["java", "-cp", cp, "DecodeLog", *args, str(log)], check=True, capture_output=True,
                              text=True).stdout.splitlines()
    return decode


def peic_lcm_log(log):
    return subprocess.run([os.path.join(BIN, "peic_lcm_log"), str(log)], check=True, capture_output=True,
                          text=True).stdout.splitlines()[1:]


def same_value(a, b):
    x, y = float(a), float(b)
    return (math.isnan(x) and math.isnan(y)) or (x == y and math.copysign(1, x) == math.copysign(1, y))


def mismatches(java_lines, our_lines):
    """Events on which the two decodings differ (empty: identical), and the count of each type.

    Java: log_us,channel,type,utime,sequence,mode_or_status,sender_us,values (Double.toString);
    peic_lcm_log: log_us,channel,type,verdict,utime,sequence,mode_or_status,sender_us,values (%.17g).
    An event Java cannot decode (DecodeLog prints "unknown") must be peic's "unknown" too."""
    java_lines = [j for j in java_lines if len(j.split(",")) > 2]
    bad, seen = [], {}
    if len(java_lines) != len(our_lines):
        bad.append(f"{len(java_lines)} events decoded by Java, {len(our_lines)} by peic_lcm_log")
    for j, o in zip(java_lines, our_lines):
        jf, of = j.split(","), o.split(",")
        kind = of[2]
        seen[kind] = seen.get(kind, 0) + 1
        if jf[:3] != of[:3] or (kind != "unknown" and jf[3:7] != of[4:8]):
            bad.append((j, o))
            continue
        jv, ov = (jf[7].split(), of[8].split()) if kind != "unknown" else ([], [])
        if len(jv) != len(ov) or not all(same_value(a, b) for a, b in zip(jv, ov)):
            bad.append((j, o))
    return bad, seen


def write_sample(directory, n):
    log, expected = directory / "sample.lcmlog", directory / "sample.expected.csv"
    subprocess.run([SAMPLE, str(log), str(n), str(expected)], check=True)
    return log, expected.read_text().splitlines()


def check_log(java, log, expected):
    """What Java and peic_lcm_log make of a log, against each other and against what was written:
    the list of differences (empty: the log decodes as written) and the count of each type."""
    ours = peic_lcm_log(log)
    bad, seen = mismatches(java(log), ours)
    bad += [("written", w, "peic_lcm_log", o) for w, o in zip(expected, ours) if w != o]
    if len(expected) != len(ours):
        bad.append(f"{len(expected)} events written, {len(ours)} decoded by peic_lcm_log")
    return bad, seen


def test_the_jar_decodes_every_event_of_a_written_log_as_peic_lcm_log_does(java, tmp_path):
    n = 200
    log, expected = write_sample(tmp_path, n)
    bad, seen = check_log(java, log, expected)
    assert not bad, bad[:5]
    print(f"{sum(seen.values())} events, by type: {seen}")
    # exact counts: every message written, one non-finite state (decoded, but invalid) besides
    assert {k: seen.get(k, 0) for k in KINDS} == {"state": n + 1, "command": n, "status": n}, seen
    assert seen.get("unknown", 0) > 0  # the broken and foreign messages: neither decoder takes them
    # lcm-spy's and lcm-logplayer-gui's type database, with the jar on the class path, knows each
    # channel's type (Debian's lcm-spy script passes -Xincgc, which Java 17 refuses: docs/lcm.md); the
    # database's own class-scanning messages are on stdout too
    # (the broken messages on peic's channels have no type: "none")
    found = {tuple(line.split(",")) for line in java(log, "--spy-types")
             if re.fullmatch(r"PEIC_(STATE|COMMAND|STATUS),[\w.]+", line) and not line.endswith(",none")}
    assert found == {("PEIC_STATE", "peic.lcmt_robot_state"), ("PEIC_COMMAND", "peic.lcmt_robot_command"),
                     ("PEIC_STATUS", "peic.lcmt_controller_status")}, found


def event_data_offsets(raw):
    """(offset of the data, channel, data length) of each event of an LCM log, read by hand."""
    out, pos = [], 0
    while pos < len(raw):
        sync, _, _, clen, dlen = struct.unpack_from(">IqqiI", raw, pos)
        assert sync == SYNC, f"no sync word at byte {pos}"
        pos += 28
        channel = raw[pos:pos + clen].decode()
        pos += clen
        out.append((pos, channel, dlen))
        pos += dlen
    return out


def test_a_log_with_one_event_altered_fails_the_check(java, tmp_path):
    """The check can fail: one position of one state, altered in the log after it was written, is
    caught at that event and no other."""
    log, expected = write_sample(tmp_path, 50)
    raw = bytearray(log.read_bytes())
    # lcmt_robot_state: fingerprint 8, utime 8, sequence 8, sender_id 4, status 4, num_joints 1
    state_17 = [off for off, ch, dlen in event_data_offsets(raw)
                if ch == "PEIC_STATE" and struct.unpack_from(">q", raw, off + 16)[0] == 17]
    at = state_17[0] + 33  # the first of them: the valid state (a truncated copy may follow)
    old = struct.unpack_from(">d", raw, at)[0]
    struct.pack_into(">d", raw, at, old + 1.0 if abs(old) < 1e15 else -old)
    log.write_bytes(bytes(raw))
    bad, _ = check_log(java, log, expected)
    print(f"state 17, position 1 altered from {old!r}: {bad}")
    assert len(bad) == 1 and bad[0][0] == "written", bad
    assert bad[0][1].split(",")[5] == "17" and bad[0][3].split(",")[5] == "17", bad


def test_the_jar_decodes_a_runs_own_state_record_as_peic_lcm_log_does(java, tmp_path):
    """A real run's record: the plant writes every state it published (complete by construction)."""
    p = subprocess.run(["/usr/bin/python3", os.path.join(REPO, "apps", "peic_experiment"), "run",
                        os.path.join(REPO, "configs", "furuta_eic_physical.yaml"), "--duration", "2",
                        "--out", str(tmp_path / "run")], env=dict(os.environ, PEIC_BIN_DIR=BIN),
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    log = tmp_path / "run" / "furuta_eic_physical.states.lcmlog"
    ours = peic_lcm_log(log)
    bad, seen = mismatches(java(log), ours)
    assert not bad, bad[:5]
    # every period's state (2 s at 400 Hz), then the plant's end-of-run states (STATUS_END_OF_RUN)
    seqs = [int(o.split(",")[5]) for o in ours]
    flags = [int(o.split(",")[6]) for o in ours]
    assert seen == {"state": len(ours)}, seen
    assert seqs[:800] == list(range(800)), seqs[:5]
    assert len(ours) > 800 and all(f & 32 for f in flags[800:]), flags[800:]
    print(f"{len(ours)} states: 800 periods and {len(ours) - 800} end-of-run states")


if __name__ == "__main__":
    sys.exit(subprocess.call([sys.executable, "-m", "pytest", "-q", __file__]))
