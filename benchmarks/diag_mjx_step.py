"""Compile time and speed of one jitted mjx.step of an exported scene, at 1 world and B worlds.

    python benchmarks/diag_mjx_step.py ROBOT TASK [--batch 16384] [--iterations N] [--ls-iterations N]

A short diagnostic (the first GPU figures in BENCHMARKS.md came from it): it prints a timestamp
after every stage, so a run killed at its time limit still shows how far it got. The solver
options override the scene's (`opt.iterations`, `opt.ls_iterations`) to measure their cost:
vmapped worlds pay the largest iteration count of any world in the batch.
"""

from __future__ import annotations

import argparse
import os
import time

T0 = time.perf_counter()


def stamp(*msg) -> None:
    print(f"[{time.perf_counter() - T0:6.1f} s]", *msg, flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robot")
    p.add_argument("task")
    p.add_argument("--batch", type=int, default=16384)
    p.add_argument("--iterations", type=int, default=None, help="solver iterations (scene: 50)")
    p.add_argument("--ls-iterations", type=int, default=None, help="line-search iterations")
    args = p.parse_args(argv)
    from manimorph_jax import xla_env

    xla_env.configure()  # before jax starts its backends
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from manimorph_jax import scenes
    from manimorph_jax.env import with_solver_caps

    stamp("XLA_FLAGS", os.environ.get("XLA_FLAGS"), jax.devices())
    mx = with_solver_caps(scenes.load_scene(args.robot, args.task).mjx_model,
                          args.iterations, args.ls_iterations)
    stamp(f"loaded {args.robot}_{args.task}: solver iterations {mx.opt.iterations}, "
          f"line search {mx.opt.ls_iterations}")
    d = mjx.make_data(mx)
    one = jax.jit(mjx.step).lower(mx, d).compile()
    stamp("compiled step, 1 world")
    d = jax.block_until_ready(one(mx, d))
    t = time.perf_counter()
    d = jax.block_until_ready(one(mx, d))
    stamp(f"1 world: {1e3 * (time.perf_counter() - t):.2f} ms per step")
    b = args.batch
    db = jax.tree.map(lambda x: jnp.broadcast_to(x, (b,) + x.shape), d)
    many = jax.jit(jax.vmap(mjx.step, in_axes=(None, 0))).lower(mx, db).compile()
    stamp(f"compiled step, {b} worlds")
    db = jax.block_until_ready(many(mx, db))
    t = time.perf_counter()
    db = jax.block_until_ready(many(mx, db))
    dt = time.perf_counter() - t
    stamp(f"{b} worlds: {1e3 * dt:.2f} ms per step, {b / dt:,.0f} steps/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
