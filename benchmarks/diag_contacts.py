"""How many MJX contacts are active per world during an episode (to choose a contact cap).

    python benchmarks/diag_contacts.py --scene Sawyer_Lift --policy lift --worlds 4 --steps 80
    python benchmarks/diag_contacts.py --scene Jaco_Door --policy lift --worlds 4 --steps 80

Runs the env (OSC, auto-reset) for `steps` control steps on `worlds` worlds under a policy
(`lift`: scripted.lift_policy, which moves onto the object node and closes the gripper: Lift's
cube, Door's handle (it then keeps pressing, Door's grasp-flag column being the hinge angle);
`random`: uniform actions in [-1, 1]; `zero`)
and counts, after every control step, the contacts whose distance is below 0 (in contact) and
below `--near` (about to be). MJX gives every contact each geom pair could make a slot (the
scene's slot count is printed); `EnvConfig.max_contact_points` keeps only the deepest N, which
changes nothing while no more than N are in contact. The counts are of the last substep of each
control step. Prints per-world maxima and the episode's success rate (Lift: the grasp happened).
The env has no contact cap here unless `--max-contact-points N` is given (the envs' default is
env.CONTACT_CAP), so the counts are not limited by one.
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="Sawyer_Lift", help="ROBOT_TASK, e.g. Jaco_Door")
    p.add_argument("--policy", choices=("lift", "random", "zero"), default="lift")
    p.add_argument("--worlds", type=int, default=4)
    p.add_argument("--steps", type=int, default=80)
    p.add_argument("--near", type=float, default=0.005, help="'near' distance (m)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-contact-points", type=int, default=None,
                   help="contact cap (default: none, every slot, so the counts are not capped)")
    p.add_argument("--out", default=None, help="JSON results file")
    args = p.parse_args(argv)
    robot, _, task = args.scene.partition("_")
    task = task.lower()
    if args.policy == "lift" and task == "wipe":
        p.error("--policy lift needs a Lift or Door scene (an object node), got " + args.scene)

    from manimorph_jax import xla_env

    xla_env.configure()
    import jax
    import jax.numpy as jnp
    import numpy as np

    from manimorph_jax import env as env_lib
    from manimorph_jax import scripted
    from manimorph_jax.layout import A_SLOT, N_MAX

    env = env_lib.make_env(robot, task, env_lib.EnvConfig(
        control="osc", max_contact_points=args.max_contact_points))
    key = jax.random.PRNGKey(args.seed)
    params = scripted.LiftParams()

    def policy(obs, k):
        if args.policy == "lift":
            return scripted.lift_policy(params, obs)
        if args.policy == "zero":
            return jnp.zeros((args.worlds, N_MAX, A_SLOT))
        return jax.random.uniform(k, (args.worlds, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)

    def run(key):
        s0 = env_lib.batch_reset(env, key, args.worlds)

        def body(s, k):
            s = env_lib.batch_step(env, s, policy(s.obs, k))
            dist = s.data._impl.contact.dist
            return s, ((dist < 0).sum(-1), (dist < args.near).sum(-1), s.metrics["env/success"])
        return jax.lax.scan(body, s0, jax.random.split(key, args.steps))[1]

    t = time.perf_counter()
    touching, near, success = jax.block_until_ready(jax.jit(run)(key))
    wall = time.perf_counter() - t
    touching, near, success = (np.asarray(x) for x in (touching, near, success))
    slots = int(env._data0._impl.contact.dist.shape[-1])
    res = {"scene": args.scene, "policy": args.policy, "worlds": args.worlds,
           "steps": args.steps, "slots": slots,
           "max_touching_per_world": touching.max(0).tolist(),
           "max_near_per_world": near.max(0).tolist(),
           "max_touching": int(touching.max()), "max_near": int(near.max()),
           "success_any_step_per_world": success.max(0).tolist(),
           "max_contact_points": args.max_contact_points,
           "wall_s_with_compile": wall}
    print(json.dumps(res))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
