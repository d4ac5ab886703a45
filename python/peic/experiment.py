"""peic.experiment: runs experiments as two processes over LCM, as functions and as a program.

    import peic.experiment as ex
    furuta = ex.furuta("results")         # Table I and Fig. 3: a dict, its "runs" the results below
    leg = ex.leg("results", figures=False)
    one = ex.run("configs/furuta_eic_physical.yaml", "out/run")   # one run: its results entry

  peic_experiment run CONFIG.yaml [options]    one run: plant + controller + lcm-logger
  peic_experiment furuta [options]             Table I and Fig. 3: learn S^n1, S^n2 GPs, run three controllers
  peic_experiment leg [options]                Fig. 4: learn the leg GP, run PEIC and EIC
  peic_experiment all [options]                both

The plant (peic_plant) and the controller (peic_controller) are started on an
LCM URL of their own (a port chosen for this run, ttl=0; --lcm-url URL for one
of yours, e.g. to watch with scripts/lcm-spy; the URL is printed either way),
lcm-logger records the traffic, and when the plant has run its duration both
are stopped. The run directory gets results.json, the time series as CSV
(controller view and the plant's true state), the LCM log and each process's
own summary; with --video also LABEL.mp4, the run's true states rendered by
peic_replay.

results.json: {"robot", "runs": [{"label", "controller", "nominal", "mode", "rate_hz",
"duration_s", "diverged", "settle_s", "samples", "window_samples", "e_abs_mean", "e_abs_std",
"e_abs_max", "deadline_misses", "step_us", "wake_latency_us", "safe_stops", "error_bound", ...}]}, with
one e_* entry per generalized coordinate (actuated: error to the reference;
unactuated: error to the estimated BEM), over t >= settle_s (default: the end
of the reference ramp, reference_ramp_s; the runs of one table share it) and,
for a run that diverged, until it diverged (peic.error_stats: the C++
statistics peic_closed_loop prints); a run that failed before that window has
window_samples 0 and null statistics, never those of another window.
"error_bound" (an EIC/PEIC run that did not diverge): peic_error_bound's
ultimate bound of the external error, eq. (26), fitted on the first half of
the statistics window and checked on the second (LABEL.bound.json,
LABEL.bound.csv).
"""

import argparse
import csv
import json
import math
import os
import signal
import subprocess
import sys

import numpy as np

from . import figures as peic_figures
from . import launch, programs, progress
from ._peic import error_stats


def find_tool(name):
    """A peic program (peic.programs.find)."""
    return programs.find(name)


def data_root():
    return programs.data_root()


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty")
    header = rows[0]
    cols = {h: [] for h in header}
    for r in rows[1:]:
        if len(r) != len(header):
            raise ValueError(f"{path}: ragged row")
        for h, v in zip(header, r):
            cols[h].append(float(v))
    return cols


def config_label(config):
    """A config inside the data root by its relative path, any other by its absolute path."""
    rel = os.path.relpath(os.path.realpath(config), data_root())
    return os.path.realpath(config) if rel.startswith("..") else rel


def fmt(x, spec):
    """A statistic for a progress line; undefined ones (null, NaN) as "n/a"."""
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def run_name(ctl):
    """The paper's run names: eic-model/physical, eic-gp/n1, peic-gp/leg, ..."""
    law = ctl.get("law", "eic")
    model = ctl.get("model", "physical")
    nominal = ctl.get("nominal", "")
    if model == "physical":
        return f"{law}-model", "physical"
    short = {"furuta_n1": "n1", "furuta_n2": "n2", "leg_nominal": "leg"}.get(nominal, nominal)
    return f"{law}-{model}", short


