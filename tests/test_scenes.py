"""Exported scenes and the scene loader (issue 2).

C MuJoCo does the physics checks for every scene; MJX is compiled for one scene only. robosuite
is the oracle: tests/reference/fk_*.npz (made by tools/oracle_fk.py in the robosuite venv) plus
one live subprocess check and one exporter re-run.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import pathlib
import shutil
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from manimorph_jax import scenes
from manimorph_jax.layout import ROBOTS

REPO = pathlib.Path(__file__).resolve().parents[1]
REF = REPO / "tests" / "reference"
ROBOSUITE_PY = os.environ.get("MANIMORPH_ROBOSUITE_PYTHON",
                              str(REPO / ".venv-robosuite" / "bin" / "python"))
ALL = [(r, t, v) for r in ROBOTS for t, v in
       [("lift", None), ("lift", "ball"), ("lift", "cylinder"), ("door", None), ("wipe", None)]]
IDS = [scenes.scene_name(*a) for a in ALL]


def _robosuite_available() -> bool:
    return pathlib.Path(ROBOSUITE_PY).exists()


needs_robosuite = pytest.mark.skipif(not _robosuite_available(),
                                     reason=f"robosuite venv missing: {ROBOSUITE_PY}")


def _full_mass(m, d):
    full = np.zeros((m.nv, m.nv))
    if hasattr(d, "qM"):  # mujoco 3.x signature
        mujoco.mj_fullM(m, full, d.qM)
    else:  # mujoco 4.x: mj_fullM(m, d, dst)
        mujoco.mj_fullM(m, d, full)
    return full


def _hold_ctrl(m, d, spec, q_ref, grip_ctrl, kp=100.0, kd=20.0):
    """Arm: gravity/Coriolis compensation + mass-scaled joint PD to q_ref; gripper: hold."""
    ctrl = np.zeros(m.nu)
    full = _full_mass(m, d)
    dof = spec.arm_dof_adr
    acc = kp * (q_ref - d.qpos[spec.arm_qpos_adr]) - kd * d.qvel[dof]
    tau = full[np.ix_(dof, dof)] @ acc + d.qfrc_bias[dof]
    lo, hi = spec.arm_ctrlrange.T
    ctrl[spec.arm_actuator_ids] = np.clip(tau, lo, hi)
    ctrl[spec.gripper_actuator_ids] = grip_ctrl
    return ctrl


def _init_data(m):
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    return d


# --- loading -------------------------------------------------------------------------------


def test_list_scenes_has_all_twenty():
    assert set(scenes.list_scenes()) == set(IDS)
    assert len(IDS) == 20


@pytest.mark.parametrize("robot,task,variant", ALL, ids=IDS)
def test_scene_loads_in_mjx(robot, task, variant):
    from mujoco import mjx

    s = scenes.load_scene(robot, task, variant)
    assert scenes.load_scene(robot, task, variant) is s  # cached
    assert isinstance(s.mjx_model, mjx.Model)
    sp = s.spec
    assert (sp.nq, sp.nv, sp.nu) == (s.mj_model.nq, s.mj_model.nv, s.mj_model.nu)
    assert len(sp.arm_qpos_adr) == 7 and len(sp.arm_actuator_ids) == 7
    np.testing.assert_array_equal(s.mj_model.key_qpos[0], sp.init_qpos)
    np.testing.assert_array_equal(sp.init_qpos[sp.arm_qpos_adr], sp.init_arm_qpos)
    assert sp.timestep == 0.002 and sp.n_substeps == 25
    text = s.path.read_text()
    assert "file=" not in text and "/work" not in text  # no mesh/texture files needed
    # Pruned contacts: the candidate pair list MJX compiles.
    from mujoco.mjx._src import collision_driver

    n_pairs = len(list(collision_driver.geom_pairs(s.mj_model)))
    assert 1 <= n_pairs <= {"lift": 20, "door": 48, "wipe": 24}[task], n_pairs
    if task == "lift":
        assert sp.object_qpos_adr >= 0 and sp.object_kind == (variant or "box")
        assert len(sp.left_pad_geom_ids) >= 1 and len(sp.right_pad_geom_ids) >= 1
        assert sp.table_top_z == pytest.approx(0.8)
    if task == "door":
        assert min(sp.door_hinge_qpos_adr, sp.door_handle_qpos_adr, sp.door_handle_site_id) >= 0
    if task == "wipe":
        assert len(sp.wipe_corner_geom_ids) == 4 and sp.wipe_num_markers == 100
        assert len(sp.gripper_actuator_ids) == 0


# --- physics at rest (C MuJoCo, every scene) -----------------------------------------------


@pytest.mark.parametrize("robot,task,variant", ALL, ids=IDS)
def test_two_seconds_at_rest(robot, task, variant):
    s = scenes.load_scene(robot, task, variant)
    m, sp = s.mj_model, s.spec
    d = _init_data(m)
    q0 = d.qpos[sp.arm_qpos_adr].copy()
    grip = d.actuator_length[sp.gripper_actuator_ids].copy()
    obj0 = d.qpos[sp.object_qpos_adr:sp.object_qpos_adr + 3].copy() if sp.object_qpos_adr >= 0 else None
    for _ in range(1000):  # 2 s
        d.ctrl[:] = _hold_ctrl(m, d, sp, q0, grip)
        mujoco.mj_step(m, d)
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert np.abs(d.qpos[sp.arm_qpos_adr] - q0).max() < 1e-2
    if obj0 is not None:
        pos = d.qpos[sp.object_qpos_adr:sp.object_qpos_adr + 3]
        assert np.abs(pos - obj0).max() < 1e-3, pos - obj0  # no drift, no sinking > 1 mm
        assert np.linalg.norm(d.qvel[sp.object_dof_adr:sp.object_dof_adr + 6]) < 1e-3
    if sp.door_hinge_qpos_adr >= 0:
        assert abs(d.qpos[sp.door_hinge_qpos_adr]) < 1e-3


# --- robosuite parity ----------------------------------------------------------------------


@pytest.mark.parametrize("robot,task,variant", ALL, ids=IDS)
def test_fk_and_parameters_match_robosuite(robot, task, variant):
    ref = np.load(REF / f"fk_{robot}_{task.capitalize()}.npz")
    _check_against_oracle(scenes.load_scene(robot, task, variant), ref)


def _check_against_oracle(s, ref):
    m, sp = s.mj_model, s.spec
    assert tuple(ref["arm_joints"]) == sp.arm_joint_names
    assert mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, sp.eef_site_id) == str(ref["eef_site"])
    d = mujoco.MjData(m)
    for q, pos, mat, bpos, bquat in zip(ref["q"], ref["site_xpos"], ref["site_xmat"],
                                        ref["body_xpos"], ref["body_xquat"]):
        d.qpos[sp.arm_qpos_adr] = q
        mujoco.mj_kinematics(m, d)
        np.testing.assert_allclose(d.site_xpos[sp.eef_site_id], pos, rtol=0, atol=1e-6)
        # rotation error angle between our and robosuite's site frame
        rel = mat.reshape(3, 3).T @ d.site_xmat[sp.eef_site_id].reshape(3, 3)
        angle = np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1))
        assert angle < 1e-6
        np.testing.assert_allclose(d.xpos[sp.eef_body_id], bpos, rtol=0, atol=1e-6)
        dq = abs(abs(np.dot(d.xquat[sp.eef_body_id], bquat)) - 1)
        assert dq < 1e-9
    def ids(objtype, names):
        out = [mujoco.mj_name2id(m, objtype, str(n)) for n in names]
        assert min(out) >= 0, "a robosuite element is missing from the scene"
        return np.array(out)
    b = ids(mujoco.mjtObj.mjOBJ_BODY, ref["body_names"])
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos", "body_quat"):
        np.testing.assert_allclose(getattr(m, field)[b], ref[field], rtol=1e-12, atol=1e-15,
                                   err_msg=field)
    # principal axes: compare as rotations (sign of the quaternion is arbitrary)
    dots = np.abs(np.sum(m.body_iquat[b] * ref["body_iquat"], axis=1))
    assert np.all(np.abs(dots - 1) < 1e-9)
    j = ids(mujoco.mjtObj.mjOBJ_JOINT, ref["joint_names"])
    dof = m.jnt_dofadr[j]
    np.testing.assert_array_equal(m.jnt_range[j], ref["jnt_range"])
    np.testing.assert_array_equal(m.jnt_limited[j], ref["jnt_limited"])
    np.testing.assert_array_equal(m.jnt_axis[j], ref["jnt_axis"])
    np.testing.assert_array_equal(m.jnt_stiffness[j], ref["jnt_stiffness"])
    for field in ("dof_damping", "dof_armature", "dof_frictionloss"):
        np.testing.assert_array_equal(getattr(m, field)[dof], ref[field], err_msg=field)
    a = ids(mujoco.mjtObj.mjOBJ_ACTUATOR, ref["actuator_names"])
    assert len(a) == m.nu
    for field in ("actuator_gear", "actuator_ctrlrange", "actuator_gainprm", "actuator_biasprm",
                  "actuator_forcerange"):
        np.testing.assert_array_equal(getattr(m, field)[a], ref[field], err_msg=field)
    assert m.opt.timestep == float(ref["timestep"])


@pytest.mark.robosuite
@needs_robosuite
def test_live_oracle_sawyer(tmp_path):
    """Runs the oracle in the robosuite venv now (so the reference path itself is exercised)."""
    cmd = [ROBOSUITE_PY, str(REPO / "tools" / "oracle_fk.py"), "--robots", "Sawyer", "--tasks",
           "Lift", "--n", "10", "--seed", "7", "--out", str(tmp_path)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    ref = np.load(tmp_path / "fk_Sawyer_Lift.npz")
    assert not np.allclose(ref["q"][:, :3], np.load(REF / "fk_Sawyer_Lift.npz")["q"][:10, :3])
    _check_against_oracle(scenes.load_scene("Sawyer", "lift"), ref)


@pytest.mark.robosuite
@needs_robosuite
def test_exporter_reproduces_committed_scene(tmp_path):
    cmd = [ROBOSUITE_PY, str(REPO / "tools" / "export_assets.py"), "--robots", "IIWA",
           "--tasks", "Lift", "--variants", "default", "--out", str(tmp_path)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)
    new = (tmp_path / "IIWA_Lift.xml").read_bytes()
    committed = scenes.load_scene("IIWA", "lift").entry
    assert hashlib.sha256(new).hexdigest() == committed["sha256"]
    assert new == (REPO / "assets" / "IIWA_Lift.xml").read_bytes()
    entry = json.loads((tmp_path / "manifest.json").read_text())["scenes"]["IIWA_Lift"]
    assert entry == committed


# --- grasp sanity (C MuJoCo, per robot) ----------------------------------------------------


def _ik(m, spec, q_init, pos, mat, iters=200):
    """Damped least squares IK of the eef site onto (pos, mat), arm joints only."""
    d = mujoco.MjData(m)
    d.qpos[:] = spec.init_qpos
    q = q_init.copy()
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    lo = np.where(spec.arm_jnt_limited, spec.arm_jnt_range[:, 0], -np.inf)
    hi = np.where(spec.arm_jnt_limited, spec.arm_jnt_range[:, 1], np.inf)
    for _ in range(iters):
        d.qpos[spec.arm_qpos_adr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        cur = d.site_xmat[spec.eef_site_id].reshape(3, 3)
        err_p = pos - d.site_xpos[spec.eef_site_id]
        rel = mat @ cur.T
        err_r = 0.5 * np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
        err = np.concatenate([err_p, err_r])
        if np.abs(err).max() < 1e-6:
            break
        mujoco.mj_jacSite(m, d, jacp, jacr, spec.eef_site_id)
        jac = np.vstack([jacp, jacr])[:, spec.arm_dof_adr]
        q = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(6), err), lo, hi)
    return q


def _pad_gap(m, spec, grip_ctrl, steps=300):
    d = _init_data(m)
    for _ in range(steps):
        d.ctrl[:] = _hold_ctrl(m, d, spec, spec.init_arm_qpos, grip_ctrl)
        mujoco.mj_step(m, d)
    left = d.geom_xpos[spec.left_pad_geom_ids].mean(0)
    right = d.geom_xpos[spec.right_pad_geom_ids].mean(0)
    return np.linalg.norm(left - right)


@pytest.mark.parametrize("robot", ROBOTS)
def test_grasp_and_lift_cube(robot):
    """Cube between the pads, robosuite's 'close' command, lift the eef 10 cm: the cube follows."""
    s = scenes.load_scene(robot, "lift")
    m, sp = s.mj_model, s.spec
    open_c, close_c = sp.gripper_open_ctrl, sp.gripper_close_ctrl
    assert _pad_gap(m, sp, close_c) < _pad_gap(m, sp, open_c) - 0.01  # +1 closes, as robosuite
    d = _init_data(m)
    for _ in range(250):  # let the gripper settle open (its keyframe violates its equalities)
        d.ctrl[:] = _hold_ctrl(m, d, sp, sp.init_arm_qpos, open_c)
        mujoco.mj_step(m, d)
    left = d.geom_xpos[sp.left_pad_geom_ids].mean(0)
    right = d.geom_xpos[sp.right_pad_geom_ids].mean(0)
    # turn the cube about z so that its faces face the pads (robosuite randomises the yaw anyway)
    yaw = np.arctan2(*(left - right)[[1, 0]])
    adr = sp.object_qpos_adr
    d.qpos[adr + 3:adr + 7] = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
    mujoco.mj_forward(m, d)
    cube = d.qpos[adr:adr + 3].copy()
    mat0 = d.site_xmat[sp.eef_site_id].reshape(3, 3).copy()
    offset = d.site_xpos[sp.eef_site_id] - 0.5 * (left + right)  # grip site relative to pad centre
    # pads as low as possible without touching the table: their lowest point 3 mm above it
    pad_ids = np.concatenate([sp.left_pad_geom_ids, sp.right_pad_geom_ids])
    half_z = np.abs(d.geom_xmat[pad_ids].reshape(-1, 3, 3)[:, 2, :]) @ np.eye(3)
    lowest = np.min(d.geom_xpos[pad_ids, 2] - np.sum(half_z * m.geom_size[pad_ids], axis=1))
    pad_drop = 0.5 * (left + right)[2] - lowest
    centre = cube.copy()
    centre[2] = max(cube[2], sp.table_top_z + pad_drop + 0.003)
    grasp_pos = centre + offset
    q_pre = _ik(m, sp, sp.init_arm_qpos, grasp_pos + [0, 0, 0.08], mat0)
    q_grasp = _ik(m, sp, q_pre, grasp_pos, mat0)
    q_lift = _ik(m, sp, q_grasp, grasp_pos + [0, 0, 0.10], mat0)

    def run(q_from, q_to, grip, seconds):
        n = int(seconds / m.opt.timestep)
        for i in range(n):
            a = min(1.0, 2.0 * i / n)
            g = grip(i * m.opt.timestep) if callable(grip) else grip
            d.ctrl[:] = _hold_ctrl(m, d, sp, (1 - a) * q_from + a * q_to, g)
            mujoco.mj_step(m, d)

    # robosuite ramps its gripper state by `speed` per control step (capped at 0.5 s here)
    ramp_s = min(2.0 / (sp.gripper_speed * sp.control_freq), 0.5)

    def closing(t):
        return open_c + min(1.0, t / ramp_s) * (close_c - open_c)

    run(sp.init_arm_qpos, q_pre, open_c, 1.0)
    run(q_pre, q_grasp, open_c, 1.0)
    z_before = d.qpos[adr + 2]
    assert abs(z_before - cube[2]) < 2e-3, "the open gripper knocked the cube"
    run(q_grasp, q_grasp, closing, 1.5)  # Jaco's fingers need about a second
    z_cube0, z_eef0 = d.qpos[adr + 2], d.site_xpos[sp.eef_site_id][2]
    run(q_grasp, q_lift, close_c, 1.5)
    assert np.isfinite(d.qpos).all()
    cube_rise = d.qpos[adr + 2] - z_cube0
    eef_rise = d.site_xpos[sp.eef_site_id][2] - z_eef0
    assert eef_rise > 0.06, f"the arm lifted only {eef_rise:.3f} m"
    assert cube_rise > 0.06 and abs(cube_rise - eef_rise) < 0.01, (cube_rise, eef_rise)
    pads = 0.5 * (d.geom_xpos[sp.left_pad_geom_ids].mean(0) + d.geom_xpos[sp.right_pad_geom_ids].mean(0))
    assert np.linalg.norm((pads - d.qpos[adr:adr + 3])[:2]) < 0.02  # still between the pads


