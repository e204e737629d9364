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
    tolerance: float | None = 1e-6  # None: the scene's 1e-8 (the envs use env.SOLVER_TOLERANCE)
    compile_threads: int = 1
    workers: int = 0  # > 0: trace and compile each scene in its own process (compile_procs)
    stage_barriers: bool = False  # controllers.staged_step instead of mjx.step
    max_contact_points: int | None = None  # scenes.with_contact_cap
    stock_solver: bool = False  # MJX's own elliptic-cone Hessian (mjx_solver.stock_step)
    ls_loop: str = "scan"  # the line search's loop (mjx_solver.linesearch_loop)
    newton_loop: str = "while"  # the Newton loop (mjx_solver.newton_loop)
    max_run_s: float = 20.0  # a slower warm-up rollout is the measurement (time_mjx)


def _parse(argv) -> BenchConfig:
    from manimorph_jax import env as env_lib  # jax is imported, its backends not yet started
    from manimorph_jax.mjx_solver import LS_LOOPS, NEWTON_LOOPS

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
    p.add_argument("--tolerance", type=env_lib.parse_tolerance, default=env_lib.SOLVER_TOLERANCE,
                   help="MJX solver tolerance (default: the envs' SOLVER_TOLERANCE, 1e-6; "
                        "'scene': 1e-8)")
    p.add_argument("--compile-threads", type=int, default=min(8, os.cpu_count() or 1),
                   help="programs compiled at once (default: min(8, CPUs)); the table's compile "
                        "times are each program's own, inflated when threads share the CPUs")
    p.add_argument("--workers", type=int, default=None,
                   help="trace each scene in its own process, this many at once, compiling "
                        "here (default: one per scene up to the CPUs less one on >= 4 CPUs, else "
                        "0: all in this process); scenes are timed as they arrive, then all "
                        "again once every compile has finished")
    p.add_argument("--stage-barriers", action="store_true",
                   help="step with controllers.staged_step (mjx.step's stages behind "
                        "optimization barriers) instead of mjx.step")
    p.add_argument("--max-contact-points", type=int, default=None,
                   help="MJX's contact cap per world (scenes.with_contact_cap; default: none)")
    p.add_argument("--stock-solver", action="store_true",
                   help="MJX's own Newton Hessian for the elliptic cone (a dense nefc x nefc "
                        "matrix) instead of manimorph_jax.mjx_solver's: the baseline")
    p.add_argument("--ls-loop", choices=LS_LOOPS, default="scan",
                   help="the solver's line-search loop: MJX's scan (default) or a while_loop "
                        "(EnvConfig.ls_loop)")
    p.add_argument("--newton-loop", choices=NEWTON_LOOPS, default="while",
                   help="the solver's Newton loop: MJX's while_loop (default) or its cap's "
                        "iterations in a static-length loop (EnvConfig.newton_loop)")
    p.add_argument("--max-run-s", type=float, default=20.0,
                   help="a warm-up rollout slower than this is the measurement (no second run)")
    a = p.parse_args(argv)
    from manimorph_jax import compile_procs

    workers = a.workers if a.workers is not None else compile_procs.default_workers(
        len(a.scenes) or 12)
    if workers < 0:
        p.error(f"--workers must be >= 0, got {workers}")
    if a.stock_solver and a.stage_barriers:
        p.error("--stock-solver and --stage-barriers: choose one")
    if (a.ls_loop != "scan" or a.newton_loop != "while") and (a.stock_solver or a.stage_barriers):
        p.error("--ls-loop while and --newton-loop fixed go with the plain step only (no "
                "--stock-solver or --stage-barriers)")
    return BenchConfig(scenes=tuple(a.scenes), batches=tuple(a.batches), steps=a.steps,
                       c_steps=a.c_steps, out=a.out, seed=a.seed, iterations=a.iterations,
                       ls_iterations=a.ls_iterations, tolerance=a.tolerance,
                       compile_threads=a.compile_threads,
                       workers=workers, stage_barriers=a.stage_barriers,
                       max_contact_points=a.max_contact_points, max_run_s=a.max_run_s,
                       stock_solver=a.stock_solver, ls_loop=a.ls_loop,
                       newton_loop=a.newton_loop)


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


