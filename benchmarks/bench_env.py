"""Env throughput of the multi-env vs pure MJX physics of the same scenes and batch.

    make bench-env ARGS="--batch 8192 --steps 50 --control osc"
    .venv/bin/python benchmarks/bench_env.py --groups osc:Sawyer_lift --batch 4 --steps 2 --substeps 2

Measures, on whatever device JAX uses:
  - compile time of the jitted env rollout (a scan of multi-env steps, the step compiled once)
    and of the pure-physics rollout, compiled at once in threads;
  - env steps/s: a jitted lax.scan of `steps` multi-env steps (random actions drawn inside jit,
    auto-resets included), batch B over all groups; the worlds that end reset inside the step
    (env.batch_step computes a group's resets on the steps where one of its worlds ends: the
    timed rollout's count of ended worlds and of steps with one is printed), or with
    `--reset-pool` from one reset of every world drawn at the start of each rollout, inside the
    timed program, as the trainer's rollouts take theirs (PPOConfig.reset_pool, its default);
  - physics steps/s: the same scenes and per-group batches, `substeps` x mjx.step per control
    step with a random ctrl, no controller/obs/reward/reset: the bound for the env;
  - ratio env / physics (target >= 0.8).
With worker processes (the default on >= 4 CPUs), each group is also timed alone as soon as its
programs are compiled, and <out>.groups.json is rewritten after each: a run killed while the
slowest groups compile keeps their ratio. Those figures share the host with the compiles (on
the H100 of session 18 the first Wipe groups timed at 0.31-0.66 of physics while the whole
multi-env ran at 0.969); `--retime-groups` times each group alone again once every compile
has ended.
`--physics-only` compiles and times the physics rollout alone (from the resets, two warm-up
rollouts first): the pure-physics bound of the same groups and batch in about half the env
stage's compile, for a training ratio (physics_ratio.py) measured on the same machine.
Prints a table and writes <out>.json and <out>.md. robosuite's own env.step() speed is read from
benchmarks/results/robosuite_cpu.json when that file exists.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import time

import jax

from manimorph_jax import xla_env
import jax.numpy as jnp
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax.config import WARP_GRAPH_MODES, WARP_SUBSTEPS
from manimorph_jax import env as env_lib
from manimorph_jax import logging_utils
from manimorph_jax import multi_env as menv
from manimorph_jax.layout import A_SLOT, N_MAX
from manimorph_jax.mjx_solver import LS_LOOPS, NEWTON_LOOPS

RESULTS = pathlib.Path(__file__).resolve().parent / "results"


def _block(x):
    return jax.tree_util.tree_map(lambda a: a.block_until_ready() if hasattr(a, "block_until_ready") else a, x)


def env_programs(me: menv.MultiEnv, steps: int, substeps: int, key,
                 physics_only: bool = False, reset_pool: bool = False) -> tuple[dict, dict]:
    """Lowered programs (abstract shapes only) and their inputs:
      reset(key) -> state;
      env(state, key): a scan of `steps` multi-env steps, random actions drawn inside jit
        (reset_pool: the worlds that end start from `me.reset` of a key drawn at its start);
      physics(datas, key): the same groups' scenes and batches, `substeps` x mjx.step per control
        step with a random ctrl, no controller/obs/reward/reset: the bound for the env.
    """
    models = [g.env.mjx_model for g in me.groups]
    cfg0 = me.groups[0].env.cfg
    step = physics_step_fn(cfg0)

    def env_rollout(state, key):
        key, k_pool = jax.random.split(key)
        fresh = me.reset(k_pool) if reset_pool else None

        def body(s, k):
            a = jax.random.uniform(k, (me.batch, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)
            s = me.step(s, a, fresh)
            return s, (s.reward.mean(), jnp.sum(s.done | s.truncation))
        return jax.lax.scan(body, state, jax.random.split(key, steps))

    def physics_step(datas, key):
        keys = jax.random.split(key, len(datas))
        out = []
        for m, d, k in zip(models, datas, keys):
            lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
            ctrl = jax.random.uniform(k, d.ctrl.shape, minval=lo, maxval=hi)

            def one(d, c, m=m):
                d = d.replace(ctrl=c)
                return jax.lax.fori_loop(0, substeps, lambda i, d: step(m, d), d)

            out.append(jax.vmap(one)(d, ctrl))
        return tuple(out)

    def physics_rollout(datas, key):
        def body(ds, k):
            return physics_step(ds, k), None
        return jax.lax.scan(body, datas, jax.random.split(key, steps))[0]

    k0, k1, k2 = jax.random.split(key, 3)
    reset = jax.jit(me.reset)
    state = jax.eval_shape(reset, k0)
    datas = tuple(g.data for g in state.groups)
    lowered = {"reset": reset.lower(k0), "physics": jax.jit(physics_rollout).lower(datas, k2)}
    if not physics_only:
        lowered["env"] = jax.jit(env_rollout).lower(state, k1)
    return lowered, {"k0": k0, "k1": k1, "k2": k2}


def physics_step_fn(cfg: env_lib.EnvConfig):
    """The pure-physics step of the envs' implementation: mjx.step under impl "warp" (Warp's
    own solver), else ctl.step_fn of the config's solver loops and stage barriers."""
    if cfg.impl == "warp":
        return mjx.step
    return ctl.step_fn(cfg.stage_barriers, ls_loop=cfg.ls_loop, newton_loop=cfg.newton_loop)