# --- MJX agrees with C MuJoCo (one scene, tiny batch) --------------------------------------


def test_mjx_forward_matches_c_mujoco():
    """One MJX forward pass (jit, no vmap) on IIWA_Lift agrees with C MuJoCo."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    s = scenes.load_scene("IIWA", "lift")
    m, sp = s.mj_model, s.spec
    d = _init_data(m)
    dx = mjx.make_data(s.mjx_model).replace(qpos=jnp.asarray(sp.init_qpos))
    dx = jax.jit(mjx.forward)(s.mjx_model, dx)
    np.testing.assert_allclose(dx.site_xpos[sp.eef_site_id], d.site_xpos[sp.eef_site_id], atol=1e-5)
    np.testing.assert_allclose(dx.xpos, d.xpos, atol=1e-5)
    np.testing.assert_allclose(dx.qfrc_bias, d.qfrc_bias, rtol=1e-4, atol=1e-4)


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("MANIMORPH_MJX_ROLLOUT") != "1",
                    reason="opt-in: a further full-scene MJX compile plus 1000 steps, kept out of the "
                           "CPU suite's time budget; set MANIMORPH_MJX_ROLLOUT=1 to run it")
def test_mjx_rollout_matches_c_mujoco():
    """2 s of MJX (batch 2) with the hold control track the C MuJoCo rollout."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    s = scenes.load_scene("IIWA", "lift")
    m, sp, mx = s.mj_model, s.spec, s.mjx_model
    steps = 1000  # 2 s
    d = _init_data(m)
    q0 = sp.init_arm_qpos
    grip = d.actuator_length[sp.gripper_actuator_ids].copy()
    lo, hi = sp.arm_ctrlrange.T
    kp, kd = 100.0, 20.0
    traj = []
    for _ in range(steps):
        d.ctrl[:] = _hold_ctrl(m, d, sp, q0, grip, kp, kd)
        mujoco.mj_step(m, d)
        traj.append(d.qpos.copy())
    traj = np.array(traj)
    dof = sp.arm_dof_adr

    def ctrl_fn(dx):
        full = mjx.full_m(mx, dx)[jnp.ix_(dof, dof)]
        acc = kp * (q0 - dx.qpos[sp.arm_qpos_adr]) - kd * dx.qvel[dof]
        tau = jnp.clip(full @ acc + dx.qfrc_bias[dof], lo, hi)
        return jnp.zeros(m.nu).at[sp.arm_actuator_ids].set(tau).at[sp.gripper_actuator_ids].set(grip)

    def rollout(dx):
        def body(dx, _):
            dx = mjx.step(mx, dx.replace(ctrl=ctrl_fn(dx)))
            return dx, dx.qpos
        return jax.lax.scan(body, dx, None, length=steps)[1]

    dx0 = mjx.forward(mx, mjx.make_data(mx).replace(qpos=jnp.asarray(sp.init_qpos)))
    batch = jax.tree.map(lambda x: jnp.stack([x, x]), dx0)
    out = np.asarray(jax.jit(jax.vmap(rollout))(batch))
    assert np.isfinite(out).all()
    obj = slice(sp.object_qpos_adr, sp.object_qpos_adr + 3)
    np.testing.assert_allclose(out[0][:, obj], traj[:, obj], atol=2e-4)
    np.testing.assert_allclose(out[0][:, sp.arm_qpos_adr], traj[:, sp.arm_qpos_adr], atol=2e-3)


