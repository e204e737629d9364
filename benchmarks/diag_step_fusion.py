"""Is a batched mjx.step slower as one fused program than as its stages? Fused vs staged steps.

    python benchmarks/diag_step_fusion.py --scene Jaco_Door --batches 1024 4096 16384 \
        [--variants fused staged stock] [--repeats 3] [--profile DIR] [--out FILE]

Session 7 (H200) measured Jaco_Door at 16384 worlds: the stages of mjx.step jitted and vmapped
one at a time (benchmarks/diag_mjx_stages.py) took about 145 ms together, the whole vmapped
mjx.step 7045 ms; and bench_physics's Door scenes ran 10-30x slower at 1024 and 16384 worlds than
at 4096. This script times one vmapped step per variant and batch, from the same state:
  fused        mjx.step (one program, XLA fuses across stages; with mjx_solver's Hessian);
  staged       controllers.staged_step: the same calls in the same order with
               jax.lax.optimization_barrier between position, velocity, actuation+acceleration,
               solver and integration, so no fusion crosses a stage (what the envs run with
               `EnvConfig.stage_barriers`);
  stock        mjx.step with MJX's own Newton Hessian for the elliptic cone (a dense
               [nefc, nefc] matrix per world; manimorph_jax.mjx_solver replaces it in the other
               two variants).
Session 8 (H100): fused and staged took the same 7.6 s per step at 16384 worlds, with 13,402 MiB
of temporaries: the elliptic-cone Hessian's [nefc, nefc] matrix (mjx_solver's docstring).
Each row: compile seconds, XLA's temp buffer size (memory_analysis), median ms per step and
physics steps/s (timed on the first variant's state after `--check-steps` steps from the
keyframe with small random joint velocities), and the largest difference in qpos/qvel from the
first variant after those steps (the variants compute the same arithmetic; XLA may round
differently).
`--profile DIR` writes a jax.profiler trace of each variant at the largest batch.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

T0 = time.perf_counter()


def stamp(*msg) -> None:
    print(f"[{time.perf_counter() - T0:6.1f} s]", *msg, flush=True)


VARIANTS = ("fused", "staged", "stock")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="Jaco_Door", help="ROBOT_TASK, e.g. Jaco_Door")
    p.add_argument("--batches", type=int, nargs="+", default=[1024, 4096, 16384])
    p.add_argument("--variants", nargs="+", default=list(VARIANTS))
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--check-steps", type=int, default=5)
    p.add_argument("--iterations", type=int, default=None, help="solver cap (default: the envs')")
    p.add_argument("--ls-iterations", type=int, default=None)
    p.add_argument("--profile", default=None, help="directory for jax.profiler traces")
    p.add_argument("--out", default=None, help="JSON results file")
    args = p.parse_args(argv)
    bad = [v for v in args.variants if v not in VARIANTS]
    if bad:
        p.error(f"unknown variant {bad[0]!r}; valid: {', '.join(VARIANTS)}")

    from manimorph_jax import xla_env

    xla_env.configure()
    import jax
    import jax.numpy as jnp
    import numpy as np
    from mujoco import mjx

    from manimorph_jax import scenes
    from manimorph_jax.controllers import step_fn
    from manimorph_jax.env import SOLVER_CAPS, with_solver_caps

    robot, _, task = args.scene.partition("_")
    sc = scenes.load_scene(robot, task.lower())
    caps = (args.iterations or SOLVER_CAPS[0], args.ls_iterations or SOLVER_CAPS[1])
    mx = with_solver_caps(sc.mjx_model, *caps)
    stamp(jax.devices(), f"{args.scene}: nv {sc.mj_model.nv}, ngeom {sc.mj_model.ngeom}, caps {caps}")
    d0 = mjx.make_data(mx).replace(qpos=jnp.asarray(sc.spec.init_qpos))
    rows = []
    for b in args.batches:
        qv = 0.05 * jax.random.normal(jax.random.PRNGKey(0), (b, sc.mj_model.nv))
        # Raw data (no mjx.forward: that would be one more full-scene compile per batch); the
        # first variant's state after `check_steps` steps is what every variant is timed on.
        db = jax.jit(jax.vmap(lambda v: d0.replace(qvel=v)))(qv)
        ref = timed_on = None
        for name in args.variants:
            fn = step_fn(name == "staged", name == "stock")
            t = time.perf_counter()
            c = jax.jit(jax.vmap(lambda d, fn=fn: fn(mx, d))).lower(db).compile()
            compile_s = time.perf_counter() - t
            mem = c.memory_analysis()
            temp = getattr(mem, "temp_size_in_bytes", float("nan")) if mem is not None else float("nan")
            x = db
            for _ in range(args.check_steps):
                x = c(x)
            x = jax.block_until_ready(x)
            timed_on = x if timed_on is None else timed_on
            ts = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                jax.block_until_ready(c(timed_on))
                ts.append(time.perf_counter() - t)
            ms = 1e3 * float(np.median(ts))
            state = np.concatenate([np.asarray(x.qpos), np.asarray(x.qvel)], -1)
            ref = state if ref is None else ref
            diff = float(np.abs(state - ref).max())
            row = {"scene": args.scene, "batch": b, "variant": name, "compile_s": compile_s,
                   "temp_bytes": temp, "ms_per_step": ms, "steps_per_s": b / ms * 1e3,
                   "max_abs_diff_vs_first": diff, "finite": bool(np.isfinite(state).all())}
            rows.append(row)
            stamp(f"B={b:<6d} {name:<12s} compile {compile_s:6.1f} s  temp {temp / 2**20:9.1f} MiB  "
                  f"{ms:9.3f} ms/step  {row['steps_per_s']:>12,.0f} steps/s  "
                  f"diff vs {args.variants[0]} {diff:.2e}")
            if args.profile and b == max(args.batches):
                path = pathlib.Path(args.profile) / f"{args.scene}_{b}_{name}"
                with jax.profiler.trace(str(path)):
                    jax.block_until_ready(c(timed_on))
            if args.out:
                pathlib.Path(args.out).write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