def group_programs(group: str, batch: int, steps: int, substeps: int, iterations, ls_iterations,
                   seed: int, stage_barriers: bool = False,
                   max_contact_points: int | None = env_lib.CONTACT_CAP,
                   tolerance: float | None = env_lib.SOLVER_TOLERANCE,
                   ls_loop: str = "scan", physics_only: bool = False,
                   newton_loop: str = "while", impl: str = "jax", reset_pool: bool = False) -> dict:
    """compile_procs builder: one group's programs ((name, group) keys, abstract arguments):
      reset(key) -> raw group state;
      env(raw, key) -> (raw, mean rewards): `steps` env steps, random actions drawn inside
        (reset_pool: resets from one drawn at its start, as env_programs);
      physics(data, key) -> data: the scene alone, `substeps` x mjx.step per control step;
    physics_only: no env program."""
    cfg = env_lib.EnvConfig(control=group.split(":")[0], n_substeps=substeps,
                            solver_iterations=iterations, ls_iterations=ls_iterations,
                            solver_tolerance=tolerance, ls_loop=ls_loop, newton_loop=newton_loop,
                            stage_barriers=stage_barriers, max_contact_points=max_contact_points,
                            impl=impl)
    me = menv.make_multi_env(group, batch, cfg)
    (g,) = me.groups
    m = g.env.mjx_model
    step = physics_step_fn(cfg)

    def env_rollout(state, key):
        key, k_pool = jax.random.split(key)
        fresh = me.reset_group(0, k_pool) if reset_pool else None

        def body(s, k):
            a = jax.random.uniform(k, (g.batch, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)
            s = env_lib.batch_step(g.env, s, a, fresh)
            return s, s.reward.mean()
        return jax.lax.scan(body, state, jax.random.split(key, steps))

    def physics_rollout(d, key):
        lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]

        def body(d, k):
            ctrl = jax.random.uniform(k, d.ctrl.shape, minval=lo, maxval=hi)

            def one(d, c):
                return jax.lax.fori_loop(0, substeps, lambda i, d: step(m, d), d.replace(ctrl=c))
            return jax.vmap(one)(d, ctrl), None
        return jax.lax.scan(body, d, jax.random.split(key, steps))[0]

    key = jax.random.PRNGKey(seed)
    reset = jax.jit(lambda k: me.reset_group(0, k))
    raw = jax.eval_shape(reset, key)
    progs = {("reset", group): (reset, (key,)),
             ("physics", group): (jax.jit(physics_rollout), (raw.data, key))}
    if not physics_only:
        progs["env", group] = (jax.jit(env_rollout), (raw, key))
    return progs


