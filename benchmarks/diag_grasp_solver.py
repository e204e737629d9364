"""Do the solver's options change the physics? The scripted Lift grasp under several of them.

    python benchmarks/diag_grasp_solver.py --scene Sawyer_Lift --worlds 16 --steps 60 \\
        --variants 8/8@1e-8 8/8@1e-6 5/8@1e-6 8/8@1e-8:stock 8/8@1e-6:while

Each variant is `NEWTON/LINESEARCH@TOLERANCE`, optionally with `:stock` (MJX's own
elliptic-cone Hessian instead of mjx_solver's: the same physics, other float rounding) or
`:while` (EnvConfig.ls_loop "while"). The env (OSC, scripted.lift_policy, the envs' contact cap,
the same reset keys) runs once per variant; printed per variant: the worlds that lift the cube,
the first success step per world, the mean return, and the largest |qpos| difference to the
first variant at the chosen steps. The grasp is chaotic in float32, so the rounding-only
`:stock` variant shows how far any tiny difference grows. Session 14's caps table and session
16's tolerance tables (BENCHMARKS.md, "Where a batched step goes") are such comparisons.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import sys
import time

VARIANT = re.compile(r"^(\d+)/(\d+)@([0-9.eE+-]+)(?::(stock|while))?$")


def parse_variant(text: str) -> dict:
    """'8/8@1e-6[:stock|:while]' -> {"caps": (8, 8), "tolerance": 1e-6, "kind": "" | ...}."""
    m = VARIANT.match(text)
    if not m or int(m[1]) < 1 or int(m[2]) < 1 or not float(m[3]) > 0:
        raise argparse.ArgumentTypeError(
            f"bad variant {text!r}: expected NEWTON/LINESEARCH@TOLERANCE[:stock|:while], "
            "e.g. 8/8@1e-6 or 8/8@1e-8:stock")
    return {"name": text, "caps": (int(m[1]), int(m[2])), "tolerance": float(m[3]),
            "kind": m[4] or ""}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="Sawyer_Lift", help="ROBOT_Lift (the scripted policy's cube)")
    p.add_argument("--variants", nargs="+", type=parse_variant,
                   default=[parse_variant(v) for v in ("8/8@1e-8", "8/8@1e-6", "8/8@1e-8:stock")],
                   help="solver variants; the first is the reference of the differences")
    p.add_argument("--worlds", type=int, default=16)
    p.add_argument("--steps", type=int, default=60)
    p.add_argument("--seed", type=int, default=0, help="reset key")
    p.add_argument("--at", nargs="+", type=int, default=[5, 15, 30, 60],
                   help="control steps (1-based) at which to print the qpos differences")
    p.add_argument("--out", default=None, help="JSON results file")
    args = p.parse_args(argv)
    robot, _, task = args.scene.partition("_")
    if task.lower() != "lift":
        p.error(f"--scene needs a Lift scene (the scripted policy lifts its cube), got {args.scene}")
    at = [s for s in args.at if 1 <= s <= args.steps]

    from manimorph_jax import xla_env

    xla_env.configure()
    import jax
    import numpy as np

    from manimorph_jax import env as env_lib
    from manimorph_jax import mjx_solver, scripted

    params = scripted.LiftParams()
    rows, ref = [], None
    for v in args.variants:
        env = env_lib.make_env(robot, "lift", env_lib.EnvConfig(
            control="osc", solver_iterations=v["caps"][0], ls_iterations=v["caps"][1],
            solver_tolerance=v["tolerance"], ls_loop="while" if v["kind"] == "while" else "scan"))

        def run(key, env=env):
            s0 = env_lib.batch_reset(env, key, args.worlds)

            def body(s, _):
                s = env_lib.batch_step(env, s, scripted.lift_policy(params, s.obs))
                return s, (s.reward, s.metrics["env/success"], s.data.qpos)
            return jax.lax.scan(body, s0, None, length=args.steps)[1]

        t = time.perf_counter()
        ctx = mjx_solver.stock_solver() if v["kind"] == "stock" else contextlib.nullcontext()
        with ctx:  # the stock Hessian is chosen when the program is traced
            reward, success, qpos = (np.asarray(x) for x in jax.jit(run)(jax.random.PRNGKey(args.seed)))
        ok = success > 0
        first = [int(np.argmax(ok[:, w])) + 1 if ok[:, w].any() else None for w in range(args.worlds)]
        ref = qpos if ref is None else ref
        diff = np.abs(qpos - ref).max(axis=(1, 2))
        row = {"variant": v["name"], "worlds_lifted": int(ok.any(0).sum()), "first_success": first,
               "mean_return": float(reward.sum(0).mean()), "seconds": time.perf_counter() - t,
               "qpos_diff_to_first": {str(s): float(diff[s - 1]) for s in at}}
        rows.append(row)
        print(f"{v['name']}: {row['worlds_lifted']} / {args.worlds} worlds lift the cube, first "
              f"success steps {first}, mean return {row['mean_return']:.2f}; largest qpos "
              f"difference to {args.variants[0]['name']} at steps {at}: "
              f"{[f'{diff[s - 1]:.1e}' for s in at]} ({row['seconds']:.0f} s)", flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"scene": args.scene, "worlds": args.worlds, "steps": args.steps,
                       "seed": args.seed, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
