"""XLA flag variants vs compile time and speed of the env's physics program, and parallel compiles.

    python benchmarks/diag_xla_flags.py [--scene IIWA_Lift] [--batch 16384] [--out DIR]
        [--newton-loops while fixed]

Each variant runs in its own process (XLA reads its flags once, at backend start) and compiles
the program the envs run per control step: a fori_loop of 25 vmapped mjx.step calls at the
envs' solver caps. It prints the compile time and the time per control step at `batch` worlds,
and, for the variants marked `single`, at one world, where the time is launch latency rather
than work. The last stage compiles `--parallel` scenes at once in threads of one process (the
XLA compiler releases the GIL), with the fastest variant's flags, to see whether separate
programs compile concurrently. A variant that fails (an unknown flag aborts XLA) is reported
and skipped. `--newton-loops while fixed` runs each variant with MJX's Newton while_loop and
with its static-length stand-in (EnvConfig.newton_loop; labels `<variant>+fixed`). Results:
DIR/xla_flags.json and a table on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

VARIANTS = {
    "default": ("", True),
    "autotune0": ("--xla_gpu_autotune_level=0", False),
    "cmdbuf_while": ("--xla_gpu_enable_command_buffer=FUSION,CUBLAS,CUBLASLT,CUSTOM_CALL,CUDNN,"
                     "WHILE,CONDITIONAL", True),
    "autotune0_cmdbuf_while": ("--xla_gpu_autotune_level=0 --xla_gpu_enable_command_buffer=FUSION,"
                               "CUBLAS,CUBLASLT,CUSTOM_CALL,CUDNN,WHILE,CONDITIONAL", False),
    # Session 7: Door's fused step is 10-50x slower than its stages at some batch sizes. Two
    # passes whose output depends on shapes and that MJX's scatters and loops go through:
    "no_scatter_determinism": ("--xla_gpu_enable_scatter_determinism_expander=false", False),
    "no_loop_unrolling": ("--xla_gpu_enable_while_loop_unrolling=WHILE_LOOP_UNROLLING_NO_UNROLL",
                          False),
}
SUBSTEPS = 25


def _program(scene: str, batch: int, newton_loop: str = "while"):
    """(jitted control-step program, its batched input) for `scene` at `batch` worlds."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from manimorph_jax import scenes
    from manimorph_jax.controllers import step_fn
    from manimorph_jax.env import SOLVER_CAPS, with_solver_caps

    robot, task = scene.split("_")
    sc = scenes.load_scene(robot, task)
    mx = with_solver_caps(sc.mjx_model, *SOLVER_CAPS)
    d = mjx.make_data(mx).replace(qpos=jnp.asarray(sc.spec.init_qpos))
    db = jax.tree.map(lambda x: jnp.broadcast_to(x, (batch,) + x.shape), d)
    arm, lo, hi = sc.spec.arm_dof_adr, *(jnp.asarray(x) for x in sc.spec.arm_ctrlrange.T)
    step = step_fn(False, newton_loop=newton_loop)

    def control_step(d):  # gravity-compensating hold, as bench_physics
        def sub(i, d):
            tau = jnp.clip(d.qfrc_bias[arm], lo, hi)
            return step(mx, d.replace(ctrl=d.ctrl.at[sc.spec.arm_actuator_ids].set(tau)))
        return jax.lax.fori_loop(0, SUBSTEPS, sub, d)

    return jax.jit(jax.vmap(control_step)), db


def _time(compiled, x, reps: int = 3) -> float:
    import jax

    x = jax.block_until_ready(compiled(x))
    t = time.perf_counter()
    for _ in range(reps):
        x = compiled(x)
    jax.block_until_ready(x)
    return (time.perf_counter() - t) / reps


def child(scene: str, batch: int, single: bool, newton_loop: str = "while") -> dict:
    import jax

    res = {"device": str(jax.devices()[0].device_kind), "xla_flags": os.environ.get("XLA_FLAGS", ""),
           "newton_loop": newton_loop}
    for b in ([1] if single else []) + [batch]:
        fn, x = _program(scene, b, newton_loop)
        t = time.perf_counter()
        c = fn.lower(x).compile()
        res[f"compile_s_b{b}"] = time.perf_counter() - t
        dt = _time(c, x)
        res[f"ms_per_control_step_b{b}"] = 1e3 * dt
        res[f"physics_steps_per_s_b{b}"] = b * SUBSTEPS / dt
        print(json.dumps({k: v for k, v in res.items() if k.endswith(f"b{b}")}), flush=True)
    return res