def merge_and_score(ctl_csv, truth_csv, ctl, plant, settle_s, out_csv):
    """Joins the controller's view and the plant's truth by sequence; Table I statistics."""
    c = read_csv(ctl_csv)
    t = read_csv(truth_csv)
    n, m = ctl["n"], ctl["m"]
    N = n + m
    truth_by_seq = {int(s): i for i, s in enumerate(t["sequence"])}
    rows = []
    for i, s in enumerate(c["sequence"]):
        j = truth_by_seq.get(int(s))
        if j is None:
            continue
        time_s = t["t"][j]
        q = [t[f"q{k + 1}"][j] for k in range(N)]
        ref = [c[f"ref{k + 1}"][i] for k in range(n)]
        bem = [c[f"bem{k + 1}"][i] for k in range(m)]
        pa = [c[f"pa{k + 1}"][i] for k in range(n)]  # p_a = V^T q_a, eq. (8), as the controller saw it
        e = [q[k] - ref[k] for k in range(n)] + [q[n + k] - bem[k] for k in range(m)]
        ed = [t[f"qd{k + 1}"][j] for k in range(N)]
        u = [c[f"u{k + 1}"][i] for k in range(n)]
        var = [c[f"var{k + 1}"][i] for k in range(N)]
        q_meas = [c[f"q{k + 1}"][i] for k in range(N)]
        rows.append((time_s, int(s), q, ed, q_meas, ref, bem, pa, e, u, var, c["step_us"][i]))
    rows.sort(key=lambda r: r[0])
    with open(out_csv + ".tmp", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "sequence"] + [f"q{k + 1}" for k in range(N)] + [f"qd{k + 1}" for k in range(N)]
                   + [f"q_meas{k + 1}" for k in range(N)] + [f"ref{k + 1}" for k in range(n)]
                   + [f"bem{k + 1}" for k in range(m)] + [f"pa{k + 1}" for k in range(n)]
                   + [f"e{k + 1}" for k in range(N)]
                   + [f"u{k + 1}" for k in range(n)] + [f"var{k + 1}" for k in range(N)] + ["step_us"])
        for r in rows:
            w.writerow([f"{r[0]:.6f}", r[1]] + [repr(x) for part in r[2:11] for x in part] + [r[11]])
    os.replace(out_csv + ".tmp", out_csv)
    # the window is t >= settle_s, before a divergence; a run that diverged before it has no
    # samples there and undefined statistics (null in results.json), never those of another window
    t_end = plant["diverge_time_s"] if plant["diverged"] else float("inf")
    times = np.array([r[0] for r in rows], dtype=float)
    errors = np.array([r[8] for r in rows], dtype=float).reshape(len(rows), N)
    stats = error_stats(times, errors, t_from=settle_s, t_end=t_end)  # Table I's statistics, the C++ ones
    e_mean, e_std, e_max = (stats[k].tolist() for k in ("mean", "std", "max"))
    return e_mean, e_std, e_max, len(rows), stats["samples"]


