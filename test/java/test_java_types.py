"""The Java LCM types (build/lcm_types/peic_lcm_types.jar): a log of a peic run decoded with
them equals peic_lcm_log's decoding, event by event (states, commands, controller status).

A 2 s lockstep run of configs/furuta_eic_physical.yaml by peic_experiment run (its lcm-logger
file); test/java/DecodeLog.java compiled against lcm.jar and the jar prints every event at
full precision; each value, formatted as peic_lcm_log formats it (%.9g, step_us %.3f), must
be the string peic_lcm_log printed.
"""
import os
import re
import subprocess
import sys

REPO, BIN, JAR, LCM_JAR = (os.environ[k] for k in ("PEIC_SOURCE_DIR", "PEIC_BIN_DIR", "PEIC_LCM_TYPES_JAR", "PEIC_LCM_JAR"))


def test_the_jar_decodes_a_log_as_peic_lcm_log_does(tmp_path):
    p = subprocess.run(["/usr/bin/python3", os.path.join(REPO, "apps", "peic_experiment"), "run",
                        os.path.join(REPO, "configs", "furuta_eic_physical.yaml"), "--duration", "2",
                        "--out", str(tmp_path / "run")], env=dict(os.environ, PEIC_BIN_DIR=BIN),
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    log = str(tmp_path / "run" / "furuta_eic_physical.lcmlog")
    cp = os.pathsep.join([str(tmp_path), LCM_JAR, JAR])
    subprocess.run(["javac", "-cp", cp, "-d", str(tmp_path), os.path.join(REPO, "test", "java", "DecodeLog.java")],
                   check=True)
    java = subprocess.run(["java", "-cp", cp, "DecodeLog", log], check=True, capture_output=True,
                          text=True).stdout.splitlines()
    ours = subprocess.run([os.path.join(BIN, "peic_lcm_log"), log], check=True, capture_output=True,
                          text=True).stdout.splitlines()[1:]
    # peic's types only: lcm-logger also records the transport's probes (an empty PEIC_PROBE,
    # LCM_SELF_TEST), which lcm.logging.Log reports as bad events and skips
    kinds = ("state", "command", "status")
    java = [j for j in java if len(j.split(",")) > 2 and j.split(",")[2] in kinds]
    ours = [o for o in ours if o.split(",")[2] in kinds]
    assert len(java) == len(ours) > 0
    seen = {}
    for j, o in zip(java, ours):
        jf, of = j.split(","), o.split(",")
        log_us, channel, kind = jf[:3]
        assert [log_us, channel, kind] == of[:3], (j, o)
        assert of[3] == "ok", o
        seen[kind] = seen.get(kind, 0) + 1
        assert jf[3:7] == of[4:8] if kind != "status" else jf[3:6] == of[4:7], (j, o)
        if kind in ("state", "command"):
            assert " ".join(f"{float(v):.9g}" for v in jf[7].split()) == of[8], (j, o)
        elif kind == "status":
            assert f"{float(jf[7]):.3f}" == of[8], (j, o)
    print(f"{len(java)} events, by type: {seen}")
    assert seen.get("state", 0) > 700 and seen.get("command", 0) > 700 and seen.get("status", 0) > 0, seen
    # lcm-spy's and lcm-logplayer-gui's type database, with the jar on the class path, knows each
    # channel's type (Debian's lcm-spy script passes -Xincgc, which Java 17 refuses: README); the
    # database's own class-scanning messages are on stdout too
    spy = subprocess.run(["java", "-cp", cp, "DecodeLog", "--spy-types", log], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    found = {tuple(line.split(",")) for line in spy if re.fullmatch(r"PEIC_(STATE|COMMAND|STATUS),[\w.]+", line)}
    assert found == {("PEIC_STATE", "peic.lcmt_robot_state"), ("PEIC_COMMAND", "peic.lcmt_robot_command"),
                     ("PEIC_STATUS", "peic.lcmt_controller_status")}, found


if __name__ == "__main__":
    sys.exit(subprocess.call([sys.executable, "-m", "pytest", "-q", __file__]))
