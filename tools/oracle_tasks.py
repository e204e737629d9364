"""robosuite oracle for the Lift, Door and Wipe task functions (runs in .venv-robosuite only).

Two modes:

* ``generate`` (default): for every task and robot, drive robosuite's own environment with a
  scripted, noisy policy (approach the cube / handle / dirt, grasp, lift, press), take snapshots of
  the state, perturb some of them (random door angles, teleported and in-hand cubes, random
  wiped-marker sets, random force readings, for half of the Wipe states a copy of the dirt path
  jittered by up to 3 cm in height), then set each snapshot back into robosuite, call ``sim.forward()``,
  ``env.reward()``, ``env._check_success()`` (and for Wipe ``env._check_terminated()``) and record
  the state, robosuite's raw reward inputs and its outputs in ``tests/reference/tasks_<task>.npz``.
* ``evaluate --states IN_DIR --out OUT_DIR``: re-evaluate the states of IN_DIR/tasks_<task>.npz
  in robosuite and write OUT_DIR/tasks_<task>.npz (used by the live test, so the oracle path
  itself runs in CI).

Usage:
    .venv-robosuite/bin/python tools/oracle_tasks.py [--tasks lift door wipe] [--robots ...]
        [--states-per-robot 250] [--out tests/reference]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _robosuite_env  # noqa: E402

ROBOTS = ("Jaco", "IIWA", "Kinova3", "Sawyer")
TASKS = {"lift": "Lift", "door": "Door", "wipe": "Wipe"}


def make_env(task: str, robot: str, seed: int | None = None):
    """robosuite env as the paper's authors configured it (shaped reward, horizon 500, 20 Hz)."""
    # hard_reset=False keeps one compiled model per env: the Lift cube size stays fixed.
    return _robosuite_env.make_env(TASKS[task], robot, seed=seed, hard_reset=False)


def joint_table(env):
    """Names and addresses of every joint of robosuite's model (to map states by name)."""
    m = env.sim.model._model
    import mujoco

    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    return {
        "jnt_names": np.array(names),
        "jnt_type": np.array(m.jnt_type, np.int32),
        "jnt_qposadr": np.array(m.jnt_qposadr, np.int32),
        "jnt_dofadr": np.array(m.jnt_dofadr, np.int32),
    }


def grip_site_pos(env):
    return np.array(env.sim.data.site_xpos[env.robots[0].eef_site_id["right"]])


def osc_action(env, target, grip, rng, noise=0.15):
    """OSC delta toward target (robosuite scales [-1, 1] to 5 cm per step) plus gripper command."""
    p = grip_site_pos(env)
    dp = np.clip((target - p) / 0.05, -1.0, 1.0) + rng.normal(0.0, noise, 3)
    dr = rng.normal(0.0, 0.05, 3)
    act = np.concatenate([np.clip(dp, -1, 1), dr])
    if env.action_dim > 6:
        act = np.concatenate([act, np.full(env.action_dim - 6, grip)])
    return act


def set_state(env, qpos, qvel):
    env.sim.data.qpos[:] = qpos
    env.sim.data.qvel[:] = qvel
    env.sim.forward()


# --------------------------------------------------------------------------------------- Lift
def lift_rollouts(env, n_states, rng):
    """Snapshots (qpos, qvel) from scripted grasp-and-lift episodes, some perturbed."""
    cube_bid = env.cube_body_id
    cube_qadr = env.sim.model.get_joint_qpos_addr(env.cube.joints[0])[0]
    out_q, out_v = [], []
    while len(out_q) < n_states:
        env.reset()
        phase, close_t = 0, 0
        for t in range(120):
            c = np.array(env.sim.data.body_xpos[cube_bid])
            p = grip_site_pos(env)
            if phase == 0:  # above the cube (phases also advance on a timeout)
                target, grip = c + np.array([0, 0, 0.05]), -1.0
                if (np.linalg.norm((p - target)[:2]) < 0.012 and abs(p[2] - target[2]) < 0.02) or t > 15:
                    phase, t1 = 1, t
            elif phase == 1:
                target, grip = c + np.array([0, 0, -0.005]), -1.0
                if np.linalg.norm(p - target) < 0.012 or t - t1 > 10:
                    phase = 2
            elif phase == 2:
                target, grip = p, 1.0
                close_t += 1
                if close_t > 15:
                    phase = 3
            else:
                target, grip = c + np.array([0, 0, 0.15]), 1.0
            env.step(osc_action(env, target, grip, rng))
            if rng.uniform() < (0.5 if phase < 3 else 0.25):
                q = np.array(env.sim.data.qpos)
                v = np.array(env.sim.data.qvel)
                u = rng.uniform()
                if u < 0.15:  # teleport the cube into the air (lifted or not)
                    q[cube_qadr + 2] = 0.8 + rng.uniform(0.0, 0.12)
                elif u < 0.5 and phase >= 2:  # cube between the (closing) finger pads
                    q[cube_qadr : cube_qadr + 3] = pad_midpoint(env) + rng.normal(0, 0.002, 3)
                elif u < 0.6:  # perturb the arm
                    idx = env.robots[0]._ref_joint_pos_indexes
                    q[idx] += rng.normal(0, 0.05, len(idx))
                out_q.append(q)
                out_v.append(v)
            if len(out_q) >= n_states:
                break
    return np.array(out_q), np.array(out_v)


