"""Compile MuJoCo Warp's kernels for every group of a multi-env, one process per group, in parallel.

    python benchmarks/warp_warm.py --groups multi_osc --batch 8196 [12000 ...] [--jobs 12]
        [--warp-graph-mode M] [--warp-substep split|forward]

Warp compiles a kernel module the first time it is launched, one module after another: inside a
multi-env's first call, the 12 groups' kernels (each scene has its own: its sizes are compiled
in) compile one group after another, a CCD kernel alone 27-40 s on an H100 and 83-103 s on an
H200 (sessions 27-28). This script starts one process per group that builds that group's env
with the same config at the same batch and runs its reset, one env step and one mjx.step, so
every kernel that group's programs launch is compiled into Warp's kernel cache (~/.cache/warp),
the groups side by side. The kernels depend on a group's batch too (on this CPU, Sawyer Lift and
IIWA Door warmed at 2 worlds each left bench_env one module to compile at 4 worlds each, none at
2), so give every total batch the next commands use (bench_env's and training's 8196, the
evaluation's 12 x 1000). Run it before, or beside, the command that needs the kernels (e.g.
warp_suite's `warm` stage: in the background while the env's XLA programs compile); that
command then finds them cached. The children take no preallocated GPU memory
(XLA_PYTHON_CLIENT_PREALLOCATE=false). A child that runs out of GPU memory beside the others
(session 29, H100: 8 of 12 groups at 8192 worlds each, beside bench_env) runs again after them,
one at a time.

On a CPU it compiles the CPU kernels the same way (the check that a warmed cache leaves nothing
to compile: benchmarks/results/cpu_s28/warp_warm.sh and its .log).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time


def _child(args) -> int:
    from manimorph_jax import xla_env

    xla_env.configure()  # before jax starts its backends (jaxlib 0.10's CPU flags)
    import jax

    from manimorph_jax import env as env_lib
    from manimorph_jax import multi_env as menv
    from manimorph_jax.layout import A_SLOT, N_MAX
    from mujoco import mjx

    t0 = time.perf_counter()
    cfg = env_lib.EnvConfig(control=args.one.split(":")[0], impl="warp",
                            warp_graph_mode=args.warp_graph_mode, warp_substep=args.warp_substep)
    me = menv.make_multi_env(args.one, args.batch, cfg)
    key = jax.random.PRNGKey(0)
    state = jax.jit(me.reset)(key)
    a = jax.random.uniform(key, (me.batch, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)
    state = jax.block_until_ready(jax.jit(me.step)(state, a))
    m = me.groups[0].env.mjx_model
    jax.block_until_ready(jax.jit(jax.vmap(lambda d: mjx.step(m, d)))(state.groups[0].data))
    print(f"warp_warm: {args.one} ({me.batch} worlds) warm in {time.perf_counter() - t0:.1f} s",
          flush=True)
    return 0


def _out_of_memory(output: str) -> bool:
    """Whether a child's output says the GPU ran out of memory (Warp's or XLA's words)."""
    return any(w in output for w in ("out of memory", "Failed to allocate", "RESOURCE_EXHAUSTED"))


def main(argv: list[str] | None = None) -> int:
    from manimorph_jax.config import WARP_GRAPH_MODES, WARP_SUBSTEPS

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--groups", default="multi_osc", help="a group set (multi_env.groups_for)")
    p.add_argument("--batch", type=int, nargs="+", default=[8196],
                   help="total worlds, split as the env splits them; several: each of them")
    p.add_argument("--jobs", type=int, default=None, help="processes at once (default: one per group and batch, at most one per CPU)")
    p.add_argument("--warp-graph-mode", default=None, choices=WARP_GRAPH_MODES)
    p.add_argument("--warp-substep", default="split", choices=WARP_SUBSTEPS)
    p.add_argument("--one", default=None, help=argparse.SUPPRESS)  # a child: one group's spec
    args = p.parse_args(argv)
    if args.one is not None:
        args.batch = args.batch[0]
        return _child(args)

    from manimorph_jax import multi_env as menv

    try:
        specs = [s for b in args.batch for s in menv.groups_for(args.groups, b)]
    except ValueError as e:
        p.error(str(e))
    jobs = jobs0 = args.jobs or min(len(specs), os.cpu_count() or 1)
    env = dict(os.environ, XLA_PYTHON_CLIENT_PREALLOCATE="false", PYTHONUNBUFFERED="1")
    t0 = time.perf_counter()
    pending = [(f"{s.control}:{s.robot}_{s.task}", s.batch) for s in specs]
    running: list[tuple[str, int, subprocess.Popen]] = []
    failed, retry = [], []
    while pending or running or retry:
        if not pending and not running:  # out of memory beside the others: again, one at a time
            pending, retry, jobs = retry, [], 1
            print(f"warp_warm: {len(pending)} group(s) ran out of GPU memory beside the others; "
                  "again one at a time", flush=True)
        while pending and len(running) < jobs:
            one, b = pending.pop(0)
            cmd = [sys.executable, __file__, "--one", one, "--batch", str(b),
                   "--warp-substep", args.warp_substep]
            if args.warp_graph_mode:
                cmd += ["--warp-graph-mode", args.warp_graph_mode]
            running.append((one, b, subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE,
                                                     stderr=subprocess.STDOUT, text=True)))
        time.sleep(0.5)
        for item in list(running):
            one, b, proc = item
            if proc.poll() is None:
                continue
            running.remove(item)
            out = proc.stdout.read()
            lines = [ln for ln in out.splitlines() if ln.startswith("warp_warm:")]
            if proc.returncode != 0 and jobs > 1 and _out_of_memory(out):
                retry.append((one, b))
                print(f"warp_warm: {one} ({b} worlds) ran out of GPU memory; retried later", flush=True)
            elif proc.returncode != 0:
                failed.append(one)
                tail = "\n".join(out.strip().splitlines()[-5:])
                print(f"warp_warm: {one} failed (exit {proc.returncode}):\n{tail}", flush=True)
            else:
                print(lines[-1] if lines else f"warp_warm: {one} done", flush=True)
    print(f"warp_warm: {len(specs) - len(failed)} of {len(specs)} groups warm in "
          f"{time.perf_counter() - t0:.1f} s ({jobs0} at once)", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