# --- Wipe arm colliders (robosuite's arm-contact penalty and termination) -------------------


def _wipe_arm(robot):
    """(scene, task, [K] arm collider geom ids as the Wipe task resolves them)."""
    from manimorph_jax import tasks as T

    s = scenes.load_scene(robot, "wipe")
    task = T.make_task("wipe", s)
    return s, task, np.asarray(task.idx.arm_geoms)


def _table(m):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table_collision")


def _arm_contacts(m, d, arm):
    """Arm geoms in an active C MuJoCo contact, and the geoms they touch."""
    hits = set()
    for c in d.contact[:d.ncon]:
        for a, b in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            if a in arm:
                hits.add((int(a), int(b)))
    return hits


@pytest.mark.parametrize("robot", ROBOTS)
def test_wipe_arm_colliders_touch_only_the_table(robot):
    """One primitive per moving arm link; its only contact pair is the table; none touches the
    table at reset (robosuite's init noise included)."""
    from mujoco.mjx._src import collision_driver

    s, task, arm = _wipe_arm(robot)
    m, e = s.mj_model, s.entry
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in arm}
    assert names == {g for g, r in e["collision_geoms"].items() if r == "arm"}
    assert names == set(e["arm_colliders"]["geoms"]) and not e["arm_colliders"]["excluded"]
    assert len(arm) >= 6
    bodies = m.geom_bodyid[arm]
    assert len(set(bodies)) == len(arm), "one collider per link body"
    assert np.all(m.body_weldid[bodies] != 0), "colliders on moving links only"
    kinds = {mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_BOX}
    assert {int(t) for t in m.geom_type[arm]} <= {int(k) for k in kinds}
    table = _table(m)
    # bit math: no overlap with any other collider but the table
    others = [g for g in range(m.ngeom) if g != table and g not in arm
              and (m.geom_contype[g] | m.geom_conaffinity[g])]
    assert {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in others} == set(e["wipe"]["tool_geoms"])
    for a in arm:
        assert (m.geom_contype[a] & m.geom_conaffinity[table]) or \
            (m.geom_contype[table] & m.geom_conaffinity[a])
        for g in list(others) + [b for b in arm if b != a]:
            assert not (m.geom_contype[a] & m.geom_conaffinity[g]), (a, g)
            assert not (m.geom_contype[g] & m.geom_conaffinity[a]), (a, g)
    # the pair list MJX compiles
    pairs = [(int(g1), int(g2)) for g1, g2, _ in collision_driver.geom_pairs(m)]
    with_arm = sorted(tuple(sorted(p)) for p in pairs if p[0] in arm or p[1] in arm)
    assert with_arm == sorted(tuple(sorted((int(a), table))) for a in arm)
    assert len(pairs) == e["arm_colliders"]["contact_pairs"] == len(arm) + 8
    assert e["arm_colliders"]["contact_pairs_without_arm"] == 8
    # reset: nominal pose and robosuite's Gaussian init noise (0.02 rad), other seed than export
    noise = e["arm_colliders"]["reset_noise"]
    assert noise["std"] == 0.02
    d = _init_data(m)
    fromto = np.zeros(6)
    nominal = [mujoco.mj_geomDistance(m, d, int(a), table, 1.0, fromto) for a in arm]
    exported = [e["arm_colliders"]["geoms"][mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, a)]
                ["table_clearance"] for a in arm]
    np.testing.assert_allclose(nominal, exported, atol=2e-3)  # the exporter's distance is MuJoCo's
    rng = np.random.default_rng(1)
    for dq in [np.zeros(7)] + list(rng.standard_normal((64, 7)) * noise["std"]):
        d.qpos[:] = s.spec.init_qpos
        d.qpos[s.spec.arm_qpos_adr] += dq
        mujoco.mj_forward(m, d)
        assert not _arm_contacts(m, d, set(arm))
        assert min(mujoco.mj_geomDistance(m, d, int(a), table, 1.0, fromto) for a in arm) > 0.05