def child_parallel(scenes: list[str], batch: int) -> dict:
    progs = [_program(s, batch) for s in scenes]
    t = time.perf_counter()
    lowered = [fn.lower(x) for fn, x in progs]
    t_lower = time.perf_counter() - t

    from manimorph_jax import xla_env

    _, each, wall = xla_env.compile_all(dict(enumerate(lowered)))
    return {"scenes": scenes, "lower_s_total": t_lower, "parallel_compile_wall_s": wall,
            "compile_s_each": [each[i] for i in range(len(scenes))]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="IIWA_Lift")
    p.add_argument("--batch", type=int, default=16384)
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--parallel", nargs="*", default=["IIWA_Lift", "Sawyer_Lift", "Jaco_Door", "Kinova3_Wipe"])
    p.add_argument("--newton-loops", nargs="+", default=["while"], choices=["while", "fixed"],
                   help="run each variant with these Newton loops (EnvConfig.newton_loop)")
    p.add_argument("--newton-loop", default="while", help=argparse.SUPPRESS)
    p.add_argument("--timeout", type=float, default=150.0, help="seconds per variant")
    p.add_argument("--out", default="benchmarks/results/xla_flags")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:  # inside a variant's process
        from manimorph_jax import xla_env

        xla_env.configure()  # the CPU fusion flag where this jaxlib needs it (local runs)
        res = (child_parallel(args.parallel, args.batch) if args.child == "parallel"
               else child(args.scene, args.batch, VARIANTS[args.child][1], args.newton_loop))
        print("RESULT " + json.dumps(res), flush=True)
        return 0
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}

    def run(name: str, flags: str, newton_loop: str = "while") -> dict:
        env = dict(os.environ, XLA_FLAGS=flags, PYTHONUNBUFFERED="1")
        label = name if newton_loop == "while" else f"{name}+{newton_loop}"
        t = time.perf_counter()
        try:
            cp = subprocess.run([sys.executable, __file__, "--child", name, "--scene", args.scene,
                                 "--batch", str(args.batch), "--newton-loop", newton_loop,
                                 "--parallel", *args.parallel],
                                env=env, capture_output=True, text=True, timeout=args.timeout)
            text = cp.stdout + cp.stderr
        except subprocess.TimeoutExpired as e:
            text = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            text += f"\nTIMEOUT after {args.timeout:.0f} s"
        lines = [ln for ln in text.splitlines() if ln.startswith("RESULT ")]
        r = json.loads(lines[-1][7:]) if lines else {"error": text.strip().splitlines()[-3:]}
        r["wall_s"] = time.perf_counter() - t
        print(f"== {label} ({flags or 'no flags'}): {json.dumps(r)}", flush=True)
        (out / f"{label}.log").write_text(text)
        return r

    for name in args.variants:
        for nl in args.newton_loops:
            results[name if nl == "while" else f"{name}+{nl}"] = run(name, VARIANTS[name][0], nl)
    key = f"physics_steps_per_s_b{args.batch}"
    ok = {n: r for n, r in results.items() if key in r}
    if ok and args.parallel:
        best = max(ok, key=lambda n: ok[n][key])
        results["parallel"] = run("parallel", VARIANTS[best.split("+")[0]][0])
        results["parallel"]["flags_of"] = best
    (out / "xla_flags.json").write_text(json.dumps(results, indent=2))
    print(f"{'variant':<24} {'compile s':>10} {'ms/ctrl step':>13} {'phys steps/s':>13} {'1-world ms':>11}")
    for n, r in ok.items():
        print(f"{n:<24} {r[f'compile_s_b{args.batch}']:>10.1f} {r[f'ms_per_control_step_b{args.batch}']:>13.2f} "
              f"{r[key]:>13,.0f} {r.get('ms_per_control_step_b1', float('nan')):>11.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
