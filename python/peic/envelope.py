"""An envelope check before a run: Monte-Carlo over plant variants, per controller.

Draws plant variants of a robot's MJCF (every body's mass and COM distance, every link length,
every joint's viscous damping and Coulomb friction, each uniform within +-spread of its value:
the draw of scripts/plant-sweep, ``make_variant``), runs each controller on each variant
(``peic_closed_loop CONFIG --plant-model VARIANT --bem-time-budget-ms 0 --stats-from RAMP``,
lockstep, deterministic) and reports per controller the fraction that balanced and the worst
tracking (the largest mean ``|e|`` after the ramp among the variants that balanced).

The runs go to all local cores by default (threads, each one a peic_closed_loop process) or to
a Dask cluster (Debian's python3-distributed) given its scheduler address: a task carries the
variant's MJCF text, so a worker needs peic_closed_loop at the path peic.programs found here
and the repository's configs and models (``repo``), not this machine's files. A progress bar
with its ETA counts the runs on stderr (-q: none; -v: also each run as it ends). For example::

    PYTHONPATH=build/python python3 -m peic.envelope --config configs/furuta_eic_physical.yaml --variants 20
    PYTHONPATH=build/python scripts/envelope --config A.yaml --config B.yaml --scheduler tcp://host:8786
"""

import argparse
import os
import random
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor, as_completed

from . import programs, progress


def _vec(s):
    return [float(v) for v in s.split()]


def _fmt(v):
    return " ".join("%.6g" % x for x in v)


def make_variant(src, dst, rng, spread):
    """Writes a varied copy of the MJCF src to dst; returns {parameter: factor}.

    Each body's mass and COM distance (its inertia about the COM scaled by the mass factor
    times the COM factor squared), each child body's placement (a link length; the visual
    geometry left alone), each joint's viscous damping and Coulomb friction (frictionloss),
    uniform within [1 - spread, 1 + spread] from rng, in this order."""
    tree = ET.parse(src)
    root = tree.getroot()
    factors = {}

    def draw(name):
        f = rng.uniform(1.0 - spread, 1.0 + spread)
        factors[name] = f
        return f

    bodies = list(root.iter("body"))
    for body in bodies:
        for child in body.findall("body"):
            p = _vec(child.get("pos"))
            f = draw("length %s-%s" % (body.get("name"), child.get("name")))
            child.set("pos", _fmt([x * f for x in p]))
    for body in bodies:
        name = body.get("name")
        inert = body.find("inertial")
        fm = draw("mass " + name)
        fl = draw("com " + name)
        inert.set("mass", "%.6g" % (float(inert.get("mass")) * fm))
        inert.set("pos", _fmt([x * fl for x in _vec(inert.get("pos"))]))
        inert.set("diaginertia", _fmt([x * fm * fl * fl for x in _vec(inert.get("diaginertia"))]))
        for joint in body.findall("joint"):
            j = joint.get("name")
            joint.set("damping", "%.6g" % (float(joint.get("damping")) * draw("damping " + j)))
            joint.set("frictionloss", "%.6g" % (float(joint.get("frictionloss")) * draw("friction " + j)))
    tree.write(dst)
    return factors


def variant_rng(rng_seed, robot):
    """The plant sweep's stream: one per robot name."""
    return random.Random("%d/%s" % (rng_seed, robot))


def draw_variants(mjcf, count, spread, rng_seed, robot, work):
    """count variants of mjcf in work: [(index, path, factors)], the sweep's draw for `robot`."""
    rng = variant_rng(rng_seed, robot)
    out = []
    for v in range(1, count + 1):
        dst = os.path.join(work, "%s_v%02d.xml" % (robot, v))
        out.append((v, dst, make_variant(mjcf, dst, rng, spread)))
    return out


def config_ramp(config):
    """The config's reference_ramp_s (0 without one): the statistics start there."""
    with open(config) as f:
        m = re.search(r"^reference_ramp_s:\s*([0-9.eE+-]+)", f.read(), re.M)
    return float(m.group(1)) if m else 0.0


def parse_closed_loop(rc, out):
    """peic_closed_loop's result: balanced, fail time, the ``|e|`` means (None: no samples)."""
    m = re.search(r"FAILED at t = ([0-9.]+) s", out)
    ea = [float(x) for x in re.findall(r"\|e_a\d\| = ([0-9.]+)", out)]
    eu = [float(x) for x in re.findall(r"\|e_u\d\| = ([0-9.]+)", out)]
    return {"balanced": rc == 0, "fail_time": float(m.group(1)) if m else None,
            "error": None if rc in (0, 1) else out.strip().splitlines()[-1:] or ["no output"],
            "e_a": ea or None, "e_u": eu or None}