def _into_table(m, spec, targets, table, joints):
    """The smallest turn of the given arm joints from the initial pose (0.1 rad grid, at least
    0.15 rad inside the joint limits) that puts one of `targets` 1 cm deep into the table, by
    C MuJoCo's contacts; None if there is none."""
    d = mujoco.MjData(m)
    adr = spec.arm_qpos_adr[list(joints)]
    lo, hi = spec.arm_jnt_range[list(joints)].T
    limited = spec.arm_jnt_limited[list(joints)]
    grid = np.round(np.arange(-2.5, 2.51, 0.1), 2)
    for deltas in sorted(itertools.product(grid, repeat=len(joints)), key=lambda x: (np.abs(x).sum(), x)):
        q = spec.init_qpos.copy()
        q[adr] += deltas
        if np.any(limited & ((q[adr] < lo + 0.15) | (q[adr] > hi - 0.15))):
            continue
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        if any(c.dist < -0.01 and (c.geom1 in targets or c.geom2 in targets) for c in d.contact[:d.ncon]):
            return q
    return None


def test_wipe_arm_link_in_table_penalises_and_terminates():
    """Arm links pushed into the table (the wrist by the shoulder alone; the elbow link by
    shoulder and elbow): C MuJoCo and MJX see arm-table contacts only, the Wipe task's arm_contact
    term fires, the reward is robosuite's -10 and the episode ends; the initial pose is safe."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from manimorph_jax.tasks import common

    s, task, arm = _wipe_arm("Kinova3")
    m, sp, mx = s.mj_model, s.spec, s.mjx_model
    table = _table(m)
    elbow = {int(g) for g in arm if m.geom_bodyid[g] == m.jnt_bodyid[sp.arm_joint_ids[3]]}
    assert len(elbow) == 1
    q_wrist = _into_table(m, sp, set(arm), table, (1,))
    q_elbow = _into_table(m, sp, elbow, table, (1, 3))
    assert q_wrist is not None and q_elbow is not None, "no joint angles put an arm link into the table"
    qs = np.stack([sp.init_qpos, q_wrist, q_elbow])
    c_hits = []
    for q in qs:
        d = mujoco.MjData(m)
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        hits = _arm_contacts(m, d, set(arm))
        assert {b for _, b in hits} <= {table}
        c_hits.append({a for a, _ in hits})
    assert not c_hits[0] and c_hits[1] and elbow <= c_hits[2]

    def run(qpos):
        dx = mjx.forward(mx, mjx.make_data(mx).replace(qpos=qpos))
        ts = common.initial_state()
        terms = task.reward_terms(mx, dx, ts)
        c = common.contacts(dx)
        return terms, task.reward(terms), task.terminated(mx, dx, ts), c.geom, common.contact_active(c)

    terms, reward, term, geom, active = jax.tree.map(
        np.asarray, jax.jit(jax.vmap(run))(jnp.asarray(qs, jnp.float32)))
    norm = task.cfg.reward_normalization_factor
    assert terms["arm_contact"][0] == 0 and not term[0] and reward[0] > 0
    np.testing.assert_array_equal(terms["arm_contact"][1:], 1.0)
    np.testing.assert_array_equal(terms["joint_limit"], 0.0)
    assert term[1:].all()
    np.testing.assert_allclose(reward[1:], -10.0 * norm, rtol=1e-6)
    for i in (1, 2):
        g = geom[i][active[i]]
        assert {int(x) for x in g.ravel() if x in set(arm)} == c_hits[i]
        assert all(table in pair for pair in g.tolist() if set(pair) & set(arm.tolist()))


_ARM_ORACLE = r"""
import sys
import mujoco
import numpy as np
import robosuite.models.robots as R

