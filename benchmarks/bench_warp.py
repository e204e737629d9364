"""Pure physics of the exported scenes under MuJoCo Warp (mujoco_warp), beside MJX's JAX backend.

    python benchmarks/bench_warp.py [--scenes Sawyer_Lift IIWA_Door Jaco_Wipe]
        [--batches 1024 4096 16384] [--steps 25] [--apis native jax] [--device cuda:0] [--out DIR]
        [--groups-batch 683 [--groups-steps 20]] [--graph-mode WARP]

The question it answers (issue 2): MJX's JAX backend tops out near 1M physics steps/s at 16384
worlds on one H100 for these scenes (BENCHMARKS.md, "Pure physics"), half the 2M target. Does
MuJoCo's Warp backend, on the same exported scenes with the envs' solver settings, reach it?
It runs bench_physics.py's workload: from the scene's keyframe with 1e-3 rad of joint noise
per world, a gravity-compensation hold (arm torque = qfrc_bias, clipped to the control range;
gripper servos hold their initial opening) set by a small Warp kernel before every
`mujoco_warp.step`; Newton solver at the envs' caps (8 / 8 iterations) and tolerance (1e-6).
`steps` steps are captured in one CUDA graph and the graph is launched (after a warm-up launch)
`--repeats` times; physics steps/s = worlds x steps / seconds per launch. Also recorded: the
first step's wall time (Warp's kernel compile, cached on disk afterwards), the graph capture
time, the largest active contact count (nacon), whether any qpos went NaN, and, before the
timing, world 0's qpos after 10 steps against C MuJoCo's (float64) from the same state and
control. On a CPU (no CUDA driver) it runs Warp's CPU device: a check of the code path, not of
speed.

Imports no JAX. Writes DIR/warp.json after every scene and a table on stdout.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
CHECK_STEPS = 10  # steps compared with C MuJoCo (world 0) before timing
SOLVER = {"iterations": 8, "ls_iterations": 8, "tolerance": 1e-6}  # env.SOLVER_CAPS, SOLVER_TOLERANCE
GRAPH_MODE = None  # jax api: --graph-mode (a warp.JaxCallableGraphMode name; None: MJX's default)


def _put_model_jax(m):
    """mjx.put_model(m, impl="warp") under GRAPH_MODE."""
    from mujoco import mjx

    if GRAPH_MODE is None:
        return mjx.put_model(m, impl="warp")
    import warp

    return mjx.put_model(m, impl="warp", graph_mode=getattr(warp.JaxCallableGraphMode, GRAPH_MODE))


def load(scene: str):
    """(MjModel, arm actuator ids, arm dof addresses, arm qpos addresses, gripper actuator ids)
    from assets/ and its manifest, without importing the package (no JAX)."""
    import mujoco

    manifest = json.loads((ROOT / "assets" / "manifest.json").read_text())["scenes"]
    if scene not in manifest:
        raise SystemExit(f"bench_warp: unknown scene {scene!r}; valid: {', '.join(sorted(manifest))}")
    entry = manifest[scene]
    m = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / entry["file"]))
    for k, v in SOLVER.items():
        setattr(m.opt, k, v)

    def ids(kind, names):
        return np.array([mujoco.mj_name2id(m, kind, n) for n in names], np.int32)

    arm_act = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, entry["arm_actuators"])
    arm_jnt = ids(mujoco.mjtObj.mjOBJ_JOINT, entry["arm_joints"])
    grip_act = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, entry["gripper_actuators"])
    return m, arm_act, m.jnt_dofadr[arm_jnt].astype(np.int32), m.jnt_qposadr[arm_jnt].astype(np.int32), grip_act


def _hold_setup(m, arm_act, grip_act):
    """(keyframe data after a forward, gripper servo targets, arm ctrl low, high): the hold."""
    import mujoco

    d0 = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d0, 0)
    mujoco.mj_forward(m, d0)
    lo, hi = m.actuator_ctrlrange[arm_act].T.astype(np.float32)
    return d0, d0.actuator_length[grip_act].astype(np.float32), lo, hi


def _initial_worlds(d0, arm_qpos, batch: int, seed: int, grip_act=None, grip=None):
    """float32 (qpos, ctrl) of `batch` worlds: the keyframe with 1e-3 rad of noise on the arm
    joints, the keyframe's ctrl with the gripper servos at `grip`."""
    rng = np.random.default_rng(seed)
    qpos = np.tile(d0.qpos, (batch, 1)).astype(np.float32)
    qpos[:, arm_qpos] += 1e-3 * rng.standard_normal((batch, len(arm_qpos))).astype(np.float32)
    ctrl = np.tile(d0.ctrl, (batch, 1)).astype(np.float32)
    if grip_act is not None:
        ctrl[:, grip_act] = grip
    return qpos, ctrl


