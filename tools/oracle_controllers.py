"""Controller oracle: robosuite's own OSC_POSE / JOINT_VELOCITY / gripper outputs on matched states.

Runs in the robosuite venv only (.venv-robosuite). For each robot it builds robosuite's Lift env
with the controller under test, puts random arm/gripper states into robosuite's own sim, lets
robosuite's own controller compute the torques, and writes everything the JAX side needs to
reproduce them to `<out>/controllers_<Robot>.npz`:

- `osc_*` / `jnt_*` random-state sets (N states): arm and gripper qpos/qvel, the action, the
  controller's own inputs (arm mass-matrix block, grip-site Jacobian, qfrc_bias, eef and origin
  poses, so the formulas can be checked apart from the exported scene), the
  gripper's `current_action` before the step, robosuite's raw controller torques (before the
  actuator clip: JOINT_VELOCITY is run with its clip lifted for this set), the clipped ctrl of
  every robot actuator, the gripper's new `current_action`, and the nullspace target q0.
- `seq_<control>_*`: a few control steps of robosuite's real env.step() from a reset, recorded
  at every physics substep (the state the controller saw and the ctrl it wrote): this checks
  goal-once-per-step, the PID state and the gripper ramp across substeps and steps.
- `traj_<control>_*`: a 1 s reaching action sequence (20 env steps) from a reset, with the
  grip-site position after every step, for the end-to-end trajectory comparison.

robosuite 1.5.2's JointVelocityController cannot be constructed: its __init__ assigns a boolean
to `torque_compensation`, a read-only property of the base Controller, and its run_controller
then adds that attribute to the torques. `_patch_joint_velocity` gives the class a settable
property that stores the flag and, when the flag is on, evaluates to the base class's
compensation term qfrc_bias[qvel_index] (truthy in run_controller's `if`). That is the behaviour
of robosuite <= 1.4 and the evident intent; run_controller itself is robosuite's, unchanged.

Usage (from the repo root):
  .venv-robosuite/bin/python tools/oracle_controllers.py --out tests/reference
  .venv-robosuite/bin/python tools/oracle_controllers.py --robots Sawyer --n 5 --seed 7 \
      --no-seq --out /tmp/live          # the tests' live oracle call
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time

import numpy as np

# tools/ is sys.path[0] when run as a script, not when loaded by path (examples/robosuite_adapter.py).
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import _robosuite_env  # noqa: E402

ROBOTS = ("Jaco", "IIWA", "Kinova3", "Sawyer")
CONTROLS = ("osc", "jnt")
SEQ_STEPS = 3
TRAJ_STEPS = 20


class _TruthyBias(np.ndarray):
    """qfrc_bias slice that is truthy as a whole (robosuite tests `if self.torque_compensation`).

    Arithmetic on it returns plain arrays, so robosuite's later truth tests (the saturation
    check `False if np.sum(...) == 0 else True`) see ordinary values.
    """

    def __bool__(self):
        return True

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        inputs = tuple(x.view(np.ndarray) if isinstance(x, _TruthyBias) else x for x in inputs)
        return getattr(ufunc, method)(*inputs, **kwargs)


def _patch_joint_velocity():
    from robosuite.controllers.parts.generic import joint_vel

    cls = joint_vel.JointVelocityController
    if getattr(cls, "_manimorph_patched", False):
        return

    def _get(self):
        if not self.__dict__.get("_use_torque_compensation", True):
            return False
        bias = np.array(self.sim.data.qfrc_bias[self.qvel_index])
        return bias.view(_TruthyBias)

    def _set(self, value):
        self.__dict__["_use_torque_compensation"] = bool(value)

    cls.torque_compensation = property(_get, _set)
    cls._manimorph_patched = True


def make_env(robot: str, control: str, seed: int):
    import robosuite
    from robosuite.controllers import load_part_controller_config

    cfg = robosuite.load_composite_controller_config(controller=None, robot=robot)
    if control == "jnt":
        _patch_joint_velocity()
        arm = dict(load_part_controller_config(default_controller="JOINT_VELOCITY"))
        arm["gripper"] = copy.deepcopy(cfg["body_parts"]["right"]["gripper"])
        cfg["body_parts"]["right"] = arm
    elif control != "osc":
        raise ValueError(f"unknown control {control!r}; valid: {CONTROLS}")
    env = _robosuite_env.make_env("Lift", robot, controller_configs=cfg, seed=seed)
    env.reset()
    return env


def _robot_indices(env):
    r = env.robots[0]
    m = env.sim.model._model
    c = r.part_controllers["right"]
    arm_j = [int(j) for j in c.joint_index]
    grip_j = [m.joint(n).id for n in r.gripper_joints["right"]]
    arm_a = [int(a) for a in r._ref_actuators_indexes_dict["right"]]
    grip_a = [int(a) for a in r._ref_joint_gripper_actuator_indexes["right"]]
    return r, m, c, arm_j, grip_j, arm_a, grip_a


def _names(m, kind, ids):
    get = m.joint if kind == "joint" else m.actuator
    return np.array([get(i).name for i in ids])


def _qadr(m, jids):
    return np.array([m.jnt_qposadr[j] for j in jids], int), np.array([m.jnt_dofadr[j] for j in jids], int)


def random_states(robot: str, control: str, n: int, seed: int) -> dict:
    """Random matched states and robosuite's controller outputs on them."""
    env = make_env(robot, control, seed)
    r, m, c, arm_j, grip_j, arm_a, grip_a = _robot_indices(env)
    d = env.sim.data._data
    gripper = r.gripper["right"]
    rng = np.random.default_rng(seed)
    aq, av = _qadr(m, arm_j)
    gq, gv = _qadr(m, grip_j)
    q0 = np.array(c.initial_joint, dtype=np.float64)
    lo, hi = m.jnt_range[arm_j, 0], m.jnt_range[arm_j, 1]
    limited = m.jnt_limited[arm_j].astype(bool)
    glo, ghi = m.jnt_range[grip_j, 0], m.jnt_range[grip_j, 1]
    out = {k: [] for k in ("arm_qpos", "arm_qvel", "grip_qpos", "grip_qvel", "action", "grip_prev",
                           "grip_next", "tau_raw", "ctrl", "eef_pos", "eef_mat", "mass", "jac",
                           "bias", "base_pos", "base_mat", "base_vel")}
    if control == "jnt":
        lim = (np.array(c.actuator_min), np.array(c.actuator_max))
    for _ in range(n):
        q = q0 + rng.uniform(-0.6, 0.6, size=len(arm_j))
        q = np.where(limited, np.clip(q, lo + 1e-3, hi - 1e-3), q)
        qd = rng.uniform(-0.6, 0.6, size=len(arm_j))
        gqp = rng.uniform(glo, ghi) if len(grip_j) else np.zeros(0)
        gqd = rng.uniform(-0.2, 0.2, size=len(grip_j))
        a_arm = rng.uniform(-1.2, 1.2, size=c.control_dim)
        if control == "jnt":
            a_arm = rng.uniform(-0.5, 0.5, size=c.control_dim)  # mostly unsaturated velocity errors
        a_grip = rng.choice([-1.0, -0.3, 0.0, 0.4, 1.0], size=gripper.dof)
        action = np.concatenate([a_arm, a_grip])
        # Jaco keeps one ramp value for its three fingers; the others one per finger actuator.
        prev = rng.uniform(-1.0, 1.0, size=1 if type(gripper).__name__.startswith("Jaco") else len(grip_a))
        d.qpos[aq], d.qvel[av] = q, qd
        d.qpos[gq], d.qvel[gv] = gqp, gqd
        gripper.current_action = prev.copy()
        if control == "jnt":  # a fresh PID each state, its torque clip lifted to see raw torques
            c.summed_err[:] = 0.0
            c.last_err[:] = 0.0
            c.derr_buf.clear()
            c.saturated = False
            c.actuator_min, c.actuator_max = -np.inf * np.ones(len(arm_j)), np.inf * np.ones(len(arm_j))
        env.sim.forward()
        # robosuite refreshes a controller's cached state only when `new_update` is set (by the
        # previous run_controller); right after reset it is not, so force the refresh here.
        c.new_update = True
        r.control(action, policy_step=True)
        if control == "jnt":
            c.actuator_min, c.actuator_max = lim
        out["arm_qpos"].append(q)
        out["arm_qvel"].append(qd)
        out["grip_qpos"].append(gqp)
        out["grip_qvel"].append(gqd)
        out["action"].append(action)
        out["grip_prev"].append(np.broadcast_to(prev, (len(grip_a),)))
        out["grip_next"].append(np.broadcast_to(np.asarray(gripper.current_action, np.float64), (len(grip_a),)))
        out["tau_raw"].append(np.asarray(c.torques, dtype=np.float64).copy())
        out["ctrl"].append(np.array(d.ctrl[arm_a + grip_a]))
        out["eef_pos"].append(np.array(c.ref_pos))
        out["eef_mat"].append(np.array(c.ref_ori_mat))
        out["mass"].append(np.array(c.mass_matrix))
        out["jac"].append(np.array(c.J_full))
        out["bias"].append(np.array(env.sim.data.qfrc_bias[c.qvel_index]))
        out["base_pos"].append(np.array(c.origin_pos))
        out["base_mat"].append(np.array(c.origin_ori))
        center = f"{c.naming_prefix}{c.part_name}_center"  # moves with joint 1 on some arms (IIWA)
        out["base_vel"].append(np.concatenate([env.sim.data.get_site_xvelp(center),
                                               env.sim.data.get_site_xvelr(center)]))
    res = {f"{control}_{k}": np.asarray(v, dtype=np.float64) for k, v in out.items()}
    res[f"{control}_q0"] = q0
    res[f"{control}_ctrl_arm_clipped"] = np.clip(res[f"{control}_tau_raw"], m.actuator_ctrlrange[arm_a, 0],
                                                 m.actuator_ctrlrange[arm_a, 1])
    res["arm_joint_names"] = _names(m, "joint", arm_j)
    res["grip_joint_names"] = _names(m, "joint", grip_j)
    res["arm_actuator_names"] = _names(m, "actuator", arm_a)
    res["grip_actuator_names"] = _names(m, "actuator", grip_a)
    res["gripper_type"] = np.array(type(gripper).__name__)
    res["eef_site"] = np.array(c.ref_name)
    env.close()
    return res


