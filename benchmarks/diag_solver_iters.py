"""How many Newton and line-search iterations MJX's solver really runs, per world and batched.

    python benchmarks/diag_solver_iters.py --scene Sawyer_Lift --worlds 16 --steps 40

MJX 3.17 runs the Newton loop as a `while_loop` and each Newton iteration's line search as a
`scan` of `ls_iterations` steps whose body is a `lax.cond` (solver._while_loop_scan). Under
`vmap` that cond becomes a select, so a batched step always runs every line-search step for
every world (8 Newton x 8 line-search steps at the envs' caps), however early each world's search
converged; the Newton `while_loop` under vmap runs until the slowest world of the batch stops.

This runs the env (OSC, random actions in [-1, 1], the envs' solver caps and contact cap) one
world at a time (no vmap, so each loop runs only what that world needs) and records through a
host callback, per physics substep, each Newton iteration's line-search steps. From these it
prints the distributions and what a batch of B worlds would run per substep:
  - scan (MJX as is): max over worlds of Newton iterations x ls_iterations line-search steps;
  - while (a `while_loop` line search): sum over Newton iterations k of the max over the worlds
    still iterating of their line-search steps at k;
estimated for large B from the per-(world, iteration) distribution, assuming worlds are
independent (a world's counts vary from substep to substep). These are counts, not GPU times:
on the GPU each line-search step is a chain of small kernels, so the counts bound the saving.
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", default="Sawyer_Lift", help="ROBOT_TASK, e.g. Sawyer_Lift, IIWA_Door")
    p.add_argument("--control", default="osc", choices=("osc", "jnt"))
    p.add_argument("--worlds", type=int, default=16, help="worlds run one at a time")
    p.add_argument("--steps", type=int, default=40, help="control steps per world (25 substeps each)")
    p.add_argument("--batches", nargs="+", type=int, default=[1, 16, 1024, 16384],
                   help="batch sizes to estimate the batched counts for")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--tolerance", default="1e-6",
                   help="the solver's tolerance (default: the envs' SOLVER_TOLERANCE, 1e-6; "
                        "'scene': the scenes' own, MuJoCo's 1e-8)")
    p.add_argument("--out", default=None, help="JSON results file")
    args = p.parse_args(argv)
    robot, _, task = args.scene.partition("_")

    from manimorph_jax import xla_env

    xla_env.configure()
    import jax
    import numpy as np
    from mujoco.mjx._src import solver as mjx_solver_mod

    from manimorph_jax import env as env_lib
    from manimorph_jax.layout import A_SLOT, N_MAX

    try:
        tolerance = env_lib.parse_tolerance(args.tolerance)
    except ValueError as e:
        p.error(str(e))
    env = env_lib.make_env(robot, task.lower(), env_lib.EnvConfig(
        control=args.control, solver_tolerance=tolerance))
    ls_cap = int(env.mjx_model.opt.ls_iterations)
    newton_cap = int(env.mjx_model.opt.iterations)
    log: list[tuple[int, int]] = []  # (newton iteration index, line-search steps) in call order

    def record(niter, ls_iter):
        log.append((int(niter), int(ls_iter)))

    orig_ls = mjx_solver_mod._linesearch
    orig_scan = mjx_solver_mod._while_loop_scan
    current = {}

    def ls_wrapper(m, d, ctx):
        current["niter"] = ctx.solver_niter
        return orig_ls(m, d, ctx)

    def scan_wrapper(cond_fun, body_fun, init_val, max_iter):
        out = orig_scan(cond_fun, body_fun, init_val, max_iter)
        jax.debug.callback(record, current["niter"], out.ls_iter, ordered=True)
        return out

    mjx_solver_mod._linesearch, mjx_solver_mod._while_loop_scan = ls_wrapper, scan_wrapper
    try:
        def rollout(key):
            k0, k1 = jax.random.split(key)
            s = env.reset(k0)
            acts = jax.random.uniform(k1, (args.steps, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)

            def body(s, a):
                return env.step(s, a * env.act_mask), None
            return jax.lax.scan(body, s, acts)[0].data.qpos

        t = time.perf_counter()
        run = jax.jit(rollout).lower(jax.random.PRNGKey(0)).compile()
        print(f"compiled in {time.perf_counter() - t:.1f} s", flush=True)
        worlds = []  # per world: list over substeps of list over Newton iterations of ls steps
        keys = jax.random.split(jax.random.PRNGKey(args.seed), args.worlds)
        for w in range(args.worlds):
            log.clear()
            jax.block_until_ready(run(keys[w]))
            jax.effects_barrier()
            subs, cur = [], None
            for niter, ls in log:
                if niter == 0:
                    cur = []
                    subs.append(cur)
                cur.append(ls)
            worlds.append(subs)
    finally:
        mjx_solver_mod._linesearch, mjx_solver_mod._while_loop_scan = orig_ls, orig_scan

    n_sub = min(len(s) for s in worlds)
    newton = np.array([[len(s[i]) for i in range(n_sub)] for s in worlds])  # [W, substeps]
    ls_all = np.concatenate([np.array(x) for s in worlds for x in s[:n_sub]])
    # ls steps at Newton iteration k, per (world, substep); 0 where the world had stopped
    ls_k = np.zeros((len(worlds), n_sub, newton_cap), int)
    for w, s in enumerate(worlds):
        for i in range(n_sub):
            ls_k[w, i, :len(s[i])] = s[i]

    def hist(x, cap):
        return {int(v): round(float(np.mean(x == v)), 4) for v in range(cap + 1) if np.any(x == v)}

    def expected_max(samples, cap, batch):
        """E[max of `batch` independent draws] from the empirical distribution of `samples`."""
        cdf = np.array([np.mean(samples <= v) for v in range(cap + 1)])
        return float(sum(1.0 - cdf[v - 1] ** batch for v in range(1, cap + 1)))

    print(f"{args.scene} {args.control}: {len(worlds)} worlds x {n_sub} substeps, caps "
          f"{newton_cap} Newton / {ls_cap} line search")
    print(f"Newton iterations per substep: {hist(newton, newton_cap)}")
    print(f"line-search steps per Newton iteration: {hist(ls_all, ls_cap)}")
    # per Newton iteration k: which (world, substep) pairs reach it, and their line-search steps
    reach = [newton.ravel() > k for k in range(newton_cap)]
    at = [ls_k[..., k].ravel()[alive] for k, alive in enumerate(reach)]
    by_k = {}
    for k in range(newton_cap):
        if reach[k].any():
            by_k[k + 1] = {"share_of_substeps": round(float(reach[k].mean()), 4),
                           "ls_zero": round(float(np.mean(at[k] == 0)), 4),
                           "ls_at_cap": round(float(np.mean(at[k] == ls_cap)), 4),
                           "ls_mean": round(float(at[k].mean()), 2)}
            print(f"  Newton iteration {k + 1}: in {reach[k].mean():.1%} of substeps; line search "
                  f"0 steps {by_k[k + 1]['ls_zero']:.1%}, at the cap {by_k[k + 1]['ls_at_cap']:.1%}, "
                  f"mean {by_k[k + 1]['ls_mean']}")
    rows = []
    for b in args.batches:
        if b <= len(worlds):  # measured: the first b worlds together, per substep
            nb = newton[:b].max(0)
            scan = float(np.mean(nb * ls_cap))
            whl = float(np.mean(ls_k[:b].max(0).sum(-1)))
            how = "measured"
        else:  # estimated from the per-iteration distributions (independent worlds)
            en = expected_max(newton.ravel(), newton_cap, b)
            scan = en * ls_cap
            whl = 0.0
            for k in range(newton_cap):  # some world of the batch still iterating at k
                if not reach[k].any():
                    break
                p_alive_batch = 1.0 - (1.0 - reach[k].mean()) ** b
                whl += p_alive_batch * expected_max(at[k], ls_cap, max(1, int(round(b * reach[k].mean()))))
            how = "estimated"
        rows.append({"batch": b, "how": how, "scan_ls_steps": round(scan, 2),
                     "while_ls_steps": round(whl, 2)})
        print(f"  B={b:>6} ({how}): line-search steps per substep, scan {scan:.1f}, "
              f"while {whl:.1f} ({whl / scan if scan else 0:.2f}x)")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"scene": args.scene, "control": args.control, "worlds": len(worlds),
                       "substeps": n_sub, "caps": [newton_cap, ls_cap],
                       "newton_hist": hist(newton, newton_cap), "ls_hist": hist(ls_all, ls_cap), "by_newton_iteration": by_k,
                       "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