def pad_midpoint(env):
    """Midpoint between the mean positions of the two finger-pad groups."""
    g = env.robots[0].gripper["right"]
    m, d = env.sim.model, env.sim.data
    sides = [np.mean([d.geom_xpos[m.geom_name2id(n)] for n in g.important_geoms[k]], axis=0)
             for k in ("left_fingerpad", "right_fingerpad")]
    return 0.5 * (sides[0] + sides[1])


def lift_eval(env, qpos, qvel):
    g = env.robots[0].gripper["right"]
    rec = {k: [] for k in ("reward", "success", "grasp", "dist", "cube_z", "grip_pos", "ncon")}
    for q, v in zip(qpos, qvel):
        set_state(env, q, v)
        rec["reward"].append(env.reward())
        rec["success"].append(env._check_success())
        rec["grasp"].append(env._check_grasp(gripper=g, object_geoms=env.cube))
        rec["dist"].append(
            env._gripper_to_target(gripper=g, target=env.cube.root_body, target_type="body", return_distance=True)
        )
        rec["cube_z"].append(env.sim.data.body_xpos[env.cube_body_id][2])
        rec["grip_pos"].append(grip_site_pos(env))
        rec["ncon"].append(env.sim.data.ncon)
    return {k: np.array(x) for k, x in rec.items()}


def lift_static(env):
    gid = env.sim.model.geom_name2id(env.cube.contact_geoms[0])
    return {"cube_size": np.array(env.sim.model.geom_size[gid]), "table_top_z": np.array(0.8)}


# --------------------------------------------------------------------------------------- Door
def door_rollouts(env, n_states, rng):
    out_q, out_v, out_pos, out_quat = [], [], [], []
    bid = env.sim.model.body_name2id(env.door.root_body)
    while len(out_q) < n_states:
        env.reset()
        offset = rng.normal(0, 0.03, 3)
        for t in range(80):
            target = np.array(env._handle_xpos) + offset
            env.step(osc_action(env, target, rng.choice([-1.0, 1.0]), rng))
            if rng.uniform() < 0.5:
                q = np.array(env.sim.data.qpos)
                v = np.array(env.sim.data.qvel)
                if rng.uniform() < 0.6:  # unlatched / opened doors
                    q[env.hinge_qpos_addr] = rng.uniform(0.0, 0.4)
                    q[env.handle_qpos_addr] = rng.uniform(-1.57, 1.57)
                out_q.append(q)
                out_v.append(v)
                out_pos.append(np.array(env.sim.model.body_pos[bid]))
                out_quat.append(np.array(env.sim.model.body_quat[bid]))
            if len(out_q) >= n_states:
                break
    return np.array(out_q), np.array(out_v), np.array(out_pos), np.array(out_quat)


def door_eval(env, qpos, qvel, door_pos, door_quat):
    bid = env.sim.model.body_name2id(env.door.root_body)
    rec = {k: [] for k in ("reward", "success", "handle_dist", "hinge_qpos", "handle_qpos", "grip_pos", "handle_pos")}
    for q, v, p, qu in zip(qpos, qvel, door_pos, door_quat):
        env.sim.model.body_pos[bid] = p
        env.sim.model.body_quat[bid] = qu
        set_state(env, q, v)
        rec["reward"].append(env.reward())
        rec["success"].append(env._check_success())
        rec["handle_dist"].append(env._gripper_to_handle)
        rec["hinge_qpos"].append(env.sim.data.qpos[env.hinge_qpos_addr])
        rec["handle_qpos"].append(env.sim.data.qpos[env.handle_qpos_addr])
        rec["grip_pos"].append(grip_site_pos(env))
        rec["handle_pos"].append(np.array(env._handle_xpos))
    return {k: np.array(x) for k, x in rec.items()}


# --------------------------------------------------------------------------------------- Wipe
def marker_positions(env):
    m, d = env.sim.model, env.sim.data
    return np.array([d.body_xpos[m.body_name2id(mk.root_body)] for mk in env.model.mujoco_arena.markers])