def _c_reference_qpos(m, qpos, ctrl, arm_act, arm_dof, lo, hi) -> np.ndarray:
    """qpos after CHECK_STEPS hold steps of C MuJoCo (float64) from one world's state."""
    import mujoco

    dc = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, dc, 0)
    dc.qpos[:], dc.ctrl[:] = qpos, ctrl
    mujoco.mj_forward(m, dc)
    for _ in range(CHECK_STEPS):
        dc.ctrl[arm_act] = np.clip(dc.qfrc_bias[arm_dof], lo, hi)
        mujoco.mj_step(m, dc)
    return dc.qpos


def _median_s(run, repeats: int) -> float:
    """Median wall seconds of `run()` (which waits for its own work) over `repeats` calls."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def bench_scene(scene: str, batches: list[int], steps: int, repeats: int, device: str,
                seed: int) -> dict:
    import warp as wp

    import mujoco_warp as mjw

    m, arm_act, arm_dof, arm_qpos, grip_act = load(scene)
    d0, grip, lo, hi = _hold_setup(m, arm_act, grip_act)
    res = {"scene": scene, "nq": int(m.nq), "nv": int(m.nv), "ngeom": int(m.ngeom),
           "npair": int(m.npair), "rows": []}

    @wp.kernel
    def hold(qfrc_bias: wp.array2d(dtype=float), ctrl: wp.array2d(dtype=float),
             act: wp.array(dtype=int), dof: wp.array(dtype=int), lo: wp.array(dtype=float),
             hi: wp.array(dtype=float)):
        w, i = wp.tid()
        ctrl[w, act[i]] = wp.clamp(qfrc_bias[w, dof[i]], lo[i], hi[i])

    with wp.ScopedDevice(device):
        t = time.perf_counter()
        mw = mjw.put_model(m)
        res["put_model_s"] = time.perf_counter() - t
        act, dof = wp.array(arm_act, dtype=int), wp.array(arm_dof, dtype=int)
        lo_w, hi_w = wp.array(lo, dtype=float), wp.array(hi, dtype=float)
        for b in batches:
            dw = mjw.put_data(m, d0, nworld=b)
            qpos, ctrl = _initial_worlds(d0, arm_qpos, b, seed, grip_act, grip)
            wp.copy(dw.qpos, wp.array(qpos, dtype=float))
            wp.copy(dw.ctrl, wp.array(ctrl, dtype=float))

            def one_step():
                wp.launch(hold, dim=(b, len(arm_act)), inputs=[dw.qfrc_bias, dw.ctrl, act, dof, lo_w, hi_w])
                mjw.step(mw, dw)

            t = time.perf_counter()
            mjw.forward(mw, dw)
            one_step()
            wp.synchronize()
            first = time.perf_counter() - t
            for _ in range(CHECK_STEPS - 1):
                one_step()
            # The same steps in C MuJoCo (float64) from world 0's initial state: the same physics?
            ref = _c_reference_qpos(m, qpos[0], ctrl[0], arm_act, arm_dof, lo, hi)
            row = {"batch": b, "first_step_s": first,
                   "check_qpos_max_abs_diff": float(np.abs(dw.qpos.numpy()[0] - ref).max())}
            if wp.get_device().is_cuda:
                t = time.perf_counter()
                with wp.ScopedCapture() as cap:
                    for _ in range(steps):
                        one_step()
                row["capture_s"] = time.perf_counter() - t

                def launch():
                    wp.capture_launch(cap.graph)
            else:
                def launch():
                    for _ in range(steps):
                        one_step()
            launch()
            wp.synchronize()
            dt = _median_s(lambda: (launch(), wp.synchronize()), repeats)
            q = dw.qpos.numpy()
            row.update({"s_per_launch": dt, "steps": steps, "physics_steps_per_s": b * steps / dt,
                        "nacon_max": int(dw.nacon.numpy().max()) if hasattr(dw, "nacon") else None,
                        "nan_worlds": int(np.isnan(q).any(axis=1).sum())})
            res["rows"].append(row)
            print(json.dumps({"scene": scene, **row}), flush=True)
            del dw
    return res


def bench_scene_jax(scene: str, batches: list[int], steps: int, repeats: int, seed: int,
                    contacts_per_world: int, njmax: int) -> dict:
    """The same workload through JAX: MJX's Warp implementation (`mjx.put_model(impl="warp")`,
    its vendored mujoco_warp behind an XLA FFI call) in a jitted lax.scan of vmapped
    hold + mjx.step, as the envs would run it, from a vmapped mjx.forward of the initial state.
    Compile = the first call's wall time (XLA and Warp's kernels)."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    m, arm_act, arm_dof, arm_qpos, grip_act = load(scene)
    d0, grip, lo_np, hi_np = _hold_setup(m, arm_act, grip_act)
    lo, hi = jnp.asarray(lo_np), jnp.asarray(hi_np)
    mx = _put_model_jax(m)
    res = {"scene": scene, "api": "jax", "contacts_per_world": contacts_per_world, "njmax": njmax,
           "rows": []}

    def body(d, _):
        tau = jnp.clip(d.qfrc_bias[arm_dof], lo, hi)
        return mjx.step(mx, d.replace(ctrl=d.ctrl.at[arm_act].set(tau))), None

    for b in batches:
        dw = mjx.make_data(m, impl="warp", naconmax=b * contacts_per_world, njmax=njmax)
        qpos, ctrl = _initial_worlds(d0, arm_qpos, b, seed, grip_act, grip)
        # A forward first, as the native path's (and C MuJoCo's), so the first hold torque is
        # the state's (session 23's H200 run, before this: 1-4e-4 rad off C after 10 steps).
        db = jax.jit(jax.vmap(lambda q, c: mjx.forward(mx, dw.replace(qpos=q, ctrl=c))))(
            jnp.asarray(qpos), jnp.asarray(ctrl))
        run = jax.jit(jax.vmap(lambda d: jax.lax.scan(body, d, None, length=steps)[0]))
        check = jax.jit(jax.vmap(lambda d: jax.lax.scan(body, d, None, length=CHECK_STEPS)[0]))
        t = time.perf_counter()
        first = jax.block_until_ready(check(db))
        row = {"batch": b, "first_step_s": time.perf_counter() - t}
        ref = _c_reference_qpos(m, qpos[0], ctrl[0], arm_act, arm_dof, lo_np, hi_np)
        row["check_qpos_max_abs_diff"] = float(np.abs(np.asarray(first.qpos[0]) - ref).max())
        t = time.perf_counter()
        state = [jax.block_until_ready(run(first))]
        row["compile_s"] = time.perf_counter() - t

        def again():
            state[0] = jax.block_until_ready(run(state[0]))
        dt = _median_s(again, repeats)
        x = state[0]
        q = np.asarray(x.qpos)
        row.update({"s_per_launch": dt, "steps": steps, "physics_steps_per_s": b * steps / dt,
                    "nacon_max": None, "nan_worlds": int(np.isnan(q).any(axis=1).sum())})
        res["rows"].append(row)
        print(json.dumps({"scene": scene, "api": "jax", **row}), flush=True)
        del db, x, first
    return res