def run_in_workers(args, groups: str) -> dict:
    """Each group traced in its own process (group_programs), compiled here; the groups'
    programs run back to back (dispatched without waiting), timed together."""
    from manimorph_jax import compile_procs

    specs = menv.groups_for(groups, args.batch)
    names = [f"{s.control}:{s.robot}_{s.task}" for s in specs]
    jobs = [{"group": n, "batch": s.batch, "steps": args.steps, "substeps": args.substeps,
             "iterations": args.iterations, "ls_iterations": args.ls_iterations,
             "seed": args.seed, "stage_barriers": args.stage_barriers,
             "max_contact_points": args.max_contact_points, "tolerance": args.tolerance,
             "ls_loop": args.ls_loop, "physics_only": args.physics_only,
             "newton_loop": args.newton_loop, "impl": args.impl, "reset_pool": args.reset_pool}
            for n, s in zip(names, specs)]
    print(f"tracing {len(jobs)} groups in {args.workers} processes, compiling here", flush=True)
    k0, k1, k2 = jax.random.split(jax.random.PRNGKey(args.seed), 3)
    per_group: list[dict] = []

    def on_done(i, programs, seconds):
        # Each group timed alone as soon as its programs are compiled (other groups may still
        # be compiling on the host, so marked), written at once: a run killed while the
        # slowest groups compile still gives the ratio over the groups it timed.
        dt_env, dt_phys, _ = time_rollouts(programs, [names[i]], (k0, k1, k2))
        b = specs[i].batch
        row = {"group": names[i], "batch": b, "env_s": dt_env, "physics_s": dt_phys,
               **_rates(b * args.steps, dt_env, dt_phys),
               "timed_during_compile": len(per_group) + 1 < len(names),
               "compile_s": max(seconds.values())}
        per_group.append(row)
        print(f"{names[i]} ({b} worlds): {_rates_text(row)}"
              + (" (timed while other groups compile)" if row["timed_during_compile"] else ""),
              flush=True)
        _write_groups(args.out, per_group, len(names))

    progs, info = compile_procs.compile_in_processes(
        str(pathlib.Path(__file__).resolve()) + ":group_programs", jobs, args.workers,
        log=lambda s: print(s, flush=True), on_done=on_done)
    print(f"traced and compiled in {info['wall_s']:.1f} s", flush=True)
    dt_env, dt_phys, outs = time_rollouts(progs, names, (k0, k1, k2))
    if args.retime_groups:  # each group alone again, now that no compile shares the host
        by_name = {r["group"]: r for r in per_group}
        for n, spec in zip(names, specs):
            e, ph, _ = time_rollouts(progs, [n], (k0, k1, k2))
            r = by_name[n]["after_compile"] = _rates(spec.batch * args.steps, e, ph)
            print(f"{n} ({spec.batch} worlds) after every compile: {_rates_text(r)}", flush=True)
    comp = info["compile_s"]
    b = sum(s.batch for s in specs)
    env = None
    if dt_env is not None:
        mean_r = sum(float(r.mean()) * s.batch for (_, r), s in zip(outs, specs)) / b
        env = {"compile_reset_s": max(comp["reset", n] for n in names),
                    "compile_env_rollout_s": max(comp["env", n] for n in names),
                    "compile_wall_s": info["wall_s"], "lower_s": max(j["trace_s"] for j in info["jobs"]),
                    "env_steps_per_s": b * args.steps / dt_env, "rollout_s": dt_env,
                    "mean_reward": mean_r, "programs": "one per group, dispatched back to back"}
    return {"batch": b, "groups_desc": [dict(robot=s.robot, task=s.task, control=s.control,
                                             batch=s.batch) for s in specs],
            "env": env,
            "physics": {"compile_rollout_s": max(comp["physics", n] for n in names),
                        "compile_reset_s": max(comp["reset", n] for n in names),
                        "compile_wall_s": info["wall_s"],
                        "physics_steps_per_s": b * args.steps / dt_phys, "rollout_s": dt_phys},
            "jobs": [{"group": n, **j} for n, j in zip(names, info["jobs"])],
            "per_group": per_group}


def _rates(env_steps: int, dt_env: float | None, dt_phys: float) -> dict:
    """Env and physics steps/s of `env_steps` steps timed at dt_env / dt_phys s, and env /
    physics (dt_env None, physics only: env and ratio None)."""
    return {"env_steps_per_s": env_steps / dt_env if dt_env else None,
            "physics_steps_per_s": env_steps / dt_phys, "ratio": dt_phys / dt_env if dt_env else None}