def run_task(task):
    """One controller on one variant (runs where the task lands: a thread or a Dask worker)."""
    with tempfile.TemporaryDirectory(prefix="peic-envelope-") as tmp:
        mjcf = os.path.join(tmp, "variant.xml")
        with open(mjcf, "w") as f:
            f.write(task["mjcf_text"])
        cmd = [task["program"], task["config"], "--repo", task["repo"],
               "--plant-model", mjcf, "--bem-time-budget-ms", "0", "--stats-from", repr(task["stats_from"])]
        if task.get("gp_model"):
            cmd += ["--gp-model", task["gp_model"]]
        if task.get("duration"):
            cmd += ["--duration", repr(task["duration"])]
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    r = parse_closed_loop(p.returncode, p.stdout)
    r.update({"controller": task["label"], "variant": task["variant"]})
    return r


def envelope(controllers, mjcf, robot, variants=20, spread=0.25, rng_seed=14, bin_dir=None, repo=None,
             scheduler=None, workers=None, duration=None, log=None):
    """The envelope of each controller over `variants` plant variants of `mjcf`.

    controllers: [{"config": path, "label": optional, "gp_model": optional}] (configs of one robot).
    bin_dir: where peic_closed_loop is (default: where peic.programs finds it); repo: the configs'
    and models' root (default: peic.programs.data_root()). scheduler: a Dask scheduler address
    ("tcp://host:8786") or a distributed.Client; None: local threads, `workers` of them (default:
    every core). log: a peic.progress.Log (default: none, no bar). Returns {"controllers": [{label,
    config, balanced, runs, fraction_balanced, worst_e_a, worst_e_u, fell: [(variant, t)]}],
    "rows": [...], "variants": [{index, factors}], "seconds"}."""
    if not controllers:
        raise ValueError("envelope: no controller")
    if variants < 1 or not (0 <= spread < 1):
        raise ValueError("envelope: need variants >= 1 and 0 <= spread < 1")
    log = log or progress.Log(progress.QUIET)
    program = programs.find("peic_closed_loop", bin_dir)
    repo = os.path.realpath(repo or programs.data_root())
    t0 = time.time()
    with tempfile.TemporaryDirectory(prefix="peic-envelope-") as work:
        drawn = draw_variants(mjcf, variants, spread, rng_seed, robot, work)
        texts = {v: open(path).read() for v, path, _ in drawn}
    tasks = []
    for c in controllers:
        config = os.path.realpath(c["config"])
        if not os.path.isfile(config):
            raise FileNotFoundError(f"envelope: {c['config']}: no such config")
        label = c.get("label") or os.path.splitext(os.path.basename(config))[0]
        for v, _, _ in drawn:
            tasks.append({"label": label, "config": config, "gp_model": c.get("gp_model"), "variant": v,
                          "mjcf_text": texts[v], "program": program, "repo": repo,
                          "stats_from": config_ramp(config), "duration": duration})

    def done(bar, r):
        if r["balanced"]:
            outcome = "balanced"
        elif r["fail_time"] is not None:
            outcome = "fell at %.2f s" % r["fail_time"]
        else:
            outcome = "error: %s" % (r["error"] or ["?"])[0]
        log.detail("%s on variant %d: %s" % (r["controller"], r["variant"], outcome))
        bar.update()

    with log.bar(total=len(tasks), desc="envelope", unit="run") as bar:
        if scheduler is not None:
            from distributed import Client  # Debian: python3-distributed
            from distributed import as_completed as dask_completed
            client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
            try:
                futures = client.map(run_task, tasks, pure=False)
                for f in dask_completed(futures):
                    done(bar, f.result())
                rows = client.gather(futures)
            finally:
                if client is not scheduler:
                    client.close()
        else:
            with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as ex:
                futures = [ex.submit(run_task, t) for t in tasks]
                for f in as_completed(futures):
                    done(bar, f.result())
                rows = [f.result() for f in futures]
    summary = []
    for c in controllers:
        label = c.get("label") or os.path.splitext(os.path.basename(c["config"]))[0]
        mine = [r for r in rows if r["controller"] == label]
        ok = [r for r in mine if r["balanced"]]
        worst = lambda key: [max(r[key][k] for r in ok if r[key]) for k in range(len(ok[0][key]))] \
            if ok and ok[0][key] else None
        summary.append({"label": label, "config": c["config"], "runs": len(mine), "balanced": len(ok),
                        "fraction_balanced": len(ok) / len(mine) if mine else None,
                        "worst_e_a": worst("e_a"), "worst_e_u": worst("e_u"),
                        "fell": [(r["variant"], r["fail_time"]) for r in mine if not r["balanced"]],
                        "errors": [(r["variant"], r["error"]) for r in mine if r["error"]]})
    return {"controllers": summary, "rows": rows, "variants": [{"index": v, "factors": f} for v, _, f in drawn],
            "seconds": time.time() - t0}


