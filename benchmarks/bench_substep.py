"""Where an env step's time goes beyond the physics: one group at a time, four programs.

    python benchmarks/bench_substep.py [--groups osc:Sawyer_lift,IIWA_door,Jaco_wipe] [--batch 683]
        [--impl warp] [--steps 5] [--repeats 5] [--out results/bench_substep]

Per group of `batch` worlds (multi_osc's 8196 worlds are 12 groups of 683), each program a
jitted scan of `steps` control steps of 25 substeps from the env's resets, timed as the median
of `repeats` calls after a warm-up:
  step         mjx.step x 25 with a fixed random ctrl: bench_env's pure-physics bound;
  split        impl warp: warp_physics.split_step's step1 then step2 x 25, ctrl unchanged: the
               physics in the env's two calls per substep, no controller;
  control      controllers.control_step: the env's substeps, the controller included;
  env          env.batch_step with fresh states given (no reset inside: as in training's
               rollouts, whose resets come from a pool): controller, observations, reward,
               auto-reset;
  env_reset    Env.step vmapped with no fresh states: a reset of every world computed inside
               every step (what env.batch_step, which branches on whether a world of the group
               ends, costs on a step where one does);
  reset        env.batch_reset of the group's worlds, once per call (ms per reset: a reset pool's
               cost, once per rollout).
The differences split the env's time per control step into physics (step), the second call of
the split (split - step), the controller (control - split, or control - step), the rest of
the env step (env - control) and the in-step reset (env_reset - env); step / env is the
group's env/physics ratio (issue 3's target 0.8), step / env_reset the same with in-step resets.
Prints a table (ms per control step) and writes <out>.json. `--profile DIR` then traces one call
of each program per group with JAX's profiler (DIR/<group>_<program>/) and prints, per control
step, the GPU events it launched, the device's busy time, its idle share and the longest kernels
(trace_summary.py): which kernels the controller and the env add, and whether the gaps between
launches bound them (into <out>.json's "profile").
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

import jax

from manimorph_jax import controllers as ctl
from manimorph_jax import env as env_lib
from manimorph_jax import multi_env as menv
from manimorph_jax import warp_physics, xla_env
from manimorph_jax.layout import A_SLOT, N_MAX

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_env import physics_step_fn  # noqa: E402  (the env benchmark's pure-physics step)
import trace_summary  # noqa: E402

RESULTS = pathlib.Path(__file__).resolve().parent / "results"


def group_programs(e: env_lib.Env, batch: int, steps: int, key) -> tuple[dict, dict]:
    """The four programs of one group (lowered) and their inputs."""
    eb = e.for_batch(batch)
    m, spec, cfg = eb.mjx_model, eb.arm, eb.cfg
    warp = cfg.impl == "warp"
    k0, k1, k2 = jax.random.split(key, 3)
    state = env_lib.batch_reset(e, k0, batch)
    actions = jax.random.uniform(k1, (steps, batch, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    ctrl = jax.random.uniform(k2, state.data.ctrl.shape, minval=lo, maxval=hi)
    n = cfg.n_substeps
    step_fn = physics_step_fn(cfg)

    def physics(d, u, one):
        def substeps(x, c):  # one world's control step: n substeps at a fixed ctrl
            return jax.lax.fori_loop(0, n, lambda i, y: one(y.replace(ctrl=c)), x)
        return jax.lax.scan(lambda d, _: (jax.vmap(substeps)(d, u), None), d, None, length=steps)[0]

    progs = {"step": lambda d, u: physics(d, u, lambda y: step_fn(m, y))}
    if warp:
        step1, step2 = warp_physics.split_step()
        progs["split"] = lambda d, u: physics(d, u, lambda y: step2(m, step1(m, y)))

    def control(s, acts):
        def one(d, cs, a, mw):  # each world's models, as Env.step takes them
            arm_a, grip_a = eb.split_action(a)
            mw, m_free = eb.substep_models(mw)
            return ctl.control_step(cfg.control, mw, spec, d, cs, arm_a, grip_a, n,
                                    cfg.stage_barriers, cfg.ls_loop, cfg.newton_loop, m_free, warp)

        def body(carry, a):
            return jax.vmap(one)(carry[0], carry[1], a, s.info["model"]), None
        return jax.lax.scan(body, (s.data, s.info["ctrl"]), acts)[0]

    def env_steps(s, acts):
        def body(s, a):
            return env_lib.batch_step(e, s, a, s), None  # fresh = s: no reset computed inside
        return jax.lax.scan(body, s, acts)[0]

    def env_reset_steps(s, acts):
        def body(s, a):
            return jax.vmap(eb.step)(s, a), None  # a reset of every world computed inside
        return jax.lax.scan(body, s, acts)[0]

    lowered = {name: jax.jit(f).lower(state.data, ctrl) for name, f in progs.items()}
    lowered["control"] = jax.jit(control).lower(state, actions)
    lowered["env"] = jax.jit(env_steps).lower(state, actions)
    lowered["env_reset"] = jax.jit(env_reset_steps).lower(state, actions)
    lowered["reset"] = jax.jit(lambda k: env_lib.batch_reset(e, k, batch)).lower(k0)
    inputs = {name: (state.data, ctrl) for name in progs}
    inputs["control"] = inputs["env"] = inputs["env_reset"] = (state, actions)
    inputs["reset"] = (k0,)
    return lowered, inputs


def _write(out: str, res: dict) -> pathlib.Path:
    path = pathlib.Path(out).with_suffix(".json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(res, indent=1, default=float))
    return path


def _profile(compiled: dict, inputs: dict, name: str, args) -> dict:
    """One traced call of each program (already warm), summarised per control step."""
    out = {}
    for prog, fn in compiled.items():
        d = pathlib.Path(args.profile) / f"{name}_{prog}"
        per = 1 if prog == "reset" else args.steps
        try:  # a profiler that fails (e.g. no CUPTI) costs the profile, not the timings
            with jax.profiler.trace(str(d), create_perfetto_trace=True):
                jax.block_until_ready(fn(*inputs[prog]))
            out[prog] = trace_summary.summarize(trace_summary.load_events(d), per)
        except Exception as e:  # noqa: BLE001
            out[prog] = {"error": f"{type(e).__name__}: {e}"}
            print(f"{name} {prog}: profile failed: {out[prog]['error']}", flush=True)
            continue
        unit = "per call" if prog == "reset" else "per control step"
        print(f"{name} {prog} ({unit}): {trace_summary.format_summary(out[prog])}", flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    from manimorph_jax.config import WARP_GRAPH_MODES, WARP_SUBSTEPS

    xla_env.configure()  # jaxlib 0.10's CPU flags (MJX's step took seconds without them)

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--groups", default="osc:Sawyer_lift,IIWA_door,Jaco_wipe",
                   help="a group set or <control>:<Robot>_<task>,... (multi_env.groups_for)")
    p.add_argument("--batch", type=int, default=683, help="worlds per group")
    p.add_argument("--impl", choices=("jax", "warp"), default="warp")
    p.add_argument("--steps", type=int, default=5, help="control steps per timed call")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--warp-graph-mode", default=None, choices=WARP_GRAPH_MODES)
    p.add_argument("--warp-substep", default="split", choices=WARP_SUBSTEPS)
    p.add_argument("--profile", default=None, metavar="DIR",
                   help="after the timing, trace one call of each program per group into DIR and "
                        "summarise its GPU kernels (trace_summary.py)")
    p.add_argument("--out", default=str(RESULTS / "bench_substep"), help="output path without suffix")
    args = p.parse_args(argv)
    if args.batch < 1 or args.steps < 1 or args.repeats < 1:
        p.error("--batch, --steps and --repeats must be >= 1")
    try:
        specs = menv.groups_for(args.groups, 10**6)  # the groups only: --batch is per group
    except ValueError as e:
        p.error(str(e))
    key = jax.random.PRNGKey(0)
    rows, res = [], {"device": str(jax.devices()[0].device_kind), "impl": args.impl,
                     "batch": args.batch, "steps": args.steps, "groups": {}}
    for gs in specs:
        name = f"{gs.robot}_{gs.task}"
        cfg = env_lib.EnvConfig(control=gs.control, impl=args.impl,
                                warp_graph_mode=args.warp_graph_mode, warp_substep=args.warp_substep)
        e = env_lib.make_env(gs.robot, gs.task, cfg)
        t = time.perf_counter()
        lowered, inputs = group_programs(e, args.batch, args.steps, key)
        t_lower = time.perf_counter() - t
        compiled, compile_s, wall = xla_env.compile_all(lowered)
        print(f"{name}: lowered in {t_lower:.1f} s, compiled in {wall:.1f} s", flush=True)
        ms = {}
        for prog, fn in compiled.items():
            jax.block_until_ready(fn(*inputs[prog]))  # warm-up (Warp's graphs captured here)
            ts = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                jax.block_until_ready(fn(*inputs[prog]))
                ts.append(time.perf_counter() - t)
            # ms per control step; the reset program's per call
            ms[prog] = sorted(ts)[len(ts) // 2] / (1 if prog == "reset" else args.steps) * 1e3
        base = ms.get("split", ms["step"])
        derived = {"second_call_ms": ms["split"] - ms["step"] if "split" in ms else None,
                   "controller_ms": ms["control"] - base, "env_rest_ms": ms["env"] - ms["control"],
                   "in_step_reset_ms": ms["env_reset"] - ms["env"],
                   "ratio_env_over_step": ms["step"] / ms["env"],
                   "ratio_env_reset_over_step": ms["step"] / ms["env_reset"]}
        res["groups"][name] = {"ms_per_control_step": ms, **derived, "compile_s": compile_s}
        if args.profile:
            res["groups"][name]["profile"] = _profile(compiled, inputs, name, args)
        _write(args.out, res)  # after each group: a stage cut at its limit keeps the groups done
        rows.append((name, ms, derived))
        print(f"{name}: " + ", ".join(f"{k} {v:.2f} ms" for k, v in ms.items())
              + f"; env/physics {derived['ratio_env_over_step']:.3f} "
              f"({derived['ratio_env_reset_over_step']:.3f} with in-step resets)", flush=True)
    head = ["group", "step", "split", "control", "env", "env_reset", "reset (per call)", "2nd call",
            "controller", "env rest", "in-step reset", "ratio", "ratio, in-step resets"]
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for name, ms, d in rows:
        f = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        print(f"| {name} | {f(ms['step'])} | {f(ms.get('split'))} | {f(ms['control'])} | "
              f"{f(ms['env'])} | {f(ms['env_reset'])} | {f(ms['reset'])} | "
              f"{f(d['second_call_ms'])} | {f(d['controller_ms'])} | {f(d['env_rest_ms'])} | "
              f"{f(d['in_step_reset_ms'])} | {d['ratio_env_over_step']:.3f} | "
              f"{d['ratio_env_reset_over_step']:.3f} |")
    print(f"wrote {_write(args.out, res)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
