"""Learning curves from run directories: success and return vs env steps, per robot x task.

    python -m manimorph_jax.plots RUN [RUN ...] [--out runs/plots/] [--smooth 5] [NAME=RUN ...]

Reads each run's metrics.csv (logging_utils.MetricsLogger: one row per logged iteration with
`env_steps`, `train/return`, `train/success`, `train/success/<task>`, and, where the training
loop logs them, per-group `train/success/<Robot>_<task>` / `train/return/<Robot>_<task>`) and
config.json (its groups and network decide the panel and the line label). Writes
learning_success.png and learning_return.png: a grid of robot (rows) x task (columns) panels,
one line per method; several runs of one method (seeds) are drawn as their mean with a band
between the lowest and highest run, on the env-step grid of the shortest run.

A run's series for a panel, in order of preference: its per-group column; for a run with one
robot its per-task column (success) or overall column (return, one group only); otherwise the
panel shows the run's per-task success averaged over robots, labelled "(all robots)".
Matplotlib runs with the Agg backend (no display needed).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from manimorph_jax import layout


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


class PlotError(ValueError):
    """A run directory without metrics.csv / config.json, or no plottable data (one line)."""


def read_metrics(run_dir: str | Path) -> dict[str, np.ndarray]:
    """metrics.csv as column -> float array (NaN where a row has no value).

    Raises:
      PlotError: no metrics.csv, or it has no env_steps column.
    """
    path = Path(run_dir) / "metrics.csv"
    if not path.is_file():
        raise PlotError(f"no metrics.csv in {run_dir}")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or "env_steps" not in rows[0]:
        raise PlotError(f"{path} has no rows with an env_steps column")

    def num(v):
        try:
            return float(v)
        except (TypeError, ValueError):
            return float("nan")

    return {k: np.array([num(r.get(k)) for r in rows]) for k in rows[0]}


def run_info(run_dir: str | Path) -> dict[str, Any]:
    """Experiment name, method label and (robot, task, control) groups from config.json."""
    path = Path(run_dir) / "config.json"
    if not path.is_file():
        raise PlotError(f"no config.json in {run_dir}")
    data = json.loads(path.read_text())
    net = data.get("net", {})
    method = str(net.get("__class__", "?")).replace("Config", "")
    if net.get("variant") == "all_nodes":
        method = "All Nodes"
    if net.get("late_fusion"):
        method += " (late fusion)"
    groups = [(g["robot"], g["task"], g["control"]) for g in data.get("env", {}).get("groups", [])]
    return {"experiment": data.get("name", "?"), "method": method, "groups": groups}


def series(metrics: dict[str, np.ndarray], groups: Sequence[tuple[str, str, str]], robot: str,
           task: str, what: str) -> tuple[np.ndarray, str] | None:
    """(values [rows], note) of `what` ("success" or "return") for one robot x task panel.

    Returns None when the run has no such group or no column for it.
    """
    if not any(r == robot and t == task for r, t, _ in groups):
        return None
    for col in (f"train/{what}/{robot}_{task}",):
        if col in metrics and np.isfinite(metrics[col]).any():
            return metrics[col], ""
    robots = {r for r, _, _ in groups}
    if what == "success":
        col = f"train/success/{task}"
        if col in metrics and np.isfinite(metrics[col]).any():
            return metrics[col], "" if len(robots) == 1 else " (all robots)"
    if len(groups) == 1 and f"train/{what}" in metrics:
        return metrics[f"train/{what}"], ""
    return None


def _smooth(y: np.ndarray, k: int) -> np.ndarray:
    if k <= 1:
        return y
    out = np.empty_like(y)
    for i in range(len(y)):
        w = y[max(0, i - k + 1): i + 1]
        w = w[np.isfinite(w)]
        out[i] = w.mean() if w.size else np.nan
    return out


def learning_curves(runs: Sequence[str | Path], out_dir: str | Path, *,
                    labels: dict[str, str] | None = None, smooth: int = 1,
                    dpi: int = 80) -> list[Path]:
    """Writes learning_success.png and learning_return.png for the runs.

    Args:
      runs: run directories.
      out_dir: where the PNGs go.
      labels: run dir (as given) -> line label; default: the network family of config.json.
      smooth: trailing moving-average window (logged rows).
      dpi: figure resolution.

    Returns:
      The written paths.

    Raises:
      PlotError: a run without metrics/config, or nothing to plot.
    """
    plt = pyplot()
    labels = labels or {}
    loaded = []
    for r in runs:
        info = run_info(r)
        loaded.append((labels.get(str(r), info["method"]), info, read_metrics(r)))
    robots = [x for x in layout.ROBOTS if any(x == g[0] for _, i, _ in loaded for g in i["groups"])]
    tasks = [x for x in layout.TASKS if any(x == g[1] for _, i, _ in loaded for g in i["groups"])]
    if not robots or not tasks:
        raise PlotError("the runs' config.json files name no robot x task groups")
    methods = list(dict.fromkeys(lab for lab, _, _ in loaded))
    colors = {m: f"C{i % 10}" for i, m in enumerate(methods)}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for what, ylabel in (("success", "success rate"), ("return", "episode return")):
        fig, axes = plt.subplots(len(robots), len(tasks), squeeze=False, sharex=True,
                                 figsize=(3.2 * len(tasks), 2.2 * len(robots)), dpi=dpi)
        drawn = 0
        for i, robot in enumerate(robots):
            for j, task in enumerate(tasks):
                ax = axes[i][j]
                for method in methods:
                    curves, note = [], ""
                    for lab, info, m in loaded:
                        if lab != method:
                            continue
                        s = series(m, info["groups"], robot, task, what)
                        if s is None:
                            continue
                        y, note = s
                        x = m["env_steps"]
                        ok = np.isfinite(x) & np.isfinite(y)
                        if ok.sum() >= 1:
                            curves.append((x[ok], _smooth(y[ok], smooth)))
                    if not curves:
                        continue
                    drawn += 1
                    if len(curves) == 1:
                        ax.plot(*curves[0], color=colors[method], label=method + note, lw=1.2)
                        continue
                    end = min(c[0][-1] for c in curves)
                    grid = np.linspace(max(c[0][0] for c in curves), end, 100)
                    ys = np.stack([np.interp(grid, cx, cy) for cx, cy in curves])
                    ax.plot(grid, ys.mean(0), color=colors[method], lw=1.2,
                            label=f"{method}{note} (n={len(curves)})")
                    ax.fill_between(grid, ys.min(0), ys.max(0), color=colors[method], alpha=0.2)
                ax.set_title(f"{robot} {task}", fontsize=8)
                ax.tick_params(labelsize=7)
                if what == "success":
                    ax.set_ylim(-0.02, 1.02)
                if j == 0:
                    ax.set_ylabel(ylabel, fontsize=7)
                if i == len(robots) - 1:
                    ax.set_xlabel("env steps", fontsize=7)
                if ax.lines:
                    ax.legend(fontsize=6, loc="best")
        if drawn == 0:
            plt.close(fig)
            continue
        fig.tight_layout()
        path = out_dir / f"learning_{what}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    if not written:
        raise PlotError("no success or return series found in the runs' metrics.csv")
    return written


def main(argv: list[str] | None = None) -> int:
    """CLI entry (impure: reads runs, writes PNGs)."""
    p = argparse.ArgumentParser(prog="python -m manimorph_jax.plots",
                                description="Learning curves (success, return vs env steps) from run directories.")
    p.add_argument("runs", nargs="+", help="run directories (runs/<exp>/<name>); NAME=DIR sets a label")
    p.add_argument("--out", default="runs/plots", help="output directory (default runs/plots/)")
    p.add_argument("--smooth", type=int, default=1, help="moving-average window in logged rows")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    runs, labels = [], {}
    for r in args.runs:
        if "=" in r and not Path(r).exists():
            name, _, r = r.partition("=")
            labels[r] = name
        runs.append(r)
    try:
        paths = learning_curves(runs, args.out, labels=labels, smooth=args.smooth)
    except (PlotError, json.JSONDecodeError) as e:
        print(f"error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(map(str, paths)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