rng = np.random.default_rng(0)
out = {}


def surface(gtype, size, n=600):
    # random points on a primitive's surface (geom frame); Sawyer's colliders are primitives
    u = rng.standard_normal((n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        return size[0] * u
    if gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        r, h = size[0], size[1]
        ang = rng.uniform(0, 2 * np.pi, n)
        side = rng.uniform(0, 1, n) < h / (h + r / 2)  # area weights 4 pi r h : 2 pi r^2
        rad = np.where(side, r, r * np.sqrt(rng.uniform(0, 1, n)))
        z = np.where(side, rng.uniform(-h, h, n), np.sign(rng.uniform(-1, 1, n)) * h)
        return np.stack([rad * np.cos(ang), rad * np.sin(ang), z], -1)
    raise SystemExit(f"oracle: geom type {gtype} not handled")


for name in sys.argv[2:]:
    rm = getattr(R, name)(idn=0)
    m = rm.get_model(mode="mujoco")
    for g in rm.contact_geoms:
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        if m.geom_type[gid] == mujoco.mjtGeom.mjGEOM_MESH:
            k = m.geom_dataid[gid]
            local = m.mesh_vert[m.mesh_vertadr[k]:m.mesh_vertadr[k] + m.mesh_vertnum[k]]
        else:
            local = surface(m.geom_type[gid], m.geom_size[gid])
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.geom_quat[gid])
        pts = local @ rot.reshape(3, 3).T + m.geom_pos[gid]  # body frame
        b = m.geom_bodyid[gid]
        key = f"{name}|{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)}|{int(m.body_weldid[b] == 0)}"
        out[key] = np.concatenate([out[key], pts]) if key in out else pts
np.savez(sys.argv[1], **out)
"""


def _collider_distance(m, g, pts):
    """[P] distance of body-frame points to geom g (0 inside), g given in its body's frame."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.geom_quat[g])
    local = (pts - m.geom_pos[g]) @ rot.reshape(3, 3)
    size = m.geom_size[g]
    if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
        return np.linalg.norm(np.clip(np.abs(local) - size, 0, None), axis=1)
    half = size[1] if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0
    nearest = np.zeros_like(local)
    nearest[:, 2] = np.clip(local[:, 2], -half, half)
    return np.clip(np.linalg.norm(local - nearest, axis=1) - size[0], 0, None)


@pytest.mark.robosuite
@needs_robosuite
def test_wipe_arm_colliders_fit_robosuite_geometry(tmp_path):
    """robosuite's own link collision geometry (mesh vertices; Sawyer: primitive surfaces, sampled
    in the robosuite subprocess): >= 90 % of it lies within 1 cm of the link's collider, and the
    collider sticks out of it by less than 7 cm in any direction."""
    out = tmp_path / "arm.npz"
    res = subprocess.run([ROBOSUITE_PY, "-c", _ARM_ORACLE, str(out), *ROBOTS], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    ref = np.load(out)
    u = np.random.default_rng(0).standard_normal((500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for robot in ROBOTS:
        s, _, arm = _wipe_arm(robot)
        m = s.mj_model
        by_body = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]): int(g) for g in arm}
        links = [k for k in ref.files if k.startswith(robot + "|")]
        moving = [k.split("|")[1] for k in links if k.endswith("|0")]
        assert sorted(moving) == sorted(by_body), robot  # every moving link, nothing else
        for key in links:
            _, body, static = key.split("|")
            if static == "1":
                continue
            pts, g = ref[key], by_body[body]
            dist = _collider_distance(m, g, pts)
            assert np.mean(dist <= 0.01) >= 0.9, (robot, body, np.mean(dist <= 0.01))
            # protrusion: the collider's support beyond the points' (their convex hull's)
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, m.geom_quat[g])
            rot = rot.reshape(3, 3)
            size = m.geom_size[g]
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                support = m.geom_pos[g] @ u.T + np.abs(u @ rot) @ size
            else:
                half = size[1] if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE else 0.0
                support = m.geom_pos[g] @ u.T + half * np.abs(u @ rot[:, 2]) + size[0]
            assert np.max(support - (pts @ u.T).max(0)) < 0.07, (robot, body)