def set_markers(env, world_pos):
    """Place the marker bodies (children of the table body) at world positions."""
    m, d = env.sim.model, env.sim.data
    table_bid = m.body_name2id("table")
    for mk, wp in zip(env.model.mujoco_arena.markers, world_pos):
        bid = m.body_name2id(mk.root_body)
        m.body_pos[bid] = wp - d.body_xpos[table_bid]


def wipe_rollouts(env, n_states, rng):
    """Scripted wiping along the dirt path, with random wiped sets and force-buffer values."""
    snaps = []
    layouts = []
    while len(snaps) < n_states:
        env.reset()
        markers = marker_positions(env)
        layouts.append(markers)
        # a lifted/jittered copy of the path probes the 0..2 cm height window of the wipe check
        jitter = np.stack([rng.normal(0, 0.003, 100), rng.normal(0, 0.003, 100), rng.uniform(-0.01, 0.03, 100)], 1)
        layouts.append(markers + jitter)
        lay0 = len(layouts) - 2
        k = 0
        for t in range(120):
            p = grip_site_pos(env)
            tgt = markers[min(k, 99)].copy()
            tgt[2] = 0.9 + rng.uniform(-0.03, 0.02) if t > 15 else 1.0
            if np.linalg.norm((p - tgt)[:2]) < 0.02:
                k += rng.integers(1, 4)
            env.step(osc_action(env, tgt, 0.0, rng, noise=0.3))
            if rng.uniform() < 0.5:
                u = rng.uniform()
                if u < 0.1:
                    frac = 1.0
                elif u < 0.3:
                    frac = 0.0
                else:
                    frac = rng.uniform(0.0, 1.0)
                wiped = rng.uniform(size=100) < frac
                if u < 0.02:  # one marker short of done: may finish on this very step
                    wiped[:] = True
                    wiped[rng.integers(100)] = False
                fu = rng.uniform()
                scale = 0.2 if fu < 0.4 else (rng.uniform(0.5, 60) if fu < 0.85 else rng.uniform(60, 120))
                f_last = rng.normal(size=3)
                f_last = f_last / np.linalg.norm(f_last) * scale
                bias = np.zeros(3) if rng.uniform() < 0.3 else rng.normal(0, 0.3, 3)
                snaps.append(
                    dict(
                        qpos=np.array(env.sim.data.qpos),
                        qvel=np.array(env.sim.data.qvel),
                        layout=lay0 + int(rng.uniform() < 0.5),
                        wiped=wiped,
                        force_last=f_last,
                        force_bias=bias,
                    )
                )
            if len(snaps) >= n_states:
                break
    return snaps, np.array(layouts)


def wipe_eval(env, qpos, qvel, layouts, layout_idx, wiped_before, force_last, force_bias):
    markers = env.model.mujoco_arena.markers
    r0 = env.robots[0]
    rec = {
        k: []
        for k in (
            "reward",
            "success",
            "terminated",
            "wiped_after",
            "arm_contact",
            "qlimit",
            "ncon",
            "ee_force",
            "grip_pos",
            "corners",
            "gripper_contact",
        )
    }
    cur_layout = -1
    corner_ids = [env.sim.model.geom_name2id(c) for c in r0.gripper["right"].important_geoms["corners"]]
    for q, v, li, wb, fl, fb in zip(qpos, qvel, layout_idx, wiped_before, force_last, force_bias):
        if li != cur_layout:
            set_markers(env, layouts[li])
            cur_layout = li
        set_state(env, q, v)
        env.wiped_markers = [mk for mk, w in zip(markers, wb) if w]
        r0.recent_ee_forcetorques["right"].push(np.concatenate([fl, np.zeros(3)]))
        env.ee_force_bias = {"right": np.array(fb)}
        rec["arm_contact"].append(env.check_contact(r0.robot_model))
        rec["qlimit"].append(r0.check_q_limits())
        rec["ncon"].append(env.sim.data.ncon)
        rec["ee_force"].append(np.array(r0.ee_force["right"]))
        rec["gripper_contact"].append(env._has_gripper_contact)
        rec["grip_pos"].append(grip_site_pos(env))
        rec["corners"].append(np.array([env.sim.data.geom_xpos[i] for i in corner_ids]))
        rec["reward"].append(env.reward())
        rec["wiped_after"].append(np.array([mk in env.wiped_markers for mk in markers]))
        rec["success"].append(env._check_success())
        rec["terminated"].append(env._check_terminated())
    return {k: np.array(x) for k, x in rec.items()}


# --------------------------------------------------------------------------------------- driver
def _silence():
    import logging

    logging.getLogger("robosuite_logs").setLevel(logging.ERROR)
    for name in list(logging.root.manager.loggerDict):
        if "robosuite" in name:
            logging.getLogger(name).setLevel(logging.ERROR)