def _rates_text(r: dict) -> str:
    phys = f"physics {r['physics_steps_per_s']:,.0f} steps/s"
    if r["env_steps_per_s"] is None:
        return phys
    return f"env {r['env_steps_per_s']:,.0f} steps/s, {phys}, ratio {r['ratio']:.3f}"


def time_rollouts(progs: dict, names: list[str], keys) -> tuple[float, float, list]:
    """The named groups' env rollouts, then their physics rollouts, each group's program
    dispatched after the other's without waiting, each timed after a warm-up call.
    Returns (env seconds, physics seconds, the timed env rollouts' outputs); without env
    programs (physics only) (None, physics seconds from the resets after two warm-ups, None)."""
    k0, k1, k2 = keys

    def run_all(kind, states, key):
        return _block([progs[kind, n](s, key) for n, s in zip(names, states)])

    states = _block([progs["reset", n](k0) for n in names])
    if ("env", names[0]) not in progs:
        datas = run_all("physics", [s.data for s in states], k1)  # warm-ups
        datas = run_all("physics", datas, k2)
        t = time.perf_counter()
        run_all("physics", datas, k1)
        return None, time.perf_counter() - t, None
    states = [s for s, _ in run_all("env", states, k1)]  # warm-up
    t = time.perf_counter()
    outs = run_all("env", states, k2)
    dt_env = time.perf_counter() - t
    datas = run_all("physics", [s.data for s, _ in outs], k1)  # warm-up
    t = time.perf_counter()
    run_all("physics", datas, k2)
    return dt_env, time.perf_counter() - t, outs


def _write_groups(out: str, rows: list[dict], n_groups: int) -> None:
    """<out>.groups.json: the groups timed so far, and over them together (their rollouts run
    back to back in the multi-env, so the times add up) env / physics."""
    phys_s = sum(r["physics_s"] for r in rows)
    env_s = None if rows[0]["env_s"] is None else sum(r["env_s"] for r in rows)
    path = pathlib.Path(out).with_suffix(".groups.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"groups_timed": len(rows), "groups": n_groups,
                                "device": str(jax.devices()[0]),
                                "ratio_over_timed_groups": phys_s / env_s if env_s else None,
                                "per_group": rows},
                               indent=2) + "\n")


