"""Where a group's physics time goes on the GPU: kernels per control step, their lengths, and how
much of the wall clock the GPU is busy at all.

    python benchmarks/diag_profile.py [--scenes Sawyer_Lift IIWA_Door] [--batches 1 683]
        [--steps 4] [--top 12] [--out DIR]

For each scene and batch it compiles the physics rollout that diag_streams.py's `separate`
variant runs (`steps` control steps of 25 vmapped mjx.step substeps, a uniform random ctrl per
control step, the envs' solver and contact caps), runs it once to warm up, then once under
jax.profiler with a Perfetto trace (jaxlib's own converter: no other package), and reads the
trace: the device's kernel events on its stream lines (count, summed time, the union of their
intervals as the busy time, against the span from its first to its last event), its memory copies (a while_loop's condition comes back to the host as a small
device-to-host copy per iteration), and the kernels with the most summed time. If the GPU is
busy for a small share of the wall, the time is launch and host round trips (what several
streams or fewer kernels would win back); if it is busy throughout, the kernels themselves are
the time. On a CPU the trace has no device kernels (a check of the code path). Results:
DIR/profile.json, the traces under DIR/trace_<scene>_<batch>/, and a table on stdout.
"""

from __future__ import annotations

import argparse
import collections
import gzip
import json
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))


def _events(trace_dir: pathlib.Path) -> list[dict]:
    files = sorted(trace_dir.glob("**/perfetto_trace.json.gz"))
    if not files:
        raise FileNotFoundError(f"no perfetto_trace.json.gz under {trace_dir}")
    d = json.load(gzip.open(files[-1]))
    return d["traceEvents"] if isinstance(d, dict) else d


def summarize(events: list[dict], steps: int, top: int) -> dict:
    """Kernel and copy statistics of the device tracks of one Perfetto trace."""
    names = {e["pid"]: e["args"]["name"] for e in events
             if e.get("ph") == "M" and e.get("name") == "process_name"}
    device = {pid for pid, n in names.items() if n.startswith("/device:")}
    threads = {(e["pid"], e["tid"]): e["args"]["name"] for e in events
               if e.get("ph") == "M" and e.get("name") == "thread_name"}
    line_of = lambda e: threads.get((e["pid"], e["tid"]), str(e["tid"]))
    on_device = [e for e in events if e.get("ph") == "X" and e.get("pid") in device]
    lines = collections.Counter(line_of(e) for e in on_device)
    # A GPU's plane has one line per stream ("Stream #N...") with the kernels and copies, and
    # derived lines (XLA Ops, XLA Modules, Steps, ...) that repeat their intervals: count the
    # stream lines only, where there are any.
    stream_lines = {ln for ln in lines if ln.startswith("Stream")}
    spans = [e for e in on_device if not stream_lines or line_of(e) in stream_lines]
    copies = [e for e in spans if "memcpy" in e["name"].lower()]
    kernels = [e for e in spans if "memcpy" not in e["name"].lower()]
    # The device's span: first to last event on its streams (the idle gaps in between are the
    # time the GPU waits for launches and the host).
    wall = (max(e["ts"] + e.get("dur", 0.0) for e in spans) - min(e["ts"] for e in spans)) if spans else 0.0
    busy, end = 0.0, -1.0
    for e in sorted(kernels, key=lambda e: e["ts"]):  # union of the kernels' intervals
        a, b = e["ts"], e["ts"] + e.get("dur", 0.0)
        if a >= end:
            busy, end = busy + (b - a), b
        elif b > end:
            busy, end = busy + (b - end), b
    by_name: dict[str, list[float]] = collections.defaultdict(list)
    for e in kernels:
        by_name[e["name"]].append(e.get("dur", 0.0))
    streams = collections.Counter(line_of(e) for e in kernels)
    d2h = [e for e in copies if any(t in e["name"].lower() for t in ("dtoh", "d2h", "devicetohost"))]
    total = sum(e.get("dur", 0.0) for e in kernels)
    return {
        "device_tracks": sorted(names[p] for p in device),
        "kernels": len(kernels), "kernels_per_control_step": len(kernels) / steps,
        "kernel_us_total": total, "mean_kernel_us": total / len(kernels) if kernels else None,
        "busy_us": busy, "wall_us": wall, "busy_share": busy / wall if wall else None,
        "copies": len(copies), "copies_per_control_step": len(copies) / steps,
        "d2h_copies": len(d2h), "copy_names": sorted({e["name"] for e in copies})[:8],
        "streams": dict(streams), "device_lines": dict(lines),
        "top": sorted(([n, len(v), sum(v)] for n, v in by_name.items()), key=lambda r: -r[2])[:top],
    }


def profile(scene: str, batch: int, steps: int, top: int, out: pathlib.Path) -> dict:
    import jax

    import diag_streams

    [(fn, args)] = diag_streams._programs("separate", diag_streams._groups([scene], batch), steps)
    t = time.perf_counter()
    compiled = fn.lower(*args).compile()
    compile_s = time.perf_counter() - t
    jax.block_until_ready(compiled(*args))  # warm-up
    t = time.perf_counter()
    jax.block_until_ready(compiled(*args))
    plain_s = time.perf_counter() - t
    trace_dir = out / f"trace_{scene}_{batch}"
    jax.profiler.start_trace(str(trace_dir), create_perfetto_trace=True)
    try:
        jax.block_until_ready(compiled(*args))
    finally:
        jax.profiler.stop_trace()
    res = {"scene": scene, "batch": batch, "steps": steps, "compile_s": compile_s,
           "ms_per_control_step": 1e3 * plain_s / steps,
           **summarize(_events(trace_dir), steps, top)}
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["Sawyer_Lift", "IIWA_Door"])
    p.add_argument("--batches", nargs="+", type=int, default=[1, 683])
    p.add_argument("--steps", type=int, default=4, help="control steps in the profiled call")
    p.add_argument("--top", type=int, default=12, help="kernels listed by summed time")
    p.add_argument("--out", default="benchmarks/results/profile")
    args = p.parse_args(argv)
    import diag_streams

    diag_streams.check_scenes(p, args.scenes)
    from manimorph_jax import xla_env

    xla_env.configure()
    import jax

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for scene in args.scenes:
        for b in args.batches:
            r = profile(scene, b, args.steps, args.top, out)
            rows.append(r)
            print(json.dumps({k: v for k, v in r.items() if k != "top"}), flush=True)
            (out / "profile.json").write_text(json.dumps(
                {"device": str(jax.devices()[0].device_kind), "rows": rows}, indent=2))
    print(f"\n{'scene':<14} {'worlds':>6} {'ms/step':>8} {'kernels/step':>12} {'mean us':>8} "
          f"{'busy':>6} {'copies/step':>11}")
    for r in rows:
        mean = f"{r['mean_kernel_us']:.1f}" if r["mean_kernel_us"] else "-"
        busy = f"{r['busy_share']:.2f}" if r["busy_share"] is not None else "-"
        print(f"{r['scene']:<14} {r['batch']:>6} {r['ms_per_control_step']:>8.2f} "
              f"{r['kernels_per_control_step']:>12.0f} {mean:>8} {busy:>6} {r['copies_per_control_step']:>11.1f}")
    for r in rows:
        if r["top"]:
            print(f"\n{r['scene']} at {r['batch']} worlds, kernels by summed time (name, count, us):")
            for name, n, us in r["top"]:
                print(f"  {us:>10.0f} us  {n:>6}  {name[:90]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
