"""Where one batched mjx.step spends its time: per stage, per solver cap, per friction cone.

    python benchmarks/diag_mjx_stages.py ROBOT TASK [--batch 16384] [--caps 50/50 8/8 4/4 ...]

The worlds start from the scene's keyframe with small random joint velocities and are stepped
`--settle` steps (the object comes to rest on the table, contacts are active and the worlds
differ), then each stage of `mjx.forward` is jitted and vmapped on its own and timed on that
batch: kinematics+inertia, collision, constraint assembly, velocity/actuation/acceleration, the
constraint solver at each `--caps` cap, and the full step at each `--step-caps` cap with the
scene's friction cone and at the last one with the pyramidal cone. MJX's line search is a scan
of `ls_iterations` conditional steps, which under vmap all execute; its Newton loop runs until
the slowest world of the batch stops. C MuJoCo's own iteration counts on the same scene are
printed first, for reference. A timestamp follows every stage, so a run killed at its time
limit still shows its figures.
"""

from __future__ import annotations

import argparse
import copy
import time

T0 = time.perf_counter()


def stamp(*msg) -> None:
    print(f"[{time.perf_counter() - T0:6.1f} s]", *msg, flush=True)


def _caps(text: str) -> tuple[int, int]:
    it, _, ls = text.partition("/")
    try:
        return int(it), int(ls or it)
    except ValueError:
        raise argparse.ArgumentTypeError(f"bad cap {text!r}: expected ITER/LS, e.g. 8/8") from None


def _c_solver_stats(m, steps: int):
    """C MuJoCo's own Newton iterations per step and line-search evaluations per iteration."""
    import mujoco
    import numpy as np

    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qvel[:] = 0.05 * np.random.default_rng(0).standard_normal(m.nv)
    niter, neval = [], []
    for _ in range(steps):
        mujoco.mj_step(m, d)
        n = int(d.solver_niter[0])
        niter.append(n)
        if n:
            neval.extend(int(d.solver[i].neval) for i in range(min(n, len(d.solver))))
    return np.asarray(niter), np.asarray(neval or [0])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robot")
    p.add_argument("task")
    p.add_argument("--batch", type=int, default=16384)
    p.add_argument("--settle", type=int, default=40, help="steps before timing")
    p.add_argument("--repeats", type=int, default=5, help="timed calls per stage (median)")
    p.add_argument("--caps", type=_caps, nargs="+", default=[(50, 50), (10, 10), (4, 4), (2, 2)],
                   help="solver caps ITER/LS for the solver stage")
    p.add_argument("--step-caps", type=_caps, nargs="+", default=[(50, 50), (8, 8)],
                   help="solver caps ITER/LS for the full step (the pyramidal cone: the last one)")
    p.add_argument("--no-pyramidal", action="store_true", help="skip the pyramidal-cone variant")
    args = p.parse_args(argv)
    from manimorph_jax import xla_env

    xla_env.configure()
    import jax
    import jax.numpy as jnp
    import mujoco
    import numpy as np
    from mujoco import mjx
    from mujoco.mjx._src import collision_driver, constraint, forward, smooth, solver

    from manimorph_jax import scenes
    from manimorph_jax.env import with_solver_caps

    stamp(jax.devices())
    scene = scenes.load_scene(args.robot, args.task)
    b = args.batch

    def timed(name, fn, *xs):
        t = time.perf_counter()
        c = jax.jit(fn).lower(*xs).compile()
        tc = time.perf_counter() - t
        out = jax.block_until_ready(c(*xs))
        ts = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            jax.block_until_ready(c(*xs))
            ts.append(time.perf_counter() - t)
        ms = 1e3 * float(np.median(ts))
        stamp(f"{name:<34s} {ms:9.3f} ms  ({b / ms * 1e3:>13,.0f} /s)  compile {tc:5.1f} s")
        return out

    def settled(mj_model):
        mx = mjx.put_model(mj_model)
        d = mjx.make_data(mx).replace(qpos=jnp.asarray(scene.mj_model.key_qpos[0]))
        qv = 0.05 * jax.random.normal(jax.random.PRNGKey(0), (b, mx.nv))
        db = jax.vmap(lambda v: d.replace(qvel=v))(qv)

        def run(db):
            return jax.lax.fori_loop(0, args.settle, lambda _, x: jax.vmap(mjx.step, (None, 0))(mx, x), db)

        db = jax.block_until_ready(jax.jit(run)(db))
        return mx, db

    m = scene.mj_model
    niter, neval = _c_solver_stats(m, args.settle + 200)
    stamp(f"C MuJoCo, {args.settle + 200} steps from the keyframe: solver iterations per step "
          f"mean {niter.mean():.2f} max {niter.max()}; line-search evaluations per iteration "
          f"mean {neval.mean():.2f} max {neval.max()}")
    stamp(f"{args.robot}_{args.task}: nv {m.nv}, ngeom {m.ngeom}, cone {m.opt.cone}, "
          f"iterations {m.opt.iterations}/{m.opt.ls_iterations}, batch {b}")
    mx, db = settled(m)
    ncon = np.asarray(db._impl.contact.dist < 0).sum(-1) if hasattr(db, "_impl") else None
    stamp(f"settled {args.settle} steps; efc rows {db._impl.efc_J.shape[-2]}, "
          f"active contacts per world mean {ncon.mean():.1f} max {ncon.max()}")
    v = jax.vmap
    pos = timed("fwd_position (all)", v(lambda d: forward.fwd_position(mx, d)), db)

    def kin(d):
        for f in (smooth.kinematics, smooth.com_pos, smooth.camlight, smooth.tendon, smooth.crb,
                  smooth.tendon_armature, smooth.factor_m):
            d = f(mx, d)
        return d

    timed("  kinematics+com+crb+factor", v(kin), db)
    timed("  collision", v(lambda d: collision_driver.collision(mx, d)), pos)
    timed("  make_constraint", v(lambda d: constraint.make_constraint(mx, d)), pos)

    def vel_acc(d):
        d = forward.fwd_velocity(mx, d)
        d = forward.fwd_actuation(mx, d)
        return forward.fwd_acceleration(mx, d)

    pre = timed("fwd_velocity+actuation+accel", v(vel_acc), pos)
    for it, ls in args.caps:
        mc = with_solver_caps(mx, it, ls)
        out = timed(f"solver.solve caps {it}/{ls}", v(lambda d, mc=mc: solver.solve(mc, d)), pre)
    for it, ls in args.step_caps:
        mc = with_solver_caps(mx, it, ls)
        timed(f"mjx.step caps {it}/{ls}", v(lambda d, mc=mc: mjx.step(mc, d)), db)
    if not args.no_pyramidal and m.opt.cone != mujoco.mjtCone.mjCONE_PYRAMIDAL:
        m2 = copy.copy(scene.mj_model)
        m2.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
        mx2, db2 = settled(m2)
        stamp(f"pyramidal: efc rows {db2._impl.efc_J.shape[-2]}")
        for it, ls in args.step_caps[-1:]:
            mc = with_solver_caps(mx2, it, ls)
            timed(f"mjx.step pyramidal caps {it}/{ls}", v(lambda d, mc=mc: mjx.step(mc, d)), db2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
