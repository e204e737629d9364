"""robosuite oracle for the exported scenes: forward kinematics and model parameters.

Runs in .venv-robosuite. For each robot x task it builds robosuite's own environment (the same
construction as tools/export_assets.py), sets random arm configurations in robosuite's MjSim,
and records the grip-site and eef-body poses plus the dynamics parameters of every robot and
gripper joint, body and actuator. tests/test_scenes.py compares the exported scenes (loaded in
the training venv's MuJoCo) against these files.

Usage:
  python tools/oracle_fk.py [--robots ...] [--tasks ...] [--n 50] [--seed 0] --out tests/reference
writes <out>/fk_<Robot>_<Task>.npz.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_assets  # noqa: E402  (same env construction as the exporter)


def _names(m, objtype, n):
    import mujoco

    return [mujoco.mj_id2name(m, objtype, i) or "" for i in range(n)]


def oracle(robot: str, task: str, n: int, seed: int) -> dict[str, np.ndarray]:
    """Returns the oracle arrays for one robosuite scene."""
    import mujoco

    env, _ = export_assets.make_env(robot, task, None)
    sim = env.sim
    m = sim.model._model
    d = sim.data._data
    robot0 = env.robots[0]
    gripper = robot0.gripper["right"]
    arm = list(robot0.robot_joints)
    site = robot0.composite_controller.part_controllers["right"].ref_name
    eef_body = robot0.robot_model.eef_name["right"]
    jids = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in arm])
    qadr = m.jnt_qposadr[jids]
    rng = np.random.default_rng(seed)
    lo, hi = m.jnt_range[jids, 0], m.jnt_range[jids, 1]
    unlimited = ~m.jnt_limited[jids].astype(bool)
    lo = np.where(unlimited, -np.pi, lo)
    hi = np.where(unlimited, np.pi, hi)
    qs = rng.uniform(lo, hi, size=(n, len(arm)))
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site)
    bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, eef_body)
    site_pos, site_mat, body_pos, body_quat = [], [], [], []
    for q in qs:
        d.qpos[qadr] = q
        mujoco.mj_forward(m, d)
        site_pos.append(d.site_xpos[sid].copy())
        site_mat.append(d.site_xmat[sid].copy())
        body_pos.append(d.xpos[bid].copy())
        body_quat.append(d.xquat[bid].copy())
    prefixes = (robot0.robot_model.naming_prefix, gripper.naming_prefix)
    bnames = [b for b in _names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody) if b.startswith(prefixes)]
    bi = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in bnames])
    jnames = [j for j in _names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt) if j.startswith(prefixes)]
    ji = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in jnames])
    di = m.jnt_dofadr[ji]
    anames = [a for a in _names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu) if a.startswith(prefixes)]
    ai = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in anames])
    out = {
        "arm_joints": np.array(arm), "eef_site": np.array(site), "eef_body": np.array(eef_body),
        "q": qs, "site_xpos": np.array(site_pos), "site_xmat": np.array(site_mat),
        "body_xpos": np.array(body_pos), "body_xquat": np.array(body_quat),
        "body_names": np.array(bnames), "body_mass": m.body_mass[bi],
        "body_inertia": m.body_inertia[bi], "body_ipos": m.body_ipos[bi],
        "body_iquat": m.body_iquat[bi], "body_pos": m.body_pos[bi], "body_quat": m.body_quat[bi],
        "joint_names": np.array(jnames), "jnt_range": m.jnt_range[ji],
        "jnt_limited": m.jnt_limited[ji], "dof_damping": m.dof_damping[di],
        "dof_armature": m.dof_armature[di], "dof_frictionloss": m.dof_frictionloss[di],
        "jnt_stiffness": m.jnt_stiffness[ji], "jnt_axis": m.jnt_axis[ji],
        "actuator_names": np.array(anames), "actuator_gear": m.actuator_gear[ai],
        "actuator_ctrlrange": m.actuator_ctrlrange[ai], "actuator_gainprm": m.actuator_gainprm[ai],
        "actuator_biasprm": m.actuator_biasprm[ai], "actuator_forcerange": m.actuator_forcerange[ai],
        "timestep": np.array(m.opt.timestep),
    }
    env.close()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", nargs="+", default=list(export_assets.ROBOTS))
    p.add_argument("--tasks", nargs="+", default=list(export_assets.TASKS))
    p.add_argument("--n", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    for robot in a.robots:
        for task in a.tasks:
            arrays = oracle(robot, task, a.n, a.seed)
            path = os.path.join(a.out, f"fk_{robot}_{task}.npz")
            np.savez_compressed(path, **arrays)
            print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