# --- errors --------------------------------------------------------------------------------


@pytest.mark.parametrize("args,needle", [
    (("Panda", "lift"), "unknown robot 'Panda'; valid: Jaco, IIWA, Kinova3, Sawyer"),
    (("Sawyer", "stack"), "unknown task 'stack'; valid: lift, door, wipe"),
    (("Sawyer", "lift", "mug"), "valid: ball, cylinder"),
    (("Sawyer", "door", "ball"), "unknown variant 'ball' for task 'door'"),
])
def test_bad_names(args, needle):
    with pytest.raises(scenes.SceneError, match=None) as e:
        scenes.load_scene(*args)
    assert needle in str(e.value) and "\n" not in str(e.value)
    assert isinstance(e.value, ValueError)


def _copy_assets(tmp_path, names=("Sawyer_Lift.xml", "manifest.json")):
    for n in names:
        shutil.copy(REPO / "assets" / n, tmp_path / n)
    return tmp_path


@pytest.mark.parametrize("damage,needle", [
    ("no_manifest", "missing manifest"),
    ("garbage_manifest", "corrupt manifest"),
    ("no_scenes_key", "corrupt manifest"),
    ("missing_xml", "missing scene file"),
    ("edited_xml", "sha256 differs"),
    ("unlisted", "valid: Sawyer_Lift"),
    ("bad_joint", "corrupt"),
])
def test_corrupt_or_missing_assets(tmp_path, damage, needle):
    root = _copy_assets(tmp_path)
    man = root / "manifest.json"
    robot = "Sawyer"
    if damage == "no_manifest":
        man.unlink()
    elif damage == "garbage_manifest":
        man.write_text("{not json")
    elif damage == "no_scenes_key":
        man.write_text(json.dumps({"format": 1}))
    elif damage == "missing_xml":
        (root / "Sawyer_Lift.xml").unlink()
    elif damage == "edited_xml":
        p = root / "Sawyer_Lift.xml"
        p.write_text(p.read_text().replace('damping="0.1"', 'damping="0.2"', 1))
    elif damage == "bad_joint":
        data = json.loads(man.read_text())
        data["scenes"]["Sawyer_Lift"]["arm_joints"][0] = "robot0_nope"
        man.write_text(json.dumps(data))
    elif damage == "unlisted":
        data = json.loads(man.read_text())
        data["scenes"] = {"Sawyer_Lift": data["scenes"]["Sawyer_Lift"]}
        man.write_text(json.dumps(data))
        robot = "IIWA"
    with pytest.raises(scenes.SceneError) as e:
        scenes.load_scene(robot, "lift", assets_dir=root)
    assert needle in str(e.value) and "\n" not in str(e.value)