def _robot_joint_ids(m, r):
    return [m.joint(n).id for n in list(r.robot_joints) + list(r.gripper_joints["right"])]


def sequences(robot: str, control: str, seed: int) -> dict:
    """robosuite's real env.step(): per-substep states/ctrl for SEQ_STEPS, and a 1 s trajectory."""
    import mujoco

    res = {}
    env = make_env(robot, control, seed + 1)
    r, m, c, arm_j, grip_j, arm_a, grip_a = _robot_indices(env)
    d = env.sim.data._data
    jids = _robot_joint_ids(m, r)
    qa, va = _qadr(m, jids)
    rec = {"qpos": [], "qvel": [], "ctrl": []}
    orig = r.control

    def recording_control(action, policy_step=False):
        rec["qpos"].append(np.array(d.qpos[qa]))
        rec["qvel"].append(np.array(d.qvel[va]))
        orig(action, policy_step=policy_step)
        rec["ctrl"].append(np.array(d.ctrl[arm_a + grip_a]))

    r.control = recording_control
    rng = np.random.default_rng(seed + 2)
    q0 = np.array(c.initial_joint)
    actions = rng.uniform(-1.0, 1.0, size=(SEQ_STEPS, r.action_dim))
    if control == "jnt":
        actions[:, :7] *= 0.6
    for a in actions:
        env.step(a)
    r.control = orig
    T = len(rec["qpos"])
    n_sub = T // SEQ_STEPS
    res[f"seq_{control}_q0"] = q0
    res[f"seq_{control}_actions"] = actions
    for k, v in rec.items():
        res[f"seq_{control}_{k}"] = np.asarray(v).reshape(SEQ_STEPS, n_sub, -1)
    res["robot_joint_names"] = _names(m, "joint", jids)
    env.close()

    # 1 s of reaching: smooth, mostly up/sideways so the hand stays in free air.
    env = make_env(robot, control, seed + 3)
    r, m, c, arm_j, grip_j, arm_a, grip_a = _robot_indices(env)
    d = env.sim.data._data
    jids = _robot_joint_ids(m, r)
    qa, va = _qadr(m, jids)
    sid = m.site(c.ref_name).id
    scratch = mujoco.MjData(m)

    def eef_now():
        scratch.qpos[:] = d.qpos
        mujoco.mj_kinematics(m, scratch)
        return np.array(scratch.site_xpos[sid])

    t = np.arange(TRAJ_STEPS) / 20.0
    acts = np.zeros((TRAJ_STEPS, r.action_dim))
    if control == "osc":
        acts[:, 0] = 0.6 * np.sin(2 * np.pi * t)
        acts[:, 1] = 0.6 * np.cos(2 * np.pi * t)
        acts[:, 2] = 0.5
        acts[:, 5] = 0.3
    else:
        acts[:, :7] = 0.5 * np.sin(2 * np.pi * t[:, None] + np.arange(7)[None, :])
    if r.gripper["right"].dof:
        acts[:, 7:] = -1.0
    res[f"traj_{control}_q0"] = np.array(c.initial_joint)
    res[f"traj_{control}_qpos0"] = np.array(d.qpos[qa])
    res[f"traj_{control}_qvel0"] = np.array(d.qvel[va])
    eef = [eef_now()]
    for a in acts:
        env.step(a)
        eef.append(eef_now())
    res[f"traj_{control}_actions"] = acts
    res[f"traj_{control}_eef"] = np.asarray(eef)
    env.close()
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", nargs="+", default=list(ROBOTS))
    p.add_argument("--controls", nargs="+", default=list(CONTROLS))
    p.add_argument("--n", type=int, default=200, help="random states per robot and control")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-seq", action="store_true", help="skip the env.step() sequences/trajectories")
    p.add_argument("--out", default="tests/reference")
    args = p.parse_args(argv)
    for name in args.robots:
        if name not in ROBOTS:
            sys.exit(f"unknown robot {name!r}; valid: {', '.join(ROBOTS)}")
    for name in args.controls:
        if name not in CONTROLS:
            sys.exit(f"unknown control {name!r}; valid: {', '.join(CONTROLS)}")
    os.makedirs(args.out, exist_ok=True)
    for robot in args.robots:
        t0 = time.time()
        res = {}
        for control in args.controls:
            res.update(random_states(robot, control, args.n, args.seed))
            if not args.no_seq:
                res.update(sequences(robot, control, args.seed))
        import robosuite

        res["robosuite_version"] = np.array(robosuite.__version__)
        path = os.path.join(args.out, f"controllers_{robot}.npz")
        np.savez_compressed(path, **res)
        print(f"{robot}: wrote {path} in {time.time() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