def main(argv=None) -> int:
    xla_env.configure()  # before jax starts its backends
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch", type=int, default=8192, help="total worlds over all groups")
    p.add_argument("--steps", type=int, default=50, help="control steps per timed rollout")
    p.add_argument("--control", choices=("osc", "jnt"), default="osc")
    p.add_argument("--groups", default=None,
                   help="group set (multi_osc, multi_jnt, or <control>:<Robot>_<task>,...); "
                        "default multi_<control>")
    p.add_argument("--substeps", type=int, default=25)
    p.add_argument("--iterations", type=env_lib.parse_cap, default=env_lib.SOLVER_CAPS[0],
                   help="MJX Newton iteration cap (default: the envs' SOLVER_CAPS; 'scene': 50)")
    p.add_argument("--ls-iterations", type=env_lib.parse_cap, default=env_lib.SOLVER_CAPS[1],
                   help="MJX line-search iteration cap (default: the envs'; 'scene': 50)")
    p.add_argument("--tolerance", type=env_lib.parse_tolerance, default=env_lib.SOLVER_TOLERANCE,
                   help="MJX solver tolerance, env and physics baseline (default: the envs' "
                        "SOLVER_TOLERANCE, 1e-6; 'scene': 1e-8)")
    p.add_argument("--ls-loop", choices=LS_LOOPS, default="scan",
                   help="the solver's line-search loop, env and physics baseline "
                        "(EnvConfig.ls_loop; default scan, MJX's)")
    p.add_argument("--newton-loop", choices=NEWTON_LOOPS, default="while",
                   help="the solver's Newton loop, env and physics baseline (EnvConfig.newton_loop; "
                        "default while, MJX's; fixed: the cap's iterations, no host round trip)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stage-barriers", action="store_true",
                   help="optimization barriers between the physics stages, in the env's substep "
                        "and in the physics baseline (EnvConfig.stage_barriers)")
    p.add_argument("--max-contact-points", type=env_lib.parse_cap, default=env_lib.CONTACT_CAP,
                   help="MJX's contact cap per world, env and physics baseline "
                        "(EnvConfig.max_contact_points; default: the envs' CONTACT_CAP; 'none': "
                        "every slot)")
    p.add_argument("--impl", choices=("jax", "warp"), default="jax",
                   help="MJX's implementation of the physics, env and physics baseline "
                        "(EnvConfig.impl; warp needs warp-lang and runs traced here: --workers 0)")
    p.add_argument("--warp-graph-mode", default=None, choices=WARP_GRAPH_MODES,
                   help="impl warp on a GPU: the CUDA graph mode of MJX's Warp calls "
                        "(EnvConfig.warp_graph_mode; default warp_physics.GRAPH_MODE)")
    p.add_argument("--warp-substep", choices=WARP_SUBSTEPS, default="split",
                   help="impl warp: the substep (EnvConfig.warp_substep: step1 / controller / "
                        "step2, or a constraint-free forward and a whole step)")
    p.add_argument("--reset-pool", action="store_true",
                   help="the env rollout's worlds that end reset from one reset of every world "
                        "drawn at the rollout's start (timed), as the trainer's rollouts "
                        "(PPOConfig.reset_pool), instead of a reset computed inside every step")
    p.add_argument("--out", default=str(RESULTS / "bench_env"), help="output path without suffix")
    p.add_argument("--workers", type=int, default=None,
                   help="trace each group in its own process, this many at once, and run the "
                        "groups as one program each, back to back (default: one per group up to "
                        "the CPUs less one on >= 4 CPUs; 0: the multi-env as one program traced "
                        "here)")
    p.add_argument("--physics-only", action="store_true",
                   help="compile and time the physics rollout alone, no env rollout (the "
                        "physics bound of a training ratio, measured on the same machine)")
    p.add_argument("--retime-groups", action="store_true",
                   help="with workers: time each group alone again after every compile has "
                        "ended (the per-group figures taken during compiles share the host)")
    args = p.parse_args(argv)
    groups = args.groups or f"multi_{args.control}"
    try:
        menv.groups_for(groups, args.batch)
    except ValueError as e:
        p.error(str(e))
    if args.impl == "warp":
        # Warp's FFI targets are registered by the process that traces its calls, so the
        # programs are traced and compiled in this one.
        if args.workers:
            p.error("--impl warp traces in this process: use --workers 0")
        args.workers = 0
    if args.workers is None:
        from manimorph_jax import compile_procs

        args.workers = compile_procs.default_workers(len(menv.groups_for(groups, args.batch)))
    if args.workers > 0:
        t = time.perf_counter()
        r = run_in_workers(args, groups)
        return _report(args, groups, r["groups_desc"], r["batch"], 0.0, r["env"], r["physics"],
                       {"trace_workers": args.workers, "jobs": r["jobs"],
                        "per_group": r["per_group"], "total_s": time.perf_counter() - t})
    cfg = env_lib.EnvConfig(control=args.control, n_substeps=args.substeps,
                            solver_iterations=args.iterations, ls_iterations=args.ls_iterations,
                            solver_tolerance=args.tolerance, ls_loop=args.ls_loop,
                            newton_loop=args.newton_loop, stage_barriers=args.stage_barriers,
                            max_contact_points=args.max_contact_points, impl=args.impl,
                            warp_graph_mode=args.warp_graph_mode, warp_substep=args.warp_substep)
    t = time.perf_counter()
    me = menv.make_multi_env(groups, args.batch, cfg)
    t_build = time.perf_counter() - t
    key = jax.random.PRNGKey(args.seed)
    t = time.perf_counter()
    lowered, keys = env_programs(me, args.steps, args.substeps, key, args.physics_only,
                                 args.reset_pool)
    t_lower = time.perf_counter() - t
    print(f"lowered {', '.join(lowered)} in {t_lower:.1f} s; compiling them at once", flush=True)
    compiled, compile_s, compile_wall = xla_env.compile_all(lowered)
    print(f"compiled in {compile_wall:.1f} s: " + ", ".join(f"{n} {v:.1f} s" for n, v in compile_s.items()),
          flush=True)
    # A line after each phase: a run cut at its time limit still tells how far it got (the first
    # calls under impl warp also compile Warp's kernels and capture its graphs).
    t = time.perf_counter()
    state = _block(compiled["reset"](keys["k0"]))
    print(f"reset ran in {time.perf_counter() - t:.1f} s", flush=True)
    env_res, datas = None, tuple(g.data for g in state.groups)
    if not args.physics_only:
        t = time.perf_counter()
        state, _ = _block(compiled["env"](state, keys["k1"]))  # warm-up
        print(f"env warm-up rollout ran in {time.perf_counter() - t:.1f} s", flush=True)
        t = time.perf_counter()
        state, (r, ended) = _block(compiled["env"](state, keys["k2"]))
        dt_env = time.perf_counter() - t
        ended = [int(x) for x in ended]
        print(f"env timed rollout: {args.steps} steps in {dt_env:.2f} s, "
              f"{me.batch * args.steps / dt_env:,.0f} env steps/s; {sum(ended)} worlds ended, "
              f"on {sum(x > 0 for x in ended)} of its steps", flush=True)
        env_res = {"compile_reset_s": compile_s["reset"], "compile_env_rollout_s": compile_s["env"],
                   "compile_wall_s": compile_wall, "lower_s": t_lower,
                   "env_steps_per_s": me.batch * args.steps / dt_env, "rollout_s": dt_env,
                   "mean_reward": float(r.mean()), "ended_per_step": ended}
        datas = tuple(g.data for g in state.groups)
    else:  # two warm-ups from the resets, as in worker mode (time_rollouts)
        datas = _block(compiled["physics"](datas, keys["k2"]))
    t = time.perf_counter()
    datas = _block(compiled["physics"](datas, keys["k1"]))  # warm-up
    print(f"physics warm-up rollout ran in {time.perf_counter() - t:.1f} s", flush=True)
    t = time.perf_counter()
    _block(compiled["physics"](datas, keys["k2"]))
    dt_phys = time.perf_counter() - t
    print(f"physics timed rollout: {args.steps} steps in {dt_phys:.2f} s, "
          f"{me.batch * args.steps / dt_phys:,.0f} env steps/s", flush=True)
    phys = {"compile_rollout_s": compile_s["physics"], "compile_reset_s": compile_s["reset"],
            "compile_wall_s": compile_wall, "lower_s": t_lower,
            "physics_steps_per_s": me.batch * args.steps / dt_phys, "rollout_s": dt_phys}
    return _report(args, groups, me.describe(), me.batch, t_build, env_res, phys, {})