def run_one(config, out_dir, mode="lockstep", duration=None, plant_model=None, gp_model=None, settle_s=None,
            realtime_policy="preferred", extra_plant=(), extra_controller=(), label=None, log_lcm=True,
            lcm_url=None, log=None):
    """Runs one experiment over LCM (on lcm_url, or a private URL); returns (robot, its results.json entry)."""
    log = log or progress.Log(progress.NORMAL, stream=sys.stdout)
    if not os.path.isfile(config):
        raise RuntimeError(f"{config}: no such config file")
    os.makedirs(out_dir, exist_ok=True)
    label = label or os.path.splitext(os.path.basename(config))[0]
    files = {k: os.path.join(out_dir, f"{label}.{k}") for k in
             ("controller.csv", "truth.csv", "controller.json", "plant.json", "lcmlog", "states.lcmlog", "controller.log",
              "plant.log")}
    for k in ("controller.json", "plant.json"):
        if os.path.exists(files[k]):
            os.remove(files[k])
    with launch.Run(out_dir, lcm_url=lcm_url) as run:
        log(f"{label}: LCM URL {run.url}")  # lcm-spy, lcm-logger or PlotJuggler attach here
        quiet_children = progress.flags(min(log.level, progress.NORMAL))  # their summaries go to their logs
        ctl_cmd = [find_tool("peic_controller"), "--config", config, "--repo", data_root(), "--lcm-url", run.url,
                   "--trigger", "state" if mode == "lockstep" else "arrival",
                   "--realtime", realtime_policy if mode == "realtime" else "ignore",
                   "--log-csv", files["controller.csv"], "--results", files["controller.json"]]
        if gp_model:
            ctl_cmd += ["--gp-model", gp_model]
        ctl_cmd += list(extra_controller) + quiet_children
        plant_cmd = [find_tool("peic_plant"), "--config", config, "--repo", data_root(), "--lcm-url", run.url, f"--{mode}",
                     "--truth-csv", files["truth.csv"], "--summary", files["plant.json"],
                     "--state-log", files["states.lcmlog"]]  # the plant's own complete record (peic_learn --from-log)
        if duration is not None:
            plant_cmd += ["--duration", str(duration)]
        if plant_model:
            plant_cmd += ["--plant-model", plant_model]
        plant_cmd += list(extra_plant) + quiet_children
        log.detail(f"{label}: " + " ".join(ctl_cmd))
        log.detail(f"{label}: " + " ".join(plant_cmd))
        if log_lcm:
            run.start_logger(files["lcmlog"])
        try:
            run.start(f"{label}.controller", ctl_cmd, log_path=files["controller.log"])
        except launch.LaunchError as e:
            raise RuntimeError(str(e).replace(f"{label}.controller", "peic_controller", 1)) from None
        run.start(f"{label}.plant", plant_cmd, log_path=files["plant.log"], wait_ready=False)
        plant_rc = run.wait(f"{label}.plant")
        # the controller ends with the plant's end-of-run state; stopped if it has not within 10 s
        ctl_rc = run.wait(f"{label}.controller", timeout=10)
        if ctl_rc is None:
            ctl_rc = run.stop(f"{label}.controller")
    if plant_rc not in (0,) and not os.path.exists(files["plant.json"]):
        raise RuntimeError(f"peic_plant failed ({plant_rc}): see {files['plant.log']}")
    if not os.path.exists(files["controller.json"]):
        raise RuntimeError(f"peic_controller wrote no results ({ctl_rc}): see {files['controller.log']}")
    cj, pj = load_json(files["controller.json"]), load_json(files["plant.json"])
    if settle_s is None:  # statistics from the end of the reference ramp
        settle_s = float(cj.get("reference_ramp_s", 0.0))
    ts_csv = os.path.join(out_dir, f"{label}.csv")
    e_mean, e_std, e_max, rows, window_rows = merge_and_score(files["controller.csv"], files["truth.csv"], cj, pj,
                                                              settle_s, ts_csv)
    controller, nominal = run_name(cj)
    # a statistic that is not finite over a window with samples in it: the run blew up unnoticed
    diverged = bool(pj["diverged"]) or (window_rows > 0 and any(not math.isfinite(x) for x in e_mean))
    entry = {
        "label": label,
        "controller": controller,
        "nominal": nominal,
        "config": config_label(config),
        "mode": mode,
        "rate_hz": cj["rate_hz"],
        "duration_s": pj["duration_s"],
        "diverged": diverged,
        "diverge_time_s": pj["diverge_time_s"] if pj["diverged"] else None,
        "diverge_reason": pj["diverge_reason"] or None,
        "settle_s": settle_s,
        "reference_ramp_s": cj.get("reference_ramp_s"),
        "e_abs_mean": e_mean,
        "e_abs_std": e_std,
        "e_abs_max": e_max,
        "deadline_misses": cj["deadline_misses"],
        "step_us": {k: cj["step_us"][k] for k in ("p50", "p99", "p999", "max")},
        "wake_latency_us": {k: cj["wake_latency_us"][k] for k in ("p50", "p99", "p999", "max")},
        "round_trip_us": {k: pj["round_trip_us"][k] for k in ("p50", "p99", "p999", "max")},
        "safe_stops": cj["safe_stops"],
        "cycles": cj["cycles"],
        "steps": cj["steps"],
        "bem_failures": cj["bem_failures"],
        "saturations": cj["saturations"],
        "watchdog_periods": pj["watchdog_periods"],
        "controller_exit": {"code": cj["exit_code"], "reason": cj["exit_reason"]},
        "realtime": cj["realtime"],
        "gains": cj.get("gains"),
        "dropped": {"states": cj["states"], "commands": pj["commands"]},
        "samples": rows,
        "window_samples": window_rows,
        "robot_name": cj.get("robot_name", cj["robot"]),
        "joints": cj.get("joints"),
        "coordinate_units": cj.get("coordinate_units"),
        "input_limits": cj.get("input_limits"),
        "csv": os.path.basename(ts_csv),
        "lcm_log": os.path.basename(files["lcmlog"]) if log_lcm else None,
    }
    # the ultimate bound of the external error, eq. (26), fitted on one half, checked on the other
    # (an EIC/PEIC run's: the LQR baseline has no such bound)
    if not diverged and window_rows > 0 and cj.get("law") != "lqr":
        entry["error_bound"] = error_bound(config, ts_csv, gp_model, settle_s)
    units = cj.get("coordinate_units") or []
    if window_rows == 0:
        es = "no samples in t >= %g s%s" % (settle_s, " (failed at t = %.2f s)" % pj["diverge_time_s"]
                                             if pj["diverged"] else "")
    else:
        es = ", ".join(f"|e{k + 1}| {fmt(m, '.4f')} ± {fmt(s, '.4f')} {units[k] if k < len(units) else 'rad'}"
                       for k, (m, s) in enumerate(zip(e_mean, e_std)))
    log(f"  {label}: {controller}/{nominal} {mode}: {'DIVERGED at %.2f s (%s)' % (pj['diverge_time_s'], pj['diverge_reason']) if pj['diverged'] else 'bounded'}; "
        f"{es}; {cj['deadline_misses']} deadline misses; step p50 {fmt(cj['step_us']['p50'], '.0f')} us")
    return cj["robot"], entry


