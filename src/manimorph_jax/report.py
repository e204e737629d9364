"""Comparison report across runs and methods: the paper's Table I with mean ± std over seeds.

    python -m manimorph_jax.report RUN_OR_EVAL [...] [--mode deterministic] [--out runs/report.md]
                                   [NAME=RUN ...]

Each argument is a run directory whose `make eval` output exists (<run>/eval/eval.json) or an
eval.json file / directory holding one. Runs are grouped by method (the network family of the
run's config, e.g. "ManiMorph", "All Nodes", "MetaMorph", "ModuMorph", or --label); a run
contributes to the (control, task) cells of its groups. Per run, a cell's value is the success
rate averaged over its robots; the report's cell is the mean ± std of those values over the
method's runs (seeds). The std is the population std (0 for one run); n is shown per cell when
the methods' seed counts differ. Below Table I: per robot x task success (mean ± std over seeds)
per method, and the list of evaluated runs. Writes markdown (and report.json next to it).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from manimorph_jax import evaluate


class ReportError(ValueError):
    """A missing or unreadable eval.json (one line)."""


def find_eval(path: str | Path) -> Path:
    """The eval.json of a run dir, an eval dir or the file itself."""
    p = Path(path)
    for cand in (p, p / "eval.json", p / "eval" / "eval.json"):
        if cand.is_file():
            return cand
    raise ReportError(f"no eval.json for {p}; run `make eval CKPT={p}` first")


def load_eval(path: str | Path) -> dict[str, Any]:
    """Reads an eval.json written by manimorph_jax.evaluate."""
    f = find_eval(path)
    try:
        data = json.loads(f.read_text())
    except json.JSONDecodeError as e:
        raise ReportError(f"cannot read {f}: {e.msg} at line {e.lineno}") from None
    if "results" not in data:
        raise ReportError(f"{f} has no results (not written by manimorph_jax.evaluate?)")
    data["_path"] = str(f)
    return data


def per_run_cells(data: dict[str, Any], mode: str) -> dict[tuple[str, str], float]:
    """(control, task) -> success averaged over the run's robots, for one mode."""
    rows = data["results"].get(mode)
    if rows is None:
        raise ReportError(f"{data['_path']} has no {mode!r} results; has: {', '.join(data['results'])}")
    return {k: float(np.mean(v)) for k, v in evaluate.table_cells(rows).items()}


def aggregate(evals: Sequence[tuple[str, dict[str, Any]]], mode: str) -> dict[str, Any]:
    """Method -> {"cells": (control, task) -> [per-run values], "groups": name -> [values], runs}."""
    out: dict[str, Any] = {}
    for label, data in evals:
        m = out.setdefault(label, {"cells": {}, "groups": {}, "runs": []})
        m["runs"].append(data["_path"])
        for k, v in per_run_cells(data, mode).items():
            m["cells"].setdefault(k, []).append(v)
        for r in data["results"][mode]:
            m["groups"].setdefault(r["group"], []).append(float(r["success"]))
    return out


def _pm(values: Sequence[float], n_shown: bool) -> str:
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return "-"
    s = f"{100 * np.mean(v):.1f}±{100 * np.std(v):.1f}"
    return s + (f" (n={len(v)})" if n_shown else "")


def render(agg: dict[str, Any], mode: str) -> str:
    """The report's markdown."""
    counts = {len(v) for m in agg.values() for v in m["cells"].values()}
    n_shown = len(counts) > 1
    cols = evaluate.TABLE_COLUMNS
    lines = [f"# Comparison report ({mode} evaluation)", "",
             "Success rate (%); per run, a cell is the success averaged over the run's robots; "
             "shown: mean ± std over runs (seeds).", "",
             "| Method | " + " | ".join(f"{c.upper()} {t.capitalize()}" for c, t in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for method, m in agg.items():
        lines.append(f"| {method} | " + " | ".join(_pm(m["cells"].get(c, []), n_shown) for c in cols) + " |")
    lines += ["", "## Per robot x task (success %, mean ± std over runs)", ""]
    groups = list(dict.fromkeys(g for m in agg.values() for g in m["groups"]))
    lines += ["| group | " + " | ".join(agg) + " |", "|---|" + "---|" * len(agg)]
    for g in groups:
        lines.append(f"| {g} | " + " | ".join(_pm(m["groups"].get(g, []), n_shown) for m in agg.values()) + " |")
    lines += ["", "## Runs", ""]
    for method, m in agg.items():
        for r in m["runs"]:
            lines.append(f"- {method}: {r}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """CLI entry (impure: reads eval.json files, writes the report)."""
    p = argparse.ArgumentParser(prog="python -m manimorph_jax.report",
                                description="Table I (mean ± std over seeds) from evaluated runs.")
    p.add_argument("runs", nargs="+", help="run dirs / eval dirs / eval.json files; NAME=PATH sets the method label")
    p.add_argument("--mode", default="deterministic", choices=evaluate.MODES)
    p.add_argument("--out", default="runs/report.md")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        evals = []
        for r in args.runs:
            label = None
            if "=" in r and not Path(r).exists():
                label, _, r = r.partition("=")
            data = load_eval(r)
            evals.append((label or data.get("method") or "?", data))
        agg = aggregate(evals, args.mode)
    except ReportError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    text = render(agg, args.mode)
    out.write_text(text)
    js = {m: {"cells": {f"{c}_{t}": v for (c, t), v in a["cells"].items()}, "groups": a["groups"],
              "runs": a["runs"]} for m, a in agg.items()}
    out.with_suffix(".json").write_text(json.dumps({"mode": args.mode, "methods": js}, indent=2) + "\n")
    print(text)
    print(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["ReportError", "aggregate", "find_eval", "load_eval", "per_run_cells", "render"]