def _report(args, groups, describe, batch, t_build, env_res, phys, extra) -> int:
    dev = jax.devices()[0]
    res = {
        "groups": describe, "group_set": groups, "batch": batch, "steps": args.steps,
        "substeps": args.substeps, "iterations": args.iterations,
        "ls_iterations": args.ls_iterations, "tolerance": args.tolerance, "ls_loop": args.ls_loop,
        "newton_loop": args.newton_loop, "impl": args.impl, "reset_pool": args.reset_pool,
        "warp_graph_mode": args.warp_graph_mode, "warp_substep": args.warp_substep,
        "stage_barriers": args.stage_barriers, "max_contact_points": args.max_contact_points, "device": f"{dev.platform}:{getattr(dev, 'device_kind', '')}",
        "machine": logging_utils.machine_id(),
        "jax": jax.__version__, "python": platform.python_version(), "build_s": t_build,
        **(env_res or {}), "physics": phys,
        "ratio_env_over_physics": (env_res["env_steps_per_s"] / phys["physics_steps_per_s"]
                                   if env_res else None),
        "physics_only": env_res is None,
        **extra,
    }
    rs = RESULTS / "robosuite_cpu.json"
    if rs.exists():
        res["robosuite_cpu"] = json.loads(rs.read_text())
    rows = [
        ("device", res["device"]),
        ("groups / batch", f"{len(describe)} ({groups}) / {batch}"),
        ("programs", "physics rollout only (--physics-only)" if env_res is None else
         env_res.get("programs", "the multi-env as one program")),
        ("physics implementation (env and physics)", f"MJX {args.impl}"
         + (f", graph mode {args.warp_graph_mode or 'default'}" if args.impl == "warp" else "")),
        ("env resets", "from a pool drawn per rollout (--reset-pool)" if args.reset_pool
         else "inside the step, where a world of the group ends"),
        ("stage barriers (env and physics)", str(args.stage_barriers)),
        ("contact cap per world", str(args.max_contact_points or "none")),
        *([("compile multi-env rollout (s)", f"{env_res['compile_env_rollout_s']:.1f}")]
          if env_res else []),
        ("compile reset (s)", f"{phys['compile_reset_s']:.1f}"),
        ("compile physics rollout (s)", f"{phys['compile_rollout_s']:.1f}"),
        ("compile wall, all at once (s)" + (", tracing in workers included" if extra else ""),
         f"{phys['compile_wall_s']:.1f}"),
        *([("env steps/s", f"{env_res['env_steps_per_s']:.0f}")] if env_res else []),
        ("physics steps/s (same scenes, batch)", f"{phys['physics_steps_per_s']:.0f}"),
        *([("ratio env / physics", f"{res['ratio_env_over_physics']:.3f}")] if env_res else []),
    ]
    w = max(len(r[0]) for r in rows)
    print("\n".join(f"{a:<{w}}  {b}" for a, b in rows))
    groups_md = []
    if extra.get("per_group") and env_res is None:  # physics only
        groups_md = ["", "Each group alone, timed as soon as its programs were compiled "
                     "(* while other groups still compiled on the host):", "",
                     "| group | worlds | compile s | physics steps/s |", "|---|---|---|---|"] + [
            f"| {r['group']}{' *' if r['timed_during_compile'] else ''} | {r['batch']} | "
            f"{r['compile_s']:.1f} | {r['physics_steps_per_s']:,.0f} |" for r in extra["per_group"]]
        print("\n".join(groups_md[2:]))
    elif extra.get("per_group"):  # worker mode: each group alone, timed as it was compiled
        groups_md = ["", "Each group alone, timed as soon as its programs were compiled "
                     "(* while other groups still compiled on the host):", "",
                     "| group | worlds | compile s | env steps/s | physics steps/s | ratio |",
                     "|---|---|---|---|---|---|"] + [
            f"| {r['group']}{' *' if r['timed_during_compile'] else ''} | {r['batch']} | "
            f"{r['compile_s']:.1f} | {r['env_steps_per_s']:,.0f} | {r['physics_steps_per_s']:,.0f} "
            f"| {r['ratio']:.3f} |" for r in extra["per_group"]]
        again = [r for r in extra["per_group"] if "after_compile" in r]
        if again:  # --retime-groups
            groups_md += ["", "Each group alone again, after every compile had ended:", "",
                          "| group | worlds | env steps/s | physics steps/s | ratio |",
                          "|---|---|---|---|---|"] + [
                f"| {r['group']} | {r['batch']} | {r['after_compile']['env_steps_per_s']:,.0f} | "
                f"{r['after_compile']['physics_steps_per_s']:,.0f} | "
                f"{r['after_compile']['ratio']:.3f} |" for r in again]
        print("\n".join(groups_md[2:]))
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(res, indent=2, default=str))
    md = ["| metric | value |", "|---|---|"] + [f"| {a} | {b} |" for a, b in rows]
    out.with_suffix(".md").write_text(
        f"Command: `bench_env.py --batch {args.batch} --steps {args.steps} --groups {groups} "
        f"--substeps {args.substeps} --workers {args.workers}"
        + (" --stage-barriers" if args.stage_barriers else "")
        + (" --impl warp" if args.impl == "warp" else "")
        + (" --physics-only" if args.physics_only else "")
        + (" --reset-pool" if args.reset_pool else "")
        + (f" --warp-graph-mode {args.warp_graph_mode}" if args.warp_graph_mode else "")
        + f" --max-contact-points {args.max_contact_points or 'none'}"
        + "`\n\n" + "\n".join(md + groups_md) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