def write_video(out_dir, label):
    """peic_replay: the run's true states as OUT_DIR/LABEL.mp4 (MuJoCo's renderer, headless; ffmpeg)."""
    path = os.path.join(out_dir, f"{label}.mp4")
    r = subprocess.run([find_tool("peic_replay"), out_dir, "--run", label, "--out", path, "--repo", data_root(),
                        "--quiet"], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"peic_replay failed ({r.returncode}) for {label}: {r.stderr.strip()}")
    return path


def error_bound(config, run_csv, gp_model, settle_s):
    """peic_error_bound on a run's time series: its JSON (LABEL.bound.json) with the files it wrote."""
    stem = run_csv[:-4]
    cmd = [find_tool("peic_error_bound"), "--config", config, "--run", run_csv, "--settle", repr(settle_s),
           "--repo", data_root(), "--out", stem + ".bound.json", "--out-csv", stem + ".bound.csv", "--quiet"]
    if gp_model:
        cmd += ["--gp-model", gp_model]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"peic_error_bound failed ({p.returncode}) on {run_csv}: {p.stderr.strip()}")
    b = load_json(stem + ".bound.json")
    b["csv"] = os.path.basename(stem + ".bound.csv")
    return b


def _refuse_constant(name):
    raise ValueError(f"not JSON: {name}")


def load_json(path):
    """Strict JSON (NaN and Infinity are not JSON and are refused)."""
    with open(path) as f:
        try:
            return json.loads(f.read(), parse_constant=_refuse_constant)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None


