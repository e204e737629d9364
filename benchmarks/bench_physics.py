"""Pure-physics throughput of the exported scenes: MJX (batched, one device) vs C MuJoCo.

Per scene: MJX physics steps/s at each batch size (worlds x steps / wall time of a jitted
lax.scan of `mjx.step`, after compilation), the compile time, and single-thread C MuJoCo
steps/s on the same exported scene measured in the same run. The control is the same cheap
gravity-compensation hold in both (arm torque = qfrc_bias, gripper servos hold their initial
opening), so the contacts are the scene's resting ones (object on the table).

    python benchmarks/bench_physics.py                           # all scenes, 1024/4096/16384
    python benchmarks/bench_physics.py --scenes IIWA_Lift --batches 8 --steps 20 --out /tmp/b
    make bench-physics ARGS="--out benchmarks/results/physics_h100"

Writes <out>.json and <out>.md and prints the table.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import pathlib
import platform
import sys
import time

import numpy as np


@dataclasses.dataclass(frozen=True, kw_only=True)
class BenchConfig:
    scenes: tuple[str, ...] = ()
    batches: tuple[int, ...] = (1024, 4096, 16384)
    steps: int = 500
    c_steps: int = 2000
    out: str = "benchmarks/results/physics"
    seed: int = 0
    iterations: int | None = 8  # None: the scene's 50 (the envs use env.SOLVER_CAPS)
    ls_iterations: int | None = 8


def _parse(argv) -> BenchConfig:
    from manimorph_jax import env as env_lib  # jax is imported, its backends not yet started

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", nargs="+", default=[], help="scene names (default: all)")
    p.add_argument("--batches", nargs="+", type=int, default=[1024, 4096, 16384])
    p.add_argument("--steps", type=int, default=500, help="MJX steps per timed scan")
    p.add_argument("--c-steps", type=int, default=2000, help="C MuJoCo steps")
    p.add_argument("--out", default="benchmarks/results/physics",
                   help="output path prefix (.json and .md are added)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--iterations", type=env_lib.parse_cap, default=env_lib.SOLVER_CAPS[0],
                   help="MJX Newton iteration cap (default: the envs' SOLVER_CAPS; 'scene': 50)")
    p.add_argument("--ls-iterations", type=env_lib.parse_cap, default=env_lib.SOLVER_CAPS[1],
                   help="MJX line-search iteration cap (default: the envs'; 'scene': 50)")
    a = p.parse_args(argv)
    return BenchConfig(scenes=tuple(a.scenes), batches=tuple(a.batches), steps=a.steps,
                       c_steps=a.c_steps, out=a.out, seed=a.seed, iterations=a.iterations,
                       ls_iterations=a.ls_iterations)


def _scene(name: str):
    from manimorph_jax import scenes

    parts = name.split("_")
    if len(parts) not in (2, 3):
        raise SystemExit(f"bad scene name {name!r}; valid: {', '.join(scenes.list_scenes())}")
    return scenes.load_scene(parts[0], parts[1], parts[2] if len(parts) == 3 else None)


def bench_c(scene, steps: int) -> float:
    """Single-thread C MuJoCo steps/s with the hold control."""
    import mujoco

    m, sp = scene.mj_model, scene.spec
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    grip = d.actuator_length[sp.gripper_actuator_ids].copy()
    lo, hi = sp.arm_ctrlrange.T
    t0 = time.perf_counter()
    for _ in range(steps):
        d.ctrl[sp.arm_actuator_ids] = np.clip(d.qfrc_bias[sp.arm_dof_adr], lo, hi)
        d.ctrl[sp.gripper_actuator_ids] = grip
        mujoco.mj_step(m, d)
    return steps / (time.perf_counter() - t0)


def bench_mjx(scene, batch: int, steps: int, seed: int, iterations: int | None = None,
              ls_iterations: int | None = None) -> dict[str, float]:
    """Compile time and steps/s of `steps` batched mjx.step calls in one jitted scan."""
    import jax
    import jax.numpy as jnp
    import mujoco
    from mujoco import mjx

    from manimorph_jax.env import with_solver_caps

    m, sp = scene.mj_model, scene.spec
    mx = with_solver_caps(scene.mjx_model, iterations, ls_iterations)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    grip = jnp.asarray(d.actuator_length[sp.gripper_actuator_ids])
    lo, hi = (jnp.asarray(x) for x in sp.arm_ctrlrange.T)

    def ctrl(dx):
        tau = jnp.clip(dx.qfrc_bias[sp.arm_dof_adr], lo, hi)
        return jnp.zeros(m.nu).at[sp.arm_actuator_ids].set(tau).at[sp.gripper_actuator_ids].set(grip)

    def rollout(dx):
        def body(dx, _):
            return mjx.step(mx, dx.replace(ctrl=ctrl(dx))), None
        return jax.lax.scan(body, dx, None, length=steps)[0]

    key = jax.random.PRNGKey(seed)
    qpos0 = jnp.asarray(sp.init_qpos)
    noise = 1e-3 * jax.random.normal(key, (batch, len(sp.arm_qpos_adr)))
    qpos = jnp.tile(qpos0, (batch, 1)).at[:, sp.arm_qpos_adr].add(noise)
    dx0 = jax.vmap(lambda q: mjx.forward(mx, mjx.make_data(mx).replace(qpos=q)))(qpos)
    fn = jax.jit(jax.vmap(rollout))
    t0 = time.perf_counter()
    compiled = fn.lower(dx0).compile()
    compile_s = time.perf_counter() - t0
    out = compiled(dx0)  # warm-up run
    jax.block_until_ready(out)
    t0 = time.perf_counter()
    out = compiled(out)
    jax.block_until_ready(out)
    run_s = time.perf_counter() - t0
    finite = bool(jnp.isfinite(out.qpos).all())
    return {"compile_s": compile_s, "run_s": run_s, "steps_per_s": batch * steps / run_s,
            "finite": finite}


def _markdown(rows: list[dict], meta: dict) -> str:
    batches = meta["batches"]
    head = ("| scene | pairs | C MuJoCo steps/s | "
            + " | ".join(f"MJX B={b} steps/s (compile s)" for b in batches) + " |")
    lines = [f"Physics throughput, {meta['device']} ({meta['when']}); MJX steps per timed scan: "
             f"{meta['steps']}; command: `{meta['command']}`", "", head,
             "|" + "---|" * (3 + len(batches))]
    for r in rows:
        cells = [r["scene"], str(r["pairs"]), f"{r['c_steps_per_s']:.0f}"]
        for b in batches:
            x = r["mjx"].get(str(b))
            cells.append("-" if x is None else
                         f"{x['steps_per_s']:.3g} ({x['compile_s']:.0f})" + ("" if x["finite"] else " NaN"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _write(rows: list[dict], meta: dict, out: str) -> str:
    path = pathlib.Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    md = _markdown(rows, meta)
    path.with_suffix(".json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    path.with_suffix(".md").write_text(md)
    return md


def main(argv: list[str] | None = None) -> int:
    cfg = _parse(argv)
    from manimorph_jax import xla_env

    xla_env.configure()  # before jax starts its backends
    import jax
    from mujoco.mjx._src import collision_driver

    from manimorph_jax import scenes

    names = cfg.scenes or scenes.list_scenes()
    dev = jax.devices()[0]
    meta = {"device": f"{dev.platform}:{getattr(dev, 'device_kind', '')}",
            "host": platform.node(), "cpu_count": os.cpu_count(),
            "when": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "jax": jax.__version__, "batches": list(cfg.batches), "steps": cfg.steps,
            "c_steps": cfg.c_steps, "iterations": cfg.iterations,
            "ls_iterations": cfg.ls_iterations, "command": " ".join([sys.executable] + sys.argv)}
    rows = []
    for name in names:
        scene = _scene(name)
        row = {"scene": name,
               "pairs": len(list(collision_driver.geom_pairs(scene.mj_model))),
               "c_steps_per_s": bench_c(scene, cfg.c_steps), "mjx": {}}
        for b in cfg.batches:
            r = bench_mjx(scene, b, cfg.steps, cfg.seed, cfg.iterations, cfg.ls_iterations)
            row["mjx"][str(b)] = r
            print(f"{name} B={b}: {r['steps_per_s']:.3g} steps/s, compile {r['compile_s']:.1f} s",
                  file=sys.stderr, flush=True)
        rows.append(row)
        md = _write(rows, meta, cfg.out)  # after every scene: a killed run keeps what it measured
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