def mjx_programs(scene, batch: int, steps: int, seed: int, iterations: int | None = None,
                 ls_iterations: int | None = None, stage_barriers: bool = False,
                 max_contact_points: int | None = None, stock_solver: bool = False,
                 tolerance: float | None = None, ls_loop: str = "scan",
                 newton_loop: str = "while"):
    """Jitted init(key) -> data and rollout(data) -> data for `batch` worlds, with their
    arguments: ((init, (key,)), (rollout, (abstract data,))).

    Lowering uses abstract shapes only, so programs for many scenes can be lowered and compiled
    before any of their (large) batched data exists on the device.
    """
    import jax
    import jax.numpy as jnp
    import mujoco
    from mujoco import mjx

    from manimorph_jax.controllers import step_fn
    from manimorph_jax.env import with_solver_caps
    from manimorph_jax.scenes import with_contact_cap

    step = step_fn(stage_barriers, stock_solver, ls_loop, newton_loop)
    scene = with_contact_cap(scene, max_contact_points)
    m, sp = scene.mj_model, scene.spec
    mx = with_solver_caps(scene.mjx_model, iterations, ls_iterations, tolerance)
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
            return step(mx, dx.replace(ctrl=ctrl(dx))), None
        return jax.lax.scan(body, dx, None, length=steps)[0]

    def init(key):
        # No mjx.forward here: that would be a second full-scene compile per batch size. The
        # first step computes the derived quantities (its hold torque is zero for one step);
        # time_mjx times the scan after a warm-up scan from this state.
        qpos0 = jnp.asarray(sp.init_qpos)
        noise = 1e-3 * jax.random.normal(key, (batch, len(sp.arm_qpos_adr)))
        qpos = jnp.tile(qpos0, (batch, 1)).at[:, sp.arm_qpos_adr].add(noise)
        return jax.vmap(lambda q: mjx.make_data(mx).replace(qpos=q))(qpos)

    key = jax.random.PRNGKey(seed)
    # vmap of a jitted one-world function: traced once unbatched, then batched as a jaxpr
    # (tracing MJX under vmap takes about twice as long).
    init_j, run_j = jax.jit(init), jax.jit(jax.vmap(jax.jit(rollout)))
    return (init_j, (key,)), (run_j, (jax.eval_shape(init_j, key),))


def scene_programs(scene: str, batches: list[int], steps: int, seed: int,
                   iterations: int | None, ls_iterations: int | None,
                   stage_barriers: bool = False, max_contact_points: int | None = None,
                   stock_solver: bool = False, tolerance: float | None = None,
                   ls_loop: str = "scan", newton_loop: str = "while") -> dict:
    """Builder for compile_procs: {(scene, batch, "init" | "run"): (jitted, args)}."""
    obj, out = _scene(scene), {}
    for b in batches:
        out[scene, b, "init"], out[scene, b, "run"] = mjx_programs(
            obj, b, steps, seed, iterations, ls_iterations, stage_barriers, max_contact_points,
            stock_solver, tolerance, ls_loop, newton_loop)
    return out


def time_mjx(init_c, run_c, key, max_run_s: float = float("inf")) -> dict:
    """Steps/s of one compiled rollout (after a warm-up run) from init_c(key).

    A warm-up that took longer than `max_run_s` is itself the measurement (`timed_run` says
    which): a pathologically slow cell (Door at 16384 worlds on the H200: 71 s per 25-step scan)
    then costs one rollout instead of two.
    """
    import jax
    import jax.numpy as jnp

    d0 = jax.block_until_ready(init_c(key))
    t0 = time.perf_counter()
    out = jax.block_until_ready(run_c(d0))  # warm-up run
    warm_s = time.perf_counter() - t0
    if warm_s > max_run_s:
        return {"run_s": warm_s, "timed_run": "warm-up", "warmup_s": warm_s,
                "finite": bool(jnp.isfinite(out.qpos).all())}
    t0 = time.perf_counter()
    out = run_c(out)
    jax.block_until_ready(out)
    run_s = time.perf_counter() - t0
    return {"run_s": run_s, "timed_run": "second", "warmup_s": warm_s,
            "finite": bool(jnp.isfinite(out.qpos).all())}