def json_safe(x):
    """Undefined statistics (NaN, inf) as null: results.json is strict JSON."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    return x


def write_results(path, robot, runs):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(json_safe({"robot": robot, "runs": runs}), f, indent=2, allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)


def run(config, out="out/run", *, realtime=False, realtime_policy="preferred", duration=None, plant_model=None,
        gp_model=None, settle=None, name=None, lcm_url=None, figure=True, video=False, verbosity=progress.NORMAL):
    """One experiment file as two processes over LCM (peic_experiment run): its results.json entry, a dict
    (the statistics, the files it wrote under out, "robot"); with figure, also OUT/LABEL.png."""
    log = progress.Log(verbosity, stream=sys.stdout, stamp=False)
    config = os.path.realpath(config)
    robot, entry = run_one(config, out, mode="realtime" if realtime else "lockstep", duration=duration,
                           plant_model=plant_model, gp_model=gp_model, settle_s=settle, label=name,
                           realtime_policy=realtime_policy, lcm_url=lcm_url, log=log)
    write_results(os.path.join(out, "results.json"), robot, [entry])
    written = [os.path.join(out, "results.json")]
    if figure:
        written.append(os.path.join(out, f"{entry['label']}.png"))
        peic_figures.run_figure(out, entry, written[-1])
    log(f"peic_experiment: wrote {' and '.join(written)}")
    if video:
        log(f"peic_experiment: wrote {write_video(out, entry['label'])}")
    return dict(entry, robot=robot)


def cmd_run(a):
    run(a.config, a.out, realtime=a.realtime, realtime_policy=a.realtime_policy, duration=a.duration,
        plant_model=a.plant_model, gp_model=a.gp_model, settle=a.settle, name=a.name, lcm_url=a.lcm_url,
        video=a.video, verbosity=progress.verbosity(a))
    return 0


def load_paper(path):
    """configs/paper.yaml: per robot its GP models, runs and outputs; checked strictly."""
    import yaml
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise RuntimeError(f"{path}: {e}") from None
    if not isinstance(doc, dict) or not doc:
        raise RuntimeError(f"{path}: expected a map of robot: {{gp_models, runs, outputs}}")
    outputs = {"table_i", "figure_3", "figure_4"}
    for robot, spec in doc.items():
        where = f"{path}: {robot}"
        if not isinstance(spec, dict) or set(spec) - {"gp_models", "runs", "outputs"} or "runs" not in spec:
            raise RuntimeError(f"{where}: expected gp_models, runs and outputs (runs required)")
        names = set()
        for k, m in enumerate(spec.get("gp_models") or []):
            if not isinstance(m, dict) or set(m) != {"name", "config"}:
                raise RuntimeError(f"{where}.gp_models[{k}]: expected {{name, config}}")
            names.add(m["name"])
        for k, r in enumerate(spec["runs"]):
            if not isinstance(r, dict) or not {"label", "config"} <= set(r) or set(r) - {"label", "config", "gp"}:
                raise RuntimeError(f"{where}.runs[{k}]: expected {{label, config[, gp]}}")
            if r.get("gp") is not None and r["gp"] not in names:
                raise RuntimeError(f"{where}.runs[{k}].gp: '{r['gp']}' is none of gp_models ({', '.join(sorted(names))})")
        for o in spec.get("outputs") or []:
            if o not in outputs:
                raise RuntimeError(f"{where}.outputs: '{o}' (known: {', '.join(sorted(outputs))})")
    return doc


def learn(config, out_file, seed=None, duration=None, plant_model=None, log=None):
    cmd = [find_tool("peic_learn"), "--config", config, "--out", out_file, "--repo", data_root()]
    if seed is not None:
        cmd += ["--seed", str(seed)]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    if plant_model:
        cmd += ["--plant-model", plant_model]
    with open(log or os.devnull, "w") as f:
        rc = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        raise RuntimeError(f"peic_learn failed ({rc}) for {config}: see {log}")


def run_robot(robot, spec, out_root, options, log, bar, figures=True, video=False):
    """The paper's experiments of one robot (configs/paper.yaml): GP models, runs, outputs."""
    out = os.path.join(out_root, robot)
    os.makedirs(out, exist_ok=True)
    mode = "realtime" if options["realtime"] else "lockstep"
    gp_files = {}
    for m in spec.get("gp_models") or []:
        name, cfg = m["name"], m["config"]
        gp_files[name] = os.path.join(out, f"gp_{name}.gpm")
        log(f"{robot}: collect data and train the GP for nominal model {name} ({cfg})")
        bar.set_postfix_str(f"{robot}: GP {name}")
        learn(os.path.join(data_root(), cfg), gp_files[name], seed=options["seed"], plant_model=options["plant_model"],
              log=os.path.join(out, f"learn_{name}.log"))
        bar.update()
        log(f"{robot}: trained {os.path.basename(gp_files[name])}")
    entries = []
    robot_name = robot
    for r in spec["runs"]:
        label, cfg, gp = r["label"], r["config"], r.get("gp")
        log(f"{robot}: run {label} ({mode}, {options['duration'] if options['duration'] else 'config'} s)")
        bar.set_postfix_str(f"{robot}: {label}")
        robot_name, entry = run_one(os.path.join(data_root(), cfg), out, mode=mode, duration=options["duration"],
                                    plant_model=options["plant_model"], gp_model=gp_files.get(gp) if gp else None,
                                    settle_s=options["settle"], label=label,
                                    realtime_policy=options["realtime_policy"], lcm_url=options["lcm_url"], log=log)
        entries.append(entry)
        bar.update()
        if video:
            log(f"{robot}: wrote {write_video(out, label)}")
    ramps = sorted({e["reference_ramp_s"] for e in entries})
    if len(ramps) > 1:  # one ramp for every controller of a table (and one statistics window)
        raise RuntimeError(f"{robot}: the runs of one table ramp their references in differently ({ramps} s): "
                           "give every config of the table the same reference_ramp_s")
    write_results(os.path.join(out, "results.json"), robot_name, entries)
    result = {"robot": robot_name, "out": out, "runs": entries}
    for o in spec.get("outputs") or []:
        if o == "table_i":
            result["table_i"] = peic_figures.table_i(entries)
            with open(os.path.join(out_root, "table_i.md"), "w") as f:
                f.write(peic_figures.table_i_markdown(entries))
            log(f"{robot}: wrote {os.path.join(out_root, 'table_i.md')}")
        elif o == "figure_3" and figures:
            peic_figures.figure_3(out, entries, os.path.join(out_root, "fig3.png"))
            log(f"{robot}: wrote fig3.png")
        elif o == "figure_4" and figures:
            peic_figures.figure_4(out, entries, os.path.join(out_root, "fig4.png"))
            log(f"{robot}: wrote fig4.png")
    return result