def generate_task(task: str, robots, n_per_robot: int, seed: int) -> dict:
    out = {"robots": np.array(robots)}
    for ri, robot in enumerate(robots):
        task_seed = seed + 1000 * ri + 100 * list(TASKS).index(task)
        rng = np.random.default_rng(task_seed)
        env = make_env(task, robot, seed=task_seed)
        _silence()
        env.reset()
        pre = f"{robot}/"
        for k, x in joint_table(env).items():
            out[pre + k] = x
        if task == "lift":
            q, v = lift_rollouts(env, n_per_robot, rng)
            rec = lift_eval(env, q, v)
            out.update({pre + k: x for k, x in lift_static(env).items()})
        elif task == "door":
            q, v, dp, dq = door_rollouts(env, n_per_robot, rng)
            rec = door_eval(env, q, v, dp, dq)
            out[pre + "door_pos"] = dp.astype(np.float32)
            out[pre + "door_quat"] = dq.astype(np.float32)
        else:
            snaps, layouts = wipe_rollouts(env, n_per_robot, rng)
            q = np.array([s["qpos"] for s in snaps])
            v = np.array([s["qvel"] for s in snaps])
            li = np.array([s["layout"] for s in snaps], np.int32)
            wb = np.array([s["wiped"] for s in snaps])
            fl = np.array([s["force_last"] for s in snaps])
            fb = np.array([s["force_bias"] for s in snaps])
            rec = wipe_eval(env, q, v, layouts, li, wb, fl, fb)
            out[pre + "layouts"] = layouts.astype(np.float32)
            out[pre + "layout_idx"] = li
            out[pre + "wiped_before"] = np.packbits(wb, axis=1)
            rec["wiped_after"] = np.packbits(rec["wiped_after"], axis=1)
            out[pre + "force_last"] = fl.astype(np.float32)
            out[pre + "force_bias"] = fb.astype(np.float32)
        out[pre + "qpos"] = q
        out[pre + "qvel"] = v.astype(np.float32)
        for k, x in rec.items():
            if x.dtype == np.float64 and k not in ("reward",):
                x = x.astype(np.float32)
            out[pre + k] = x
        env.close()
    return out


def evaluate(task: str, states: dict) -> dict:
    """Re-evaluate the states of a reference-format file (only the keys needed as inputs)."""
    robots = [str(r) for r in states["robots"]]
    out = {"robots": np.array(robots)}
    for robot in robots:
        pre = f"{robot}/"
        env = make_env(task, robot)
        _silence()
        env.reset()
        q, v = states[pre + "qpos"], states[pre + "qvel"]
        if task == "lift":
            gid = env.sim.model.geom_name2id(env.cube.contact_geoms[0])
            env.sim.model.geom_size[gid] = states[pre + "cube_size"]  # the reference env's cube
            rec = lift_eval(env, q, v)
        elif task == "door":
            rec = door_eval(env, q, v, states[pre + "door_pos"], states[pre + "door_quat"])
        else:
            wb = np.unpackbits(states[pre + "wiped_before"], axis=1)[:, :100].astype(bool)
            rec = wipe_eval(
                env, q, v, states[pre + "layouts"], states[pre + "layout_idx"], wb,
                states[pre + "force_last"], states[pre + "force_bias"],
            )
        out.update({pre + k: x for k, x in rec.items()})
        env.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", nargs="?", default="generate", choices=("generate", "evaluate"))
    ap.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    ap.add_argument("--states-per-robot", type=int, default=250)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="tests/reference", help="output dir")
    ap.add_argument("--states", help="evaluate: dir with tasks_<task>.npz in the reference format")
    args = ap.parse_args(argv)

    os.makedirs(args.out, exist_ok=True)
    if args.mode == "evaluate":
        if not args.states:
            ap.error("evaluate needs --states DIR")
        for task in args.tasks:
            states = dict(np.load(os.path.join(args.states, f"tasks_{task}.npz"), allow_pickle=False))
            np.savez_compressed(os.path.join(args.out, f"tasks_{task}.npz"), **evaluate(task, states))
        return 0

    for task in args.tasks:
        t0 = time.time()
        out = generate_task(task, args.robots, args.states_per_robot, args.seed)
        path = os.path.join(args.out, f"tasks_{task}.npz")
        np.savez_compressed(path, **out)
        n = sum(len(out[f"{r}/reward"]) for r in args.robots)
        succ = np.mean(np.concatenate([out[f"{r}/success"] for r in args.robots]))
        print(f"{task}: {n} states, success rate {succ:.2f}, {os.path.getsize(path) / 1e3:.0f} kB, "
              f"{time.time() - t0:.0f} s -> {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