def _markdown(rows: list[dict], meta: dict) -> str:
    batches = meta["batches"]
    head = ("| scene | pairs | C MuJoCo steps/s | "
            + " | ".join(f"MJX B={b} steps/s (compile s)" for b in batches) + " |")
    lines = [f"Physics throughput, {meta['device']} ({meta['when']}); MJX steps per timed scan: "
             f"{meta['steps']}; command: `{meta['command']}`",
             (f"Scenes traced in {meta['workers']} processes at once and compiled here, "
              if meta.get("workers") else "All programs ")
             + (f"compiled in {meta['compile_wall_s']:.0f} s wall, " if "compile_wall_s" in meta
                else "compiling (not all compiled when this was written), ")
             + f"{meta.get('compile_threads', 1)} at a time (a cell's compile time is its own, "
             "inflated when compiles share the CPUs; `w`: timed on the warm-up rollout, which "
             "took longer than --max-run-s)."
             + (" MJX's own elliptic-cone Hessian (--stock-solver)." if meta.get("stock_solver")
                else ""), "", head,
             "|" + "---|" * (3 + len(batches))]
    for r in rows:
        cells = [r["scene"], str(r["pairs"]), f"{r['c_steps_per_s']:.0f}"]
        for b in batches:
            x = r["mjx"].get(str(b))
            cells.append("-" if x is None else
                         f"{x['steps_per_s']:.3g} ({x['compile_s']:.0f})" + ("" if x["finite"] else " NaN")
                         + (" w" if x.get("timed_run") == "warm-up" else ""))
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
            "ls_iterations": cfg.ls_iterations, "tolerance": cfg.tolerance,
            "stage_barriers": cfg.stage_barriers,
            "max_contact_points": cfg.max_contact_points, "stock_solver": cfg.stock_solver,
            "ls_loop": cfg.ls_loop, "newton_loop": cfg.newton_loop, "command": " ".join([sys.executable] + sys.argv)}
    rows = []
    scene_objs = {name: _scene(name) for name in names}
    for name, scene in scene_objs.items():  # C MuJoCo first: the compile threads would slow it
        rows.append({"scene": name,
                     "pairs": len(list(collision_driver.geom_pairs(scene.mj_model))),
                     "c_steps_per_s": bench_c(scene, cfg.c_steps), "mjx": {}})
    key = jax.random.PRNGKey(cfg.seed)
    meta["compile_threads"] = cfg.compile_threads
    meta["workers"] = cfg.workers

    def time_scene(row, compiled, compile_s, during_compile: bool):
        name = row["scene"]
        for b in cfg.batches:
            r = time_mjx(compiled[name, b, "init"], compiled[name, b, "run"], key,
                         cfg.max_run_s)
            c_s = compile_s[name, b, "run"]
            row["mjx"][str(b)] = {"compile_s": c_s, "steps_per_s": b * cfg.steps / r["run_s"],
                                  "timed_during_compile": during_compile, **r}
            print(f"{name} B={b}: {row['mjx'][str(b)]['steps_per_s']:.3g} steps/s, compile "
                  f"{c_s:.1f} s" + (" (timed while other scenes compile)" if during_compile
                                    else ""), file=sys.stderr, flush=True)
        return _write(rows, meta, cfg.out)  # after every scene: a killed run keeps what it measured

    t = time.perf_counter()
    if cfg.workers > 0:
        from manimorph_jax import compile_procs

        by_name = {r["scene"]: r for r in rows}
        done = []

        def on_done(i, programs, seconds):  # time each scene as it arrives, marked as such
            done.append(names[i])
            compile_s.update(seconds)
            time_scene(by_name[names[i]], programs, compile_s, len(done) < len(names))

        jobs = [{"scene": n, "batches": list(cfg.batches), "steps": cfg.steps, "seed": cfg.seed,
                 "iterations": cfg.iterations, "ls_iterations": cfg.ls_iterations,
                 "tolerance": cfg.tolerance, "stage_barriers": cfg.stage_barriers,
                 "max_contact_points": cfg.max_contact_points,
                 "stock_solver": cfg.stock_solver, "ls_loop": cfg.ls_loop,
                 "newton_loop": cfg.newton_loop} for n in names]
        compile_s: dict = {}
        print(f"tracing and compiling {len(jobs)} scenes in {cfg.workers} processes",
              file=sys.stderr, flush=True)

        compiled, info = compile_procs.compile_in_processes(
            str(pathlib.Path(__file__).resolve()) + ":scene_programs", jobs, cfg.workers,
            cfg.compile_threads, log=lambda s: print(s, file=sys.stderr, flush=True),
            on_done=on_done)
        meta["compile_wall_s"] = info["wall_s"]
        meta["jobs"] = [{"scene": n, **j} for n, j in zip(names, info["jobs"])]
        print(f"traced and compiled in {info['wall_s']:.1f} s; timing again", file=sys.stderr,
              flush=True)
        for row in rows:
            if any(x["timed_during_compile"] for x in row["mjx"].values()):
                time_scene(row, compiled, compile_s, False)
    else:
        lowered = {}
        for name, scene in scene_objs.items():
            for b in cfg.batches:
                progs = mjx_programs(scene, b, cfg.steps, cfg.seed, cfg.iterations,
                                     cfg.ls_iterations, cfg.stage_barriers,
                                     cfg.max_contact_points, cfg.stock_solver, cfg.tolerance,
                                     cfg.ls_loop, cfg.newton_loop)
                for part, (fn, args) in zip(("init", "run"), progs):
                    lowered[name, b, part] = fn.lower(*args)
        meta["lower_s"] = time.perf_counter() - t
        print(f"lowered {len(lowered)} programs in {meta['lower_s']:.1f} s; compiling "
              f"{cfg.compile_threads} at a time", file=sys.stderr, flush=True)
        compiled, compile_s, meta["compile_wall_s"] = xla_env.compile_all(lowered,
                                                                         cfg.compile_threads)
        print(f"compiled in {meta['compile_wall_s']:.1f} s", file=sys.stderr, flush=True)
        for row in rows:
            time_scene(row, compiled, compile_s, False)
    print(_write(rows, meta, cfg.out))  # the final table, with the meta completed above
    return 0


if __name__ == "__main__":
    sys.exit(main())