def paper(robots=None, out="results", *, paper_file=None, realtime=False, realtime_policy="preferred",
          duration=None, plant_model=None, seed=None, settle=None, lcm_url=None, figures=True, video=False,
          verbosity=progress.NORMAL):
    """The paper's experiments of configs/paper.yaml (or paper_file) for robots (default: all of it):
    {robot: {"robot", "out", "runs": [results entries], "table_i" (furuta)}}; with figures, also
    OUT/fig3.png and OUT/fig4.png. Table I (OUT/table_i.md) is written either way."""
    log = progress.Log(verbosity, stream=sys.stdout)
    paper_file = paper_file or os.path.join(data_root(), "configs", "paper.yaml")
    spec = load_paper(paper_file)
    robots = list(spec) if robots is None else [robots] if isinstance(robots, str) else list(robots)
    for robot in robots:
        if robot not in spec:
            raise RuntimeError(f"{paper_file}: no experiments for {robot} (it has {', '.join(spec)})")
    if plant_model and len(robots) > 1:
        raise RuntimeError("--plant-model names one robot's MJCF: use it with furuta or leg, not all")
    options = dict(realtime=realtime, realtime_policy=realtime_policy, duration=duration, plant_model=plant_model,
                   seed=seed, settle=settle, lcm_url=lcm_url)
    steps = sum(len(spec[r].get("gp_models") or []) + len(spec[r]["runs"]) for r in robots)
    results = {}
    with log.bar(total=steps, desc="peic_experiment", unit="step") as bar:
        for robot in robots:
            results[robot] = run_robot(robot, spec[robot], out, options, log, bar, figures=figures, video=video)
    log(f"done: results in {out}")
    return results


def furuta(out="results", **options):
    """Table I and Fig. 3 (paper(["furuta"], ...)): the Furuta's results."""
    return paper(["furuta"], out, **options)["furuta"]