def bench_groups_jax(scenes: list[str], batch: int, control_steps: int, substeps: int,
                     repeats: int, seed: int, contacts_per_world: int, njmax: int) -> dict:
    """The multi-env's pure-physics bound under MJX's Warp implementation: every scene as one
    group of `batch` worlds, `control_steps` control steps of `substeps` mjx.step each under a
    uniform random ctrl over each actuator's range, drawn per world and control step (the
    workload of bench_env.py --physics-only, the `physref` stage, but from the keyframe with
    1e-3 rad of joint noise rather than the envs' resets). The groups' programs are compiled and
    run once, then dispatched back to back `repeats` times (as the trainer runs its groups):
    env steps/s = groups x batch x control_steps / seconds per round."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    progs, per_group = [], []
    for i, scene in enumerate(scenes):
        m, arm_act, _, arm_qpos, grip_act = load(scene)
        d0 = _hold_setup(m, arm_act, grip_act)[0]  # the keyframe (its ctrl is drawn below)
        mx = _put_model_jax(m)
        dw = mjx.make_data(m, impl="warp", naconmax=batch * contacts_per_world, njmax=njmax)
        lo, hi = (jnp.asarray(x, jnp.float32) for x in m.actuator_ctrlrange.T)
        qpos, _ = _initial_worlds(d0, arm_qpos, batch, seed + i)
        db = jax.jit(jax.vmap(lambda q, dw=dw, mx=mx: mjx.forward(mx, dw.replace(qpos=q))))(
            jnp.asarray(qpos))

        def rollout(d, key, mx=mx, lo=lo, hi=hi, nu=m.nu):
            def body(d, k):
                d = d.replace(ctrl=jax.random.uniform(k, (nu,), minval=lo, maxval=hi))
                return jax.lax.fori_loop(0, substeps, lambda _, d: mjx.step(mx, d), d), None
            return jax.lax.scan(body, d, jax.random.split(key, control_steps))[0]

        run = jax.jit(jax.vmap(rollout))
        keys = jax.random.split(jax.random.PRNGKey(seed + i), batch)
        t = time.perf_counter()
        db = jax.block_until_ready(run(db, keys))
        first = time.perf_counter() - t
        t = time.perf_counter()
        db = jax.block_until_ready(run(db, keys))
        alone = time.perf_counter() - t
        progs.append([run, db, keys])
        per_group.append({"scene": scene, "first_call_s": first, "alone_s": alone,
                          "alone_env_steps_per_s": batch * control_steps / alone,
                          "nan_worlds": int(np.isnan(np.asarray(db.qpos)).any(axis=1).sum())})
        print(json.dumps({"group": scene, **per_group[-1]}), flush=True)
    def one_round():
        for p in progs:  # dispatched back to back, waited for once
            p[1] = p[0](p[1], p[2])
        jax.block_until_ready([p[1] for p in progs])
    dt = _median_s(one_round, repeats)
    res = {"api": "jax", "groups": scenes, "batch_per_group": batch, "control_steps": control_steps,
           "substeps": substeps, "s_per_round": dt,
           "env_steps_per_s": len(scenes) * batch * control_steps / dt,
           "physics_steps_per_s": len(scenes) * batch * control_steps * substeps / dt,
           "nan_worlds": sum(int(np.isnan(np.asarray(p[1].qpos)).any(axis=1).sum()) for p in progs),
           "per_group": per_group}
    print(json.dumps({k: v for k, v in res.items() if k != "per_group"}), flush=True)
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["Sawyer_Lift", "IIWA_Door", "Jaco_Wipe"])
    p.add_argument("--batches", nargs="*", type=int, default=[1024, 4096, 16384],
                   help="per-scene batch sizes (none: skip the per-scene runs)")
    p.add_argument("--groups-batch", type=int, default=0,
                   help="also run the scenes as the multi-env's groups of this many worlds each, "
                        "back to back under random ctrl, through JAX (bench_groups_jax; e.g. 683)")
    p.add_argument("--groups-steps", type=int, default=20, help="control steps per group round")
    p.add_argument("--substeps", type=int, default=25, help="physics steps per control step (groups)")
    p.add_argument("--steps", type=int, default=25, help="steps per captured graph")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--device", default=None, help="warp device (default: cuda:0 where present, else cpu)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--apis", nargs="+", default=["native", "jax"], choices=["native", "jax"],
                   help="native: mujoco_warp with a captured CUDA graph; jax: MJX's impl='warp' "
                        "under jax.jit/vmap")
    p.add_argument("--contacts-per-world", type=int, default=32,
                   help="jax api: naconmax = worlds x this (the envs' contact cap is 32)")
    p.add_argument("--njmax", type=int, default=256, help="jax api: constraint rows per world")
    # = manimorph_jax.config.WARP_GRAPH_MODES, written out: this script imports no JAX.
    p.add_argument("--graph-mode", default=None,
                   choices=["NONE", "JAX", "WARP", "WARP_STAGED", "WARP_STAGED_EX"],
                   help="jax api: the CUDA graph mode of MJX's Warp calls (default: MJX's, WARP on "
                        "a GPU; the envs use warp_physics.GRAPH_MODE, WARP)")
    p.add_argument("--out", default="benchmarks/results/warp")
    args = p.parse_args(argv)
    global GRAPH_MODE
    GRAPH_MODE = args.graph_mode
    for s in args.scenes:
        load(s)  # a bad name fails here, before Warp starts
    import mujoco
    import warp as wp

    wp.init()
    device = args.device or ("cuda:0" if wp.get_cuda_device_count() else "cpu")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"command": " ".join([pathlib.Path(sys.argv[0]).name] + (argv if argv is not None else sys.argv[1:])),
            "device": device, "device_name": str(wp.get_device(device).name), "warp": wp.__version__,
            "mujoco": mujoco.__version__, "python": platform.python_version(), "solver": SOLVER,
            "graph_mode": args.graph_mode}
    try:
        import mujoco_warp
        meta["mujoco_warp"] = getattr(mujoco_warp, "__version__", "?")
    except ImportError as e:
        if "native" in args.apis:  # the jax api runs MJX's vendored copy
            raise SystemExit(f"bench_warp: {e} (the native api needs it; --apis jax does not)")
        meta["mujoco_warp"] = None
    results = {"meta": meta, "scenes": []}
    for s in args.scenes if args.batches else []:  # both apis per scene: a run cut short keeps the pair
        for api in args.apis:
            try:
                results["scenes"].append(
                    {"api": "native", **bench_scene(s, args.batches, args.steps, args.repeats, device, args.seed)}
                    if api == "native" else
                    bench_scene_jax(s, args.batches, args.steps, args.repeats, args.seed,
                                    args.contacts_per_world, args.njmax))
            except Exception as e:  # a scene Warp cannot run is reported, the rest still run
                results["scenes"].append({"scene": s, "api": api, "error": f"{type(e).__name__}: {e}"})
                print(f"{s} ({api}): {type(e).__name__}: {e}", flush=True)
            (out / "warp.json").write_text(json.dumps(results, indent=2) + "\n")
    if args.groups_batch:
        try:
            results["groups"] = bench_groups_jax(args.scenes, args.groups_batch, args.groups_steps,
                                                 args.substeps, args.repeats, args.seed,
                                                 args.contacts_per_world, args.njmax)
        except Exception as e:
            results["groups"] = {"error": f"{type(e).__name__}: {e}"}
            print(f"groups: {type(e).__name__}: {e}", flush=True)
        (out / "warp.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"{'scene':<14} {'api':<7} {'batch':>6} {'phys steps/s':>13} {'first step s':>13} {'nacon max':>10} "
          f"{'NaN worlds':>10} {'qpos vs C':>10}")
    for r in results["scenes"]:
        for row in r.get("rows", []):
            print(f"{r['scene']:<14} {r['api']:<7} {row['batch']:>6} {row['physics_steps_per_s']:>13,.0f} "
                  f"{row['first_step_s']:>13.1f} {str(row['nacon_max']):>10} {row['nan_worlds']:>10} "
                  f"{row['check_qpos_max_abs_diff']:>10.1e}")
    g = results.get("groups")
    if g and "error" not in g:
        print(f"{len(g['groups'])} groups x {g['batch_per_group']} worlds back to back (MJX impl=warp, "
              f"random ctrl): {g['env_steps_per_s']:,.0f} env steps/s, {g['physics_steps_per_s']:,.0f} "
              f"physics steps/s, {g['nan_worlds']} NaN worlds")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
