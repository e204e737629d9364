"""Run an exported manimorph_jax policy in robosuite itself (sim-to-sim evaluation).

Runs in the robosuite venv with CPU torch added (never jax or manimorph_jax):

    .venv-robosuite/bin/python examples/robosuite_adapter.py --policy policy.pt \
        [--episodes 20] [--seed 0] [--stochastic] [--out results.json]

`python -m manimorph_jax.export` writes policy.pt (a torch.export program with the
observation normaliser and one robot/task's morphology baked in, and its metadata inside).
This adapter builds the same robosuite environment the MJX env ports (robot, task, OSC_POSE
or JOINT_VELOCITY controller with robosuite's gripper, shaped reward, 20 Hz, the exported
horizon), and at every control step

  1. builds the node-graph observation of manimorph_jax.graph.node_tokens from robosuite's
     live MuJoCo state: base pose; per arm joint cos q, sin q, qdot; the hand (grip-site pose
     and arm-driven velocity in the base frame, gripper joint summary and robosuite's own
     gripper ramp `current_action`); the object node (tasks.common.object_features of the
     task, with robosuite's own grasp check / wipe bookkeeping where the task needs them),
     and for Lift the object's live context row (robosuite re-samples the cube size on every
     hard reset; the MJX env samples it per world too);
  2. runs the exported policy (mean action, or a sample of its Gaussian with --stochastic);
  3. maps the node actions [N_MAX, A_SLOT] onto robosuite's flat action vector the way
     manimorph_jax.env.Env.split_action does (OSC: hand slots 0..5; JNT: slot 0 of the 7
     joint nodes; gripper: hand slot 6) and steps robosuite.

An episode succeeds if robosuite's `_check_success()` holds at any step before the horizon
(or, for Wipe, before `_check_terminated()`), as in manimorph_jax's evaluation.

Only numpy, mujoco, torch and robosuite are imported; robosuite 1.5.2's broken
JOINT_VELOCITY constructor is patched by tools/oracle_controllers.py (loaded by path).
tests/test_robosuite_adapter.py checks the observation against manimorph_jax's JAX builder on
matched states and the action mapping against Env.split_action. See docs/EXPORT.md.
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
N_MAX = 12
A_SLOT = 7
GRIPPER_SLOT = 6
JOINT_SLOT = 0
OBJECT_KINDS = ("box", "ball", "cylinder", "door", "dirt")
LAYOUT = {  # manimorph_jax.graph's token/context columns; checked against the export's
    "f_obs": 50, "f_ctx": 36, "joint_cols": [0, 3], "base_cols": [3, 10], "hand_cols": [10, 30],
    "obj_cols": [30, 50], "ctx_obj_cols": [24, 36],
}
TASK_ENVS = {"lift": "Lift", "door": "Door", "wipe": "Wipe"}
CONTROLS = ("osc", "jnt")


class AdapterError(ValueError):
    """A one-line problem with the policy file or the requested environment."""


# ----------------------------------------------------------------------------- policy file


def load_policy(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """Loads an exported policy with torch only: (callable, metadata).

    The callable maps (tokens [B, N, F], object_context [B, C]) to (mean, log_std, value).
    """
    import torch

    extra = {"config.json": ""}
    try:
        with open(path, "rb") as f:  # a file object: torch warns about a non-.pt2 path
            program = torch.export.load(f, extra_files=extra)
    except FileNotFoundError:
        raise AdapterError(f"no policy file {path}; write one with `make export`") from None
    meta = json.loads(extra["config.json"])
    if not meta.get("format", "").startswith("manimorph_jax.export/"):
        raise AdapterError(f"{path} is not a manimorph_jax export (format {meta.get('format')!r})")
    if meta.get("robosuite") is None:
        raise AdapterError(f"{path} was exported from a {meta['group']['env_kind']!r} run; the robosuite "
                           "adapter needs an MJX (robosuite-port) experiment")
    if meta["robosuite"]["layout"] != LAYOUT:
        raise AdapterError(f"{path} uses node layout {meta['robosuite']['layout']}, this adapter {LAYOUT}")
    return program.module(), meta


# ----------------------------------------------------------------------------- robosuite env


def _oracle_controllers():
    """tools/oracle_controllers.py (its JOINT_VELOCITY patch), loaded by path."""
    name = "manimorph_oracle_controllers"
    if name in sys.modules:
        return sys.modules[name]
    path = ROOT / "tools" / "oracle_controllers.py"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or not path.is_file():
        raise AdapterError(f"{path} is missing (needed for robosuite's JOINT_VELOCITY controller)")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def make_robosuite_env(robot: str, task: str, control: str, *, horizon: int = 500,
                       seed: int | None = None, hard_reset: bool = True):
    """robosuite's env as the MJX env ports it: shaped reward scale 1, 20 Hz, OSC_POSE or
    JOINT_VELOCITY (+ the robot's default gripper), no cameras, done handled by the caller."""
    import robosuite
    from robosuite.controllers import load_part_controller_config

    if task not in TASK_ENVS:
        raise AdapterError(f"unknown task {task!r}; valid: {', '.join(TASK_ENVS)}")
    if control not in CONTROLS:
        raise AdapterError(f"unknown control {control!r}; valid: {', '.join(CONTROLS)}")
    cfg = robosuite.load_composite_controller_config(controller=None, robot=robot)
    if control == "jnt":
        _oracle_controllers()._patch_joint_velocity()
        arm = dict(load_part_controller_config(default_controller="JOINT_VELOCITY"))
        arm["gripper"] = copy.deepcopy(cfg["body_parts"]["right"]["gripper"])
        cfg["body_parts"]["right"] = arm
    return robosuite.make(
        TASK_ENVS[task], robots=robot, controller_configs=cfg, has_renderer=False,
        has_offscreen_renderer=False, use_camera_obs=False, ignore_done=True, reward_shaping=True,
        reward_scale=1.0, horizon=horizon, control_freq=20, hard_reset=hard_reset, seed=seed)


# ----------------------------------------------------------------------------- math


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (w, x, y, z) quaternions."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def _id(model, kind: str, name: str) -> int:
    import mujoco

    obj = {"body": mujoco.mjtObj.mjOBJ_BODY, "joint": mujoco.mjtObj.mjOBJ_JOINT,
           "site": mujoco.mjtObj.mjOBJ_SITE, "geom": mujoco.mjtObj.mjOBJ_GEOM}[kind]
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        raise AdapterError(f"robosuite's model has no {kind} named {name!r} (the export names it)")
    return int(i)


# ----------------------------------------------------------------------------- observation


class NodeObservation:
    """manimorph_jax.graph.node_tokens on a MuJoCo model/data, by the export's names.

    Args:
      rs: the "robosuite" entry of the export metadata.
      model: a mujoco.MjModel holding the exported names (robosuite's sim.model._model).
    """

    def __init__(self, rs: dict[str, Any], model):
        self.rs = rs
        self.model = m = model
        arm = [_id(m, "joint", n) for n in rs["arm_joints"]]
        grip = [_id(m, "joint", n) for n in rs["gripper_joints"]]
        self.arm_qpos = np.array([m.jnt_qposadr[j] for j in arm])
        self.arm_dof = np.array([m.jnt_dofadr[j] for j in arm])
        self.grip_qpos = np.array([m.jnt_qposadr[j] for j in grip], int)
        self.grip_dof = np.array([m.jnt_dofadr[j] for j in grip], int)
        self.grip_range = np.array([m.jnt_range[j] for j in grip]).reshape(-1, 2)
        self.base_body = _id(m, "body", rs["base_body"])
        self.eef_site = _id(m, "site", rs["eef_site"])
        self.joint_nodes = np.asarray(rs["joint_nodes"], int)
        self.base_node, self.hand_node = int(rs["base_node"]), int(rs["hand_node"])
        self.object_node = int(rs["object_node"])

    def base_frame(self, d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position [3], rotation [3, 3], quaternion [4]) of the robot base, world frame."""
        b = self.base_body
        return np.array(d.xpos[b]), np.array(d.xmat[b]).reshape(3, 3), np.array(d.xquat[b])

    def hand_features(self, d, grip_ramp: np.ndarray) -> np.ndarray:
        """[20] grip-site pose and arm-driven velocity in the base frame, gripper summary."""
        import mujoco

        m = self.model
        base_pos, base_mat, _ = self.base_frame(d)
        eef_pos = np.array(d.site_xpos[self.eef_site])
        eef_mat = np.array(d.site_xmat[self.eef_site]).reshape(3, 3)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jacp, jacr, self.eef_site)
        qd = np.array(d.qvel[self.arm_dof])
        lin, ang = jacp[:, self.arm_dof] @ qd, jacr[:, self.arm_dof] @ qd
        rel = base_mat.T @ eef_mat
        parts = [base_mat.T @ (eef_pos - base_pos), rel[:, 0], rel[:, 1], base_mat.T @ lin, base_mat.T @ ang]
        if self.grip_qpos.shape[0]:
            lo, hi = self.grip_range[:, 0], self.grip_range[:, 1]
            width = np.where(hi > lo, hi - lo, 1.0)
            gq = 2.0 * (np.array(d.qpos[self.grip_qpos]) - lo) / width - 1.0
            gv = np.array(d.qvel[self.grip_dof])
            ramp = np.asarray(grip_ramp, np.float64).reshape(-1)
            parts.append(np.array([gq.mean(), gq.std(), gv.mean(), gv.std(),
                                   ramp.mean() if ramp.size else 0.0]))
        else:
            parts.append(np.zeros(5))
        return np.concatenate(parts)

    def object_features(self, d, pos, quat, linvel, angvel, extras) -> np.ndarray:
        """tasks.common.object_features: [20] object pose/velocity in the base frame + extras."""
        base_pos, rot, base_quat = self.base_frame(d)
        eef = np.array(d.site_xpos[self.eef_site])
        q_rel = quat_mul(base_quat * np.array([1.0, -1.0, -1.0, -1.0]), np.asarray(quat, np.float64))
        if q_rel[0] < 0:
            q_rel = -q_rel
        return np.concatenate([rot.T @ (pos - eef), rot.T @ (pos - base_pos), q_rel, rot.T @ linvel,
                               rot.T @ angvel, np.asarray(extras, np.float64)])

    def tokens(self, d, grip_ramp: np.ndarray, obj_features: np.ndarray) -> np.ndarray:
        """[N_MAX, F_OBS] float32 node tokens (zero in padded rows and off each type's columns)."""
        L = LAYOUT
        tok = np.zeros((N_MAX, L["f_obs"]))
        q, qd = np.array(d.qpos[self.arm_qpos]), np.array(d.qvel[self.arm_dof])
        tok[self.joint_nodes, L["joint_cols"][0]:L["joint_cols"][1]] = np.stack([np.cos(q), np.sin(q), qd], -1)
        base_pos, _, base_quat = self.base_frame(d)
        tok[self.base_node, L["base_cols"][0]:L["base_cols"][1]] = np.concatenate([base_pos, base_quat])
        tok[self.hand_node, L["hand_cols"][0]:L["hand_cols"][1]] = self.hand_features(d, grip_ramp)
        f = obj_features.shape[0]
        tok[self.object_node, L["obj_cols"][0]:L["obj_cols"][0] + f] = obj_features
        return tok.astype(np.float32)


class RobosuiteAdapter:
    """An exported policy driving one robosuite env.

    Args:
      policy: path of the exported program (policy.pt), or a (module, metadata) pair.
      seed: robosuite's seed (placement and init-noise draws) and the sampling seed.
      stochastic: sample the policy's Gaussian instead of taking its mean.
      env: an existing robosuite env of the exported robot/task/control (default: built).
      hard_reset: robosuite's hard_reset (True: the Lift cube size is re-sampled per episode).
    """

    def __init__(self, policy, *, seed: int | None = 0, stochastic: bool = False, env=None,
                 hard_reset: bool = True):
        self.module, self.meta = load_policy(policy) if isinstance(policy, (str, Path)) else policy
        rs = self.rs = self.meta["robosuite"]
        if rs.get("variant"):
            raise AdapterError(f"variant {rs['variant']!r}: robosuite's {rs['env_name']} has no such object; "
                               "only the default object is supported")
        self.task = rs["env_name"].lower()
        self.env = env if env is not None else make_robosuite_env(
            rs["robot"], self.task, rs["control"], horizon=rs["horizon"], seed=seed, hard_reset=hard_reset)
        self.rng = np.random.default_rng(seed)
        self.stochastic = stochastic
        morph = self.meta["morphology"]
        self.act_mask = np.asarray(morph["act_mask"], bool)
        self.default_object_context = np.asarray(morph["default_object_context"], np.float32)
        self.bind()

    # -- indices (robosuite rebuilds its model on a hard reset)
    def bind(self) -> None:
        """Resolves every index in robosuite's current model; call after env.reset()."""
        env, rs = self.env, self.rs
        m = env.sim.model._model
        self.obs_builder = NodeObservation(rs, m)
        n_grip = len(rs["gripper_joints"])
        robot = env.robots[0]
        self.gripper = robot.gripper["right"]
        expected = (6 if rs["control"] == "osc" else len(rs["arm_joints"])) + (1 if rs["has_gripper"] else 0)
        if env.action_dim != expected:
            raise AdapterError(f"robosuite's {rs['robot']} {rs['env_name']} has action_dim {env.action_dim}, "
                               f"the export maps {expected}")
        if n_grip and not rs["has_gripper"]:
            raise AdapterError("export says no gripper but names gripper joints")
        if self.task == "lift":
            o = rs["object"]
            self.obj_body = _id(m, "body", o["body"])
            jnts = [j for j in range(m.njnt) if m.jnt_bodyid[j] == self.obj_body and m.jnt_type[j] == 0]
            if len(jnts) != 1:
                raise AdapterError(f"object body {o['body']!r} has no free joint in robosuite's model")
            self.obj_dof = int(m.jnt_dofadr[jnts[0]])
            geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == self.obj_body
                     and (m.geom_contype[g] | m.geom_conaffinity[g])]
            self.obj_geom = int(geoms[0])
            self.table_top_z = float(env.model.mujoco_arena.table_offset[2])
        elif self.task == "door":
            o = rs["object"]
            self.door_body = _id(m, "body", o["door_body"])
            self.handle_site = _id(m, "site", o["handle_site"])
            hinge, handle = _id(m, "joint", o["hinge_joint"]), _id(m, "joint", o["handle_joint"])
            self.hinge_qpos, self.hinge_dof = int(m.jnt_qposadr[hinge]), int(m.jnt_dofadr[hinge])
            self.handle_qpos, self.handle_dof = int(m.jnt_qposadr[handle]), int(m.jnt_dofadr[handle])

    # -- observation
    def grip_ramp(self) -> np.ndarray:
        """robosuite's gripper `current_action` (the ramp the gripper servos follow)."""
        a = getattr(self.gripper, "current_action", None)
        return np.zeros(0) if a is None else np.asarray(a, np.float64).reshape(-1)

    def object_features(self) -> np.ndarray:
        """[20] the task's object node features (tasks/<task>.py object_features)."""
        env, d, ob = self.env, self.env.sim.data._data, self.obs_builder
        z3 = np.zeros(3)
        if self.task == "lift":
            b, d0 = self.obj_body, self.obj_dof
            lin = np.array(d.qvel[d0:d0 + 3])
            ang = np.array(d.xmat[b]).reshape(3, 3) @ np.array(d.qvel[d0 + 3:d0 + 6])
            grasp = float(env._check_grasp(gripper=self.gripper, object_geoms=env.cube))
            pos = np.array(d.xpos[b])
            extras = [grasp, pos[2] - self.table_top_z, 0.0, 0.0]
            return ob.object_features(d, pos, np.array(d.xquat[b]), lin, ang, extras)
        if self.task == "door":
            extras = [d.qpos[self.hinge_qpos], d.qvel[self.hinge_dof], d.qpos[self.handle_qpos],
                      d.qvel[self.handle_dof]]
            return ob.object_features(d, np.array(d.site_xpos[self.handle_site]),
                                      np.array(d.xquat[self.door_body]), z3, z3, extras)
        radius, centroid, _ = env._get_wipe_information()
        frac = len(env.wiped_markers) / env.num_markers
        extras = [frac, radius, float(env._has_gripper_contact), 0.0]
        return ob.object_features(d, np.asarray(centroid, np.float64), np.array([1.0, 0, 0, 0]), z3, z3, extras)

    def object_context(self) -> np.ndarray:
        """[F_CTX] the object node's context row: for Lift the live cube's (kind, half sizes,
        mass, friction; tasks/lift.py object_context), the exported default otherwise."""
        row = self.default_object_context.copy()
        if self.task == "lift":
            m, g = self.env.sim.model._model, self.obj_geom
            kind = self.rs["object"]["kind"]
            if kind != "box":
                raise AdapterError(f"live object context for kind {kind!r} is not implemented")
            oc = np.zeros(12, np.float32)
            oc[OBJECT_KINDS.index(kind)] = 1.0
            oc[5:8] = m.geom_size[g]
            oc[8], oc[9] = m.body_mass[self.obj_body], m.geom_friction[g][0]
            c0 = LAYOUT["ctx_obj_cols"][0]
            row[c0:c0 + oc.shape[0]] = oc
        return row

    def observation(self) -> tuple[np.ndarray, np.ndarray]:
        """(tokens [N_MAX, F_OBS], object context row [F_CTX]) of robosuite's current state."""
        d = self.env.sim.data._data
        return self.obs_builder.tokens(d, self.grip_ramp(), self.object_features()), self.object_context()

    # -- policy and action
    def policy(self, tokens: np.ndarray, object_context: np.ndarray):
        """(mean [N, A_SLOT], log_std [N, A_SLOT], value []) of one observation."""
        import torch

        with torch.no_grad():
            mean, log_std, value = self.module(torch.from_numpy(tokens[None]),
                                               torch.from_numpy(object_context[None]))
        return mean[0].numpy(), log_std[0].numpy(), float(value[0])

    def node_action(self, tokens: np.ndarray, object_context: np.ndarray) -> np.ndarray:
        """[N_MAX, A_SLOT]: the mean, or mean + std * eps with --stochastic (the MJX eval's modes)."""
        mean, log_std, _ = self.policy(tokens, object_context)
        if self.stochastic:
            mean = mean + np.exp(log_std) * self.rng.standard_normal(mean.shape).astype(np.float32)
        return mean

    def to_robosuite(self, action: np.ndarray) -> np.ndarray:
        """env.Env.split_action: [N_MAX, A_SLOT] -> robosuite's [arm (6 | 7), gripper (0 | 1)]."""
        rs = self.rs
        action = np.asarray(action, np.float64)
        if action.shape != (N_MAX, A_SLOT):
            raise AdapterError(f"node action must be [{N_MAX}, {A_SLOT}], got {list(action.shape)}")
        h = int(rs["hand_node"])
        arm = action[h, 0:6] if rs["control"] == "osc" else action[np.asarray(rs["joint_nodes"]), JOINT_SLOT]
        grip = action[h, GRIPPER_SLOT:GRIPPER_SLOT + 1] if rs["has_gripper"] else np.zeros(0)
        return np.concatenate([arm, grip])

    # -- episodes
    def reset(self) -> None:
        self.env.reset()
        self.bind()

    def step(self) -> dict[str, Any]:
        """One control step of the policy; returns reward, success, terminated and the action."""
        tokens, octx = self.observation()
        node = self.node_action(tokens, octx)
        flat = self.to_robosuite(node)
        _, reward, _, _ = self.env.step(flat)
        terminated = bool(self.task == "wipe" and self.env._check_terminated())
        return {"reward": float(reward), "success": bool(self.env._check_success()),
                "terminated": terminated, "tokens": tokens, "object_context": octx,
                "node_action": node, "action": flat}

    def run_episode(self) -> dict[str, float]:
        """One episode from a fresh reset: success (at any step), return, length."""
        self.reset()
        ret, success, length = 0.0, False, 0
        for _ in range(int(self.rs["horizon"])):
            out = self.step()
            ret += out["reward"]
            success |= out["success"]
            length += 1
            if out["terminated"]:
                break
        return {"success": float(success), "return": ret, "length": float(length)}


def wilson(k: float, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of k successes in n trials."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def evaluate(policy: str | Path, episodes: int, *, seed: int = 0, stochastic: bool = False,
             progress: bool = True, threads: int = 1) -> dict[str, Any]:
    """Success rate of an exported policy in robosuite over `episodes` episodes.

    `threads` sets torch's intra-op threads: one world per step gains nothing from more, and
    on a busy CPU several threads made a step 50x slower (measured: 1.5 s against 26 ms).
    """
    import torch

    torch.set_num_threads(threads)
    adapter = RobosuiteAdapter(policy, seed=seed, stochastic=stochastic)
    rows = []
    t0 = time.time()
    for i in range(episodes):
        rows.append(adapter.run_episode())
        if progress:
            print(f"episode {i + 1}/{episodes}: success {rows[-1]['success']:.0f} "
                  f"return {rows[-1]['return']:.2f} ({time.time() - t0:.0f} s)", flush=True)
    succ = [r["success"] for r in rows]
    rs, meta = adapter.rs, adapter.meta
    mjx = meta.get("mjx_eval") or {}
    lo, hi = wilson(sum(succ), len(succ))
    return {
        "policy": str(policy), "robot": rs["robot"], "task": rs["env_name"].lower(),
        "control": rs["control"], "episodes": episodes, "mode": "stochastic" if stochastic else "deterministic",
        "robosuite_success": float(np.mean(succ)) if succ else 0.0, "robosuite_success_ci95": [lo, hi],
        "robosuite_return": float(np.mean([r["return"] for r in rows])) if rows else 0.0,
        "mjx_success": mjx.get("eval/success"), "mjx_episodes": mjx.get("eval/episodes"),
        "source": meta.get("source", {}).get("run_dir"), "episodes_detail": rows,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="Run an exported policy in robosuite and report its success rate.")
    p.add_argument("--policy", default="policy.pt", help="exported program (python -m manimorph_jax.export)")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stochastic", action="store_true", help="sample actions instead of the mean")
    p.add_argument("--out", default=None, help="write the results as JSON here")
    p.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    args = p.parse_args(argv)
    try:
        res = evaluate(args.policy, args.episodes, seed=args.seed, stochastic=args.stochastic,
                       threads=args.threads)
    except AdapterError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    lo, hi = res["robosuite_success_ci95"]
    mjx = "n/a" if res["mjx_success"] is None else f"{res['mjx_success']:.3f} ({res['mjx_episodes']:.0f} episodes)"
    print(f"{res['robot']} {res['task']} {res['control']}: robosuite success {res['robosuite_success']:.3f} "
          f"[{lo:.2f}, {hi:.2f}] over {res['episodes']} episodes ({res['mode']}); MJX success {mjx}")
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
