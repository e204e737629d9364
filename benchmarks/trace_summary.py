"""Summary of a JAX profiler trace's GPU work: kernels launched, device busy time, idle gaps.

    python benchmarks/trace_summary.py TRACE_DIR_OR_FILE [--per N] [--top 15]

Reads the `perfetto_trace.json.gz` that `jax.profiler.trace(dir, create_perfetto_trace=True)`
writes (the newest under the directory) and keeps the events of the GPU's stream lines (CUPTI's
kernels and copies, Warp's graph kernels among them). Reports their count, the time any of them
ran (the union of their intervals: device busy), the span from the first start to the last end,
the idle share of that span (launch gaps and host waits), and the kernels by total time, each
divided by `per` (e.g. the control steps the traced call ran). A launch-bound program shows many
short kernels and a large idle share; bench_substep's `--profile` traces each of its programs.
"""

from __future__ import annotations

import argparse
import gzip
import json
import pathlib
import sys


def find_trace(path: str | pathlib.Path) -> pathlib.Path:
    """The perfetto trace at `path` (a file, or the newest under a directory)."""
    p = pathlib.Path(path)
    if p.is_file():
        return p
    found = sorted(p.glob("**/perfetto_trace.json.gz"), key=lambda f: f.stat().st_mtime)
    if not found:
        raise FileNotFoundError(f"no perfetto_trace.json.gz under {p}")
    return found[-1]


def _union_us(intervals: list[tuple[float, float]]) -> float:
    total, end = 0.0, float("-inf")
    for a, b in sorted(intervals):
        if b <= end:
            continue
        total += b - max(a, end)
        end = b
    return total


def summarize(events: list[dict], per: int = 1, top: int = 15) -> dict | None:
    """GPU stream events of a trace's event list -> summary (None: the trace has no GPU line).

    Times in ms, divided by `per`; `top`: [(name, ms per `per`, launches per `per`)].
    """
    procs = {e["pid"]: e.get("args", {}).get("name", "") for e in events
             if e.get("ph") == "M" and e.get("name") == "process_name"}
    threads = {(e["pid"], e["tid"]): e.get("args", {}).get("name", "") for e in events
               if e.get("ph") == "M" and e.get("name") == "thread_name"}
    gpus = {pid for pid, name in procs.items() if "/device:GPU" in name}
    if not gpus:
        return None
    dev = [e for e in events if e.get("ph") == "X" and e.get("pid") in gpus]
    streams = [e for e in dev if threads.get((e["pid"], e["tid"]), "").startswith("Stream")]
    kern = streams or dev  # no stream lines named: every device event
    if not kern:
        return {"events": 0, "busy_ms": 0.0, "span_ms": 0.0, "idle_share": None, "top": []}
    iv = [(float(e["ts"]), float(e["ts"]) + float(e.get("dur", 0.0))) for e in kern]
    busy = _union_us(iv)
    span = max(b for _, b in iv) - min(a for a, _ in iv)
    by: dict[str, list[float]] = {}
    for e in kern:
        s = by.setdefault(e["name"], [0.0, 0])
        s[0] += float(e.get("dur", 0.0))
        s[1] += 1
    rows = sorted(by.items(), key=lambda kv: -kv[1][0])[:top]
    lines: dict[str, int] = {}
    for e in dev:  # the GPU's lines and their event counts, to check what `kern` kept
        t = threads.get((e["pid"], e["tid"]), str(e["tid"]))
        lines[t] = lines.get(t, 0) + 1
    return {"lines": lines, "events": len(kern) / per, "busy_ms": busy / 1e3 / per, "span_ms": span / 1e3 / per,
            "idle_share": 1.0 - busy / span if span > 0 else 0.0, "distinct": len(by),
            "top": [(n, d / 1e3 / per, c / per) for n, (d, c) in rows]}


def load_events(path: str | pathlib.Path) -> list[dict]:
    with gzip.open(find_trace(path), "rt") as f:
        data = json.load(f)
    return data["traceEvents"] if isinstance(data, dict) else data


def format_summary(s: dict | None, top: int = 5) -> str:
    if s is None:
        return "no GPU events in the trace"
    head = (f"{s['events']:.0f} GPU events, busy {s['busy_ms']:.2f} ms of a {s['span_ms']:.2f} ms "
            f"span (idle {100 * (s['idle_share'] or 0):.0f} %)")
    return head + "".join(f"\n    {ms:8.3f} ms {c:6.0f} x  {n[:90]}" for n, ms, c in s["top"][:top])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("trace", help="a perfetto_trace.json.gz or a directory holding one")
    p.add_argument("--per", type=int, default=1, help="divide counts and times by this")
    p.add_argument("--top", type=int, default=15)
    args = p.parse_args(argv)
    try:
        events = load_events(args.trace)
    except (FileNotFoundError, OSError, ValueError) as e:
        print(f"trace_summary: {e}", file=sys.stderr)
        return 2
    print(format_summary(summarize(events, args.per, args.top), args.top))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