def markdown(result):
    lines = ["| controller | balanced | worst mean \\|e_a\\| | worst mean \\|e_u\\| | fell (variant at t) |",
             "|---|---|---|---|---|"]
    for s in result["controllers"]:
        fmt = lambda v: " / ".join("%.4f" % x for x in v) if v else "-"
        fell = ", ".join("%d at %s s" % (v, "%.2f" % t if t is not None else "?") for v, t in s["fell"]) or "-"
        lines.append("| %s | %d of %d | %s | %s | %s |" % (s["label"], s["balanced"], s["runs"], fmt(s["worst_e_a"]),
                                                          fmt(s["worst_e_u"]), fell))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="envelope", description=__doc__.split("\n\n")[0],
                                 epilog=__doc__.split("\n\n", 1)[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", action="append", required=True, help="a controller's experiment file (repeat)")
    ap.add_argument("--gp-model", action="append", default=[],
                    help="LABEL=FILE: the GP model of the controller labelled LABEL (its config's file name)")
    ap.add_argument("--mjcf", help="the plant to vary (default: the robot's shipped MJCF: models/ROBOT/ROBOT.xml)")
    ap.add_argument("--robot", help="the robot's name for the variants' draw (default: from the first config)")
    ap.add_argument("--variants", type=int, default=20)
    ap.add_argument("--spread", type=float, default=0.25)
    ap.add_argument("--rng-seed", type=int, default=14)
    ap.add_argument("--duration", type=float, help="seconds per run (default: the config's)")
    ap.add_argument("--bin", help="where peic_closed_loop is (default: peic.programs finds it)")
    ap.add_argument("--repo", help="the configs' and models' root (default: peic.programs.data_root())")
    ap.add_argument("--scheduler", help="a Dask scheduler address (default: all local cores)")
    ap.add_argument("--workers", type=int, help="local threads (default: every core)")
    ap.add_argument("--json", help="also write the result as JSON")
    progress.add_arguments(ap)
    a = ap.parse_args(argv)
    log = progress.Log(progress.verbosity(a), "envelope")
    if a.variants < 1 or not (0 <= a.spread < 1) or (a.workers is not None and a.workers < 1) or \
            (a.duration is not None and not a.duration > 0):
        ap.error("need --variants >= 1, 0 <= --spread < 1, --workers >= 1, --duration > 0")
    gp = {}
    for g in a.gp_model:
        if "=" not in g:
            ap.error(f"--gp-model expects LABEL=FILE, got '{g}'")
        k, v = g.split("=", 1)
        gp[k] = os.path.realpath(v)
    robot = a.robot
    if robot is None:
        with open(a.config[0]) as f:
            m = re.search(r"^robot:\s*(\S+)", f.read(), re.M)
        if not m:
            ap.error(f"{a.config[0]}: no robot: key")
        robot = m.group(1)
    try:
        repo = a.repo or programs.data_root()
    except programs.NotFound as e:
        print(f"envelope: error: {e}", file=sys.stderr)
        return 1
    mjcf = a.mjcf or os.path.join(repo, "models", robot, robot + ".xml")
    if not os.path.isfile(mjcf):
        ap.error(f"{mjcf}: no such MJCF (give --mjcf)")
    ctls = [{"config": c, "label": os.path.splitext(os.path.basename(c))[0]} for c in a.config]
    for c in ctls:
        c["gp_model"] = gp.pop(c["label"], None)
    if gp:
        ap.error("--gp-model for no --config: " + ", ".join(gp))
    try:
        r = envelope(ctls, mjcf, robot, a.variants, a.spread, a.rng_seed, a.bin, repo, a.scheduler, a.workers,
                     a.duration, log)
    except (OSError, ValueError, programs.NotFound) as e:
        print(f"envelope: error: {e}", file=sys.stderr)
        return 1
    print(markdown(r))
    log("%d runs in %.0f s (%s)" % (len(r["rows"]), r["seconds"], a.scheduler or "local threads"))
    if a.json:
        import json
        with open(a.json, "w") as f:
            json.dump(r, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
