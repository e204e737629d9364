"""Does the contact cap change the physics? The scripted Lift grasp with and without it.

    python benchmarks/diag_cap_parity.py --scene Sawyer_Lift --cap 32 --worlds 4 --steps 60

Runs the env (OSC, scripted.lift_policy, the same reset keys) three times: without a contact
cap, with `--cap`, and without a cap but with MJX's own elliptic-cone Hessian
(mjx_solver.stock_solver: the same physics, other float rounding). Prints per variant the most
contacts touching at once per world and the first step of success per world, then the largest
|qpos| difference to the uncapped run at every `--every`-th control step. The grasp is chaotic
in float32, so the rounding-only variant shows how far any tiny difference grows; the cap
changes nothing else while the contacts touching at once stay within it (the dropped slots are
inactive rows with a zero Jacobian).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="Sawyer_Lift", help="ROBOT_Lift or ROBOT_Door")
    p.add_argument("--cap", type=int, default=32, help="contact cap to compare (default 32)")
    p.add_argument("--worlds", type=int, default=4)
    p.add_argument("--steps", type=int, default=60)
    p.add_argument("--every", type=int, default=3, help="print every N-th step's difference")
    p.add_argument("--out", default=None, help="JSON results file")
    args = p.parse_args(argv)
    robot, _, task = args.scene.partition("_")
    if task.lower() not in ("lift", "door"):
        p.error(f"--scene needs a Lift or Door scene (the scripted policy's object), got {args.scene}")

    from manimorph_jax import xla_env

    xla_env.configure()
    import jax
    import numpy as np

    from manimorph_jax import env as env_lib
    from manimorph_jax import mjx_solver, scripted

    params = scripted.LiftParams()
    res = {}
    for name, cap, stock in (("no cap", None, False), (f"cap {args.cap}", args.cap, False),
                             ("no cap, MJX's own Hessian", None, True)):
        env = env_lib.make_env(robot, task.lower(), env_lib.EnvConfig(control="osc",
                                                                      max_contact_points=cap))

        def run(key, env=env):
            s0 = env_lib.batch_reset(env, key, args.worlds)

            def body(s, _):
                s = env_lib.batch_step(env, s, scripted.lift_policy(params, s.obs))
                return s, (s.data.qpos, (s.data._impl.contact.dist < 0).sum(-1),
                           s.metrics["env/success"])
            return jax.lax.scan(body, s0, None, length=args.steps)[1]

        t = time.perf_counter()
        with mjx_solver.stock_solver() if stock else contextlib.nullcontext():
            out = [np.asarray(x) for x in jax.jit(run)(jax.random.PRNGKey(0))]
        succ = out[2] > 0
        res[name] = {"qpos": out[0], "max_touching_per_world": out[1].max(0).tolist(),
                     "first_success_step_per_world": [int(np.argmax(succ[:, w])) if succ[:, w].any()
                                                      else None for w in range(args.worlds)],
                     "wall_s_with_compile": time.perf_counter() - t}
        r = res[name]
        print(f"{name}: {r['wall_s_with_compile']:.0f} s, most touching at once "
              f"{r['max_touching_per_world']}, first success step {r['first_success_step_per_world']}",
              flush=True)
    ref = res["no cap"]["qpos"]
    summary = {"scene": args.scene, "worlds": args.worlds, "steps": args.steps, "variants": {}}
    for name, r in res.items():
        diff = np.abs(r["qpos"] - ref).max(axis=(1, 2))
        if name != "no cap":
            print(f"{name} vs no cap, max |qpos diff| every {args.every} steps: "
                  + " ".join(f"{x:.1e}" for x in diff[::args.every]))
        summary["variants"][name] = {k: v for k, v in r.items() if k != "qpos"}
        summary["variants"][name]["max_qpos_diff_per_step"] = diff.tolist()
    if args.out:
        with open(args.out, "w") as f:
            json.dump(summary, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
