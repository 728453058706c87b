#!/usr/bin/env python3
"""Fit the belief's free parameters on simulated trials of the built-in scenes.

Runs `goalfilter eval --conditions ours` once per point of a grid of observation settings
(each written as a config file), reads `statistics.json` and prints, per point and analysis
group, the figures the fit is judged on: the log score (mean natural log of the true goal's
weight per step: the predictive log-likelihood of the true goal, the criterion), the
paper's accuracy, per-goal recognition, MAP changes per goal (mean, and a trial's median), the
expected calibration error and the threshold's precision. The point with the best log score
pooled over the groups is printed last.

    python3 scripts/fit_belief.py [--binary target/release/goalfilter] \
        [--grid beta_per_s=10,3,1 switch_rate_per_s=0,0.3,1 merge.rule=carry_over \
                merge.posterior_share=0.25,0.5] [--participants 12] [--seed 1]

Only the standard library is used. Nothing here is read by goalfilter itself.
"""

import argparse
import itertools
import json
import os
import subprocess
import sys
import tempfile


def metric(group, name):
    for m in group["metrics"]:
        if m["metric"] == name:
            for condition, value in m["by_condition"]:
                if condition == "ours" and value is not None:
                    return value[0]
    return None


def calibration(group):
    for c in group.get("calibration", []):
        if c["condition"] == "ours":
            return (c["calibration_error"], c["threshold_precision"],
                    c.get("median_map_changes_per_goal"))
    return None, None, None


def run_point(binary, settings, participants, seed, workdir):
    name = "_".join(f"{k}={v}" for k, v in settings.items())
    config = os.path.join(workdir, name + ".toml")
    # A key is `field` of [observation] or `section.field`; strings are quoted, true/false and
    # numbers written as they are.
    sections = {}
    for k, v in settings.items():
        section, _, field = k.rpartition(".")
        sections.setdefault(section or "observation", []).append((field, v))
    with open(config, "w") as f:
        for section, fields in sections.items():
            f.write(f"[{section}]\n")
            for field, v in fields:
                try:
                    value = float(v)
                except ValueError:
                    value = v if v in ("true", "false") else f'"{v}"'
                f.write(f"{field} = {value}\n")
    out = os.path.join(workdir, name)
    subprocess.run(
        [binary, "eval", "--conditions", "ours", "--participants", str(participants),
         "--seed", str(seed), "--config", config, "--out", out],
        check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "statistics.json")) as f:
        groups = json.load(f)
    rows = []
    for g in groups:
        ece, precision, median_changes = calibration(g)
        rows.append({
            "group": g["group"]["name"],
            "log_score": metric(g, "log_score"),
            "accuracy": metric(g, "goal_accuracy"),
            "recognition": metric(g, "goal_recognition"),
            "map_changes": metric(g, "map_changes_per_goal"),
            "median_changes": median_changes,
            "ece": ece,
            "precision": precision,
            "success": metric(g, "success_rate"),
            "control_s": metric(g, "control_time_s"),
        })
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--binary", default="target/release/goalfilter")
    p.add_argument("--grid", nargs="+", default=["beta_per_s=10,3,1", "switch_rate_per_s=0,0.3,1"])
    p.add_argument("--participants", type=int, default=12)
    p.add_argument("--seed", type=int, default=1)
    args = p.parse_args()
    axes = []
    for spec in args.grid:
        key, values = spec.split("=", 1)
        axes.append([(key, v) for v in values.split(",")])
    best = None
    with tempfile.TemporaryDirectory() as workdir:
        for point in itertools.product(*axes):
            settings = dict(point)
            rows = run_point(args.binary, settings, args.participants, args.seed, workdir)
            label = " ".join(f"{k}={v}" for k, v in settings.items())
            for r in rows:
                fmt = lambda v: "-" if v is None else f"{v:.3f}"
                print(f"{label:40} {r['group']:16} log {fmt(r['log_score'])} acc {fmt(r['accuracy'])} "
                      f"rec {fmt(r['recognition'])} changes {fmt(r['map_changes'])} "
                      f"(median {fmt(r['median_changes'])}) "
                      f"ece {fmt(r['ece'])} prec {fmt(r['precision'])} "
                      f"succ {fmt(r['success'])} control {fmt(r['control_s'])}", flush=True)
            scores = [r["log_score"] for r in rows if r["log_score"] is not None]
            pooled = sum(scores) / len(scores) if scores else float("-inf")
            if best is None or pooled > best[0]:
                best = (pooled, label)
    print(f"best log score {best[0]:.3f} at {best[1]}")


if __name__ == "__main__":
    sys.exit(main())
