#!/usr/bin/python3
"""The walls between peic's parts, checked on the build (a unit test, no processes run).

* The core (core/, gp/, dynamics/, control/, rt/) includes neither MuJoCo nor LCM.
* sim/ and render/ (the MuJoCo side) never include control/.
* The controller program includes nothing of MuJoCo, sim/ or experiment/, and
  links no MuJoCo library and no MuJoCo symbol.
* The plant program includes nothing of control/, experiment/ or Ceres, links no
  Ceres library and carries no controller code.
* The device driver (examples/device_driver) includes nothing of MuJoCo, sim/,
  control/, experiment/ or Ceres, and links neither MuJoCo nor Ceres: a robot's
  driver is peic's core and LCM alone.

Include closures come from the compiler itself (-M with each file's own flags
from compile_commands.json), so headers reached through other headers count.
"""
import argparse
import concurrent.futures
import json
import os
import re
import shlex
import subprocess
import sys
import unittest

ARGS = None


def compile_commands():
    with open(os.path.join(ARGS.build, "compile_commands.json")) as f:
        return {os.path.realpath(e["file"]): e for e in json.load(f)}


def include_closure(entry, source=None):
    """Every header the translation unit `source` (default: the entry's own file) reads."""
    argv = shlex.split(entry["command"]) if "command" in entry else list(entry["arguments"])
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        if a in ("-o", "-c", "-MF", "-MT", "-MQ"):
            skip = True
            continue
        if a in ("-MD", "-MMD") or a == entry["file"] or os.path.realpath(a) == os.path.realpath(entry["file"]):
            continue
        out.append(a)
    src = source or entry["file"]
    cmd = out + (["-x", "c++"] if src.endswith(".hpp") else []) + ["-M", src]
    r = subprocess.run(cmd, cwd=entry["directory"], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{r.stderr}")
    deps = r.stdout.replace("\\\n", " ").split(":", 1)[1].split()
    return [os.path.realpath(d) for d in deps[1:]]


def inc(*parts):
    return os.path.realpath(os.path.join(ARGS.source, "include", "peic", *parts)) + os.sep


def forbidden(headers, rules):
    """The headers matching a rule, as 'header (rule)' lines."""
    bad = []
    for h in headers:
        for name, test in rules:
            if test(h):
                bad.append(f"{h}  ({name})")
    return bad


MUJOCO = ("MuJoCo", lambda h: "/mujoco/" in h or h.startswith(inc("sim")))
LCM = ("LCM", lambda h: "/lcm/" in h or h.startswith(inc("lcm")) or os.path.basename(h).startswith("lcmt_"))
CONTROL = ("control/", lambda h: h.startswith(inc("control")))
EXPERIMENT = ("experiment/", lambda h: h.startswith(inc("experiment")))
CERES = ("Ceres", lambda h: "/ceres/" in h)


def sources(*dirs):
    root = os.path.realpath(ARGS.source)
    cc = compile_commands()
    out = {}
    for d in dirs:
        prefix = os.path.join(root, d) + os.sep
        out.update({f: e for f, e in cc.items() if f.startswith(prefix)})
    return out


def headers(*dirs):
    hs = []
    for d in dirs:
        base = os.path.join(ARGS.source, "include", "peic", d)
        hs += sorted(os.path.join(base, f) for f in os.listdir(base) if f.endswith(".hpp"))
    return hs


class Walls(unittest.TestCase):
    def check_units(self, entries, extra_headers, rules, what):
        self.assertTrue(entries, f"no compile commands for {what} in {ARGS.build}/compile_commands.json")
        any_entry = next(iter(entries.values()))
        units = [(f, e, None) for f, e in sorted(entries.items())] + [(h, any_entry, h) for h in extra_headers]
        with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
            closures = list(pool.map(lambda u: include_closure(u[1], u[2]), units))
        bad = [f"{u[0]}: {b}" for u, c in zip(units, closures) for b in forbidden(c, rules)]
        self.assertEqual(bad, [], f"{what} crosses a wall:\n" + "\n".join(bad))

    def test_core_includes_neither_mujoco_nor_lcm(self):
        dirs = ["core", "gp", "dynamics", "control", "rt"]
        self.check_units(sources(*[f"src/{d}" for d in dirs]), headers(*dirs),
                         [MUJOCO, LCM, EXPERIMENT], "the core peic::peic")

    def test_sim_never_includes_control(self):
        self.check_units(sources("src/sim", "src/render"), headers("sim", "render"), [CONTROL, EXPERIMENT],
                         "sim/ and render/")

    def program_sources(self, *paths):
        """The compile commands of a program's own sources (files, or every .cpp of a directory)."""
        cc = compile_commands()
        out = {}
        for p in paths:
            full = os.path.realpath(os.path.join(ARGS.source, p))
            if os.path.isdir(full):
                out.update({f: e for f, e in cc.items() if f.startswith(full + os.sep)})
            else:
                out[full] = cc[full]
        return out

    def check_program(self, exe_name, sources, rules, forbidden_libs, forbidden_symbols):
        self.check_units(sources, [], rules, exe_name)
        exe = os.path.join(ARGS.build, "apps", exe_name)
        libs = subprocess.run(["ldd", exe], capture_output=True, text=True, check=True).stdout
        for lib in forbidden_libs:
            self.assertNotIn(lib, libs, f"ldd {exe}:\n{libs}")
        syms = subprocess.run(["nm", "-C", exe], capture_output=True, text=True, check=True).stdout
        for what, pattern in forbidden_symbols:
            bad = sorted({l for l in syms.splitlines() if re.search(pattern, l)})
            self.assertEqual(bad, [], f"{exe} carries {what}:\n" + "\n".join(bad[:20]))

    def test_controller_program_has_no_mujoco(self):
        self.check_program("peic_controller", self.program_sources("apps/peic_controller.cpp", "apps/controller"),
                           [MUJOCO, EXPERIMENT], ["libmujoco"], [("MuJoCo functions", r"\bmj_\w+")])

    def test_plant_program_never_includes_the_controller(self):
        self.check_program("peic_plant", self.program_sources("apps/peic_plant.cpp", "apps/plant"),
                           [CONTROL, EXPERIMENT, CERES], ["libceres"], [("controller code", r"peic::control::")])

    def test_device_driver_has_neither_mujoco_nor_the_controller(self):
        self.check_program("peic_device_driver",
                           self.program_sources("examples/device_driver/driver.cpp",
                                                "examples/device_driver/serial_protocol.cpp"),
                           [MUJOCO, CONTROL, EXPERIMENT, CERES], ["libmujoco", "libceres"],
                           [("MuJoCo functions", r"\bmj_\w+"), ("controller code", r"peic::control::")])

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", required=True, help="the build directory (with compile_commands.json)")
    p.add_argument("--source", required=True, help="the source tree")
    ARGS, rest = p.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