def leg(out="results", **options):
    """Fig. 4 (paper(["leg"], ...)): the leg's results."""
    return paper(["leg"], out, **options)["leg"]


def all(out="results", **options):  # noqa: A001 (peic_experiment all)
    """Table I, Fig. 3 and Fig. 4: every robot of configs/paper.yaml, {robot: results}."""
    return paper(None, out, **options)


def cmd_paper(a):
    paper(None if a.cmd == "all" else [a.cmd], a.out, paper_file=a.paper, realtime=a.realtime,
          realtime_policy=a.realtime_policy, duration=a.duration, plant_model=a.plant_model, seed=a.seed,
          settle=a.settle, lcm_url=a.lcm_url, video=a.video, verbosity=progress.verbosity(a))
    return 0


def add_common(parser):
    parser.add_argument("--lcm-url", metavar="URL",
                        help="run on this LCM URL (e.g. udpm://239.255.76.67:7667?ttl=0) instead of a private one, "
                             "to watch it with scripts/lcm-spy; the URL in use is printed either way")
    progress.add_arguments(parser)


def main(argv=None):
    p = argparse.ArgumentParser(prog="peic_experiment", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="one experiment config as two processes over LCM")
    r.add_argument("config")
    r.add_argument("--out", default="out/run", help="output directory (default out/run)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--lockstep", action="store_true", help="deterministic: the plant waits for each command (default)")
    g.add_argument("--realtime", action="store_true", help="plant paced by the wall clock, controller at a fixed rate")
    r.add_argument("--realtime-policy", default="preferred", choices=["ignore", "preferred", "required"])
    r.add_argument("--duration", type=float, help="seconds of plant time (default: the config's)")
    r.add_argument("--plant-model", help="another MJCF of the same robot")
    r.add_argument("--gp-model", help="GP model file for a GP-based controller (default: the config's)")
    r.add_argument("--settle", type=float, default=None,
                   help="statistics over t >= SETTLE s (default: the end of the config's reference ramp)")
    r.add_argument("--name", help="run label (file prefix; default: the config's file name)")
    r.add_argument("--video", action="store_true", help="also a video of the run, LABEL.mp4 (peic_replay)")
    add_common(r)
    r.set_defaults(func=cmd_run)
    for name, what in (("furuta", "Table I and Fig. 3"), ("leg", "Fig. 4"), ("all", "Table I, Fig. 3 and Fig. 4")):
        e = sub.add_parser(name, help=f"the paper's {what}: collect, train, run, tabulate, plot")
        e.add_argument("--out", default="results", help="output directory (default results)")
        e.add_argument("--paper", default=None,
                       help="the experiments as data (default: configs/paper.yaml)")
        g = e.add_mutually_exclusive_group()
        g.add_argument("--lockstep", action="store_true", help="deterministic, as fast as the machine allows (default)")
        g.add_argument("--realtime", action="store_true", help="plant paced by the wall clock (30 s per run)")
        e.add_argument("--realtime-policy", default="preferred", choices=["ignore", "preferred", "required"])
        e.add_argument("--duration", type=float, help="seconds per run (default: the configs', 30)")
        e.add_argument("--plant-model", help="another MJCF of the same robot, for data collection and every run")
        e.add_argument("--seed", type=int, help="seed of the GP training (default: peic_learn's)")
        e.add_argument("--video", action="store_true", help="also a video of each run, ROBOT/LABEL.mp4 (peic_replay)")
        e.add_argument("--settle", type=float, default=None,
                       help="statistics over t >= SETTLE s (default: the end of the configs' reference ramp, one for all "
                            "runs of a table)")
        add_common(e)
        e.set_defaults(func=cmd_paper)
    a = p.parse_args(argv)

    def on_term(signum, frame):  # as Ctrl-C: unwinds through every run's teardown
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, on_term)
    try:
        return a.func(a)
    except (RuntimeError, ValueError, OSError) as e:
        print(f"peic_experiment: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("peic_experiment: interrupted: every process of the run was stopped", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
