"""OSC_POSE / JOINT_VELOCITY / gripper controllers against robosuite itself.

Reference files tests/reference/controllers_<Robot>.npz come from tools/oracle_controllers.py
(robosuite 1.5.2 in .venv-robosuite: robosuite's own controllers on its own sim); one test runs
that tool live in a subprocess. Layers checked:
  1. formulas: robosuite's own controller inputs (M, J, qfrc_bias, poses) -> our torques;
  2. exported scene: the same states put into assets/<Robot>_Lift.xml (C MuJoCo, float64) ->
     our arm_state inputs -> torques, i.e. asset fidelity and controller together;
  3. MJX: arm_state computed by MJX on the exported scene (IIWA, whose OSC origin moves);
  4. substeps: robosuite's real env.step() replayed substep by substep (goal once per step, PID
     memory, gripper ramp, clipping).
All in float64 (jax.enable_x64); tolerance 1e-5 relative to the largest torque of the state.
"""

import os
import pathlib
import subprocess
import sys

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax.layout import ROBOTS
from manimorph_jax.scenes import load_scene

REPO = pathlib.Path(__file__).resolve().parents[1]
REF = REPO / "tests" / "reference"
RTOL = 1e-5


def _ref(robot):
    return dict(np.load(REF / f"controllers_{robot}.npz"))


def _rel_err(a, b):
    """Per state: max |a - b| / max(|b|, 1)."""
    a, b = np.asarray(a), np.asarray(b)
    return np.abs(a - b).max(-1) / np.maximum(np.abs(b).max(-1), 1.0)


@pytest.fixture(scope="module")
def x64():
    with jax.enable_x64(True):
        yield


def _state_from(z, c):
    k = lambda s: jnp.asarray(z[f"{c}_{s}"])
    return ctl.ArmState(
        q=k("arm_qpos"), qd=k("arm_qvel"), eef_pos=k("eef_pos"), eef_mat=k("eef_mat"),
        eef_vel=jnp.einsum("nij,nj->ni", k("jac"), k("arm_qvel")), base_pos=k("base_pos"),
        base_mat=k("base_mat"), base_vel=k("base_vel"), jac=k("jac"), mass=k("mass"),
        bias=k("bias"))


def _fresh(q0, grip):
    n = q0.shape[-1]
    z = jnp.zeros(n, q0.dtype)
    return ctl.ControllerState(
        q0=q0, goal_pos=jnp.zeros(3, q0.dtype), goal_ori=jnp.eye(3, dtype=q0.dtype), goal_vel=z,
        last_err=z, summed_err=z, derr_buf=jnp.zeros((ctl.JV_DERR_LEN, n), q0.dtype),
        derr_count=jnp.zeros((), jnp.int32), saturated=jnp.zeros((), bool), grip=grip)


@jax.jit
def _osc_batch(s, action, q0):
    def one(s, a):
        cs = ctl.osc_set_goal(s, _fresh(q0, jnp.zeros(0, q0.dtype)), a[:6])
        return ctl.osc_torque(s, cs)
    return jax.vmap(one)(s, action)


@jax.jit
def _jnt_batch(s, action, lo, hi):
    def one(s, a):
        cs = ctl.jv_set_goal(_fresh(s.q, jnp.zeros(0, s.q.dtype)), a[:7])
        # the oracle lifted robosuite's torque clip for this set; kp still uses the real range
        return ctl.jv_torque(s, cs, lo, hi)[1]
    return jax.vmap(one)(s, action)


def _torques(spec_lo_hi, s, z, c):
    lo, hi = spec_lo_hi
    if c == "osc":
        return _osc_batch(s, jnp.asarray(z["osc_action"]), jnp.asarray(z["osc_q0"]))
    return _jnt_batch(s, jnp.asarray(z["jnt_action"]), jnp.asarray(lo), jnp.asarray(hi))


def _arm_ranges(scene):
    r = scene.spec.arm_ctrlrange
    return r[:, 0], r[:, 1]


@pytest.mark.robosuite
@pytest.mark.parametrize("control", ["osc", "jnt"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_formulas_match_robosuite(x64, robot, control):
    z = _ref(robot)
    assert z[f"{control}_action"].shape[0] == 200
    tau = _torques(_arm_ranges(load_scene(robot, "lift")), _state_from(z, control), z, control)
    err = _rel_err(tau, z[f"{control}_tau_raw"])
    assert err.max() < RTOL, f"{robot} {control}: max rel err {err.max():.2e}"


# float32 OSC error grows with the conditioning of the task-space inertia's inverse J M^-1 J^T,
# which robosuite inverts (Sawyer's 200 states reach cond 3.1e5 near singular arm poses; the mass
# matrices stay below cond 15). Per state the tolerance is RTOL * max(1, cond / F32_COND_FREE):
# 1e-5 where cond <= 1e3 (92-97 % of the states). Measured over the 200 states per robot (session
# 10, AMD EPYC, jaxlib 0.10.2): at most 0.55 of that tolerance (Jaco, Kinova3); states with cond
# <= 1e3 within 5.5e-6; Sawyer's worst state 1.1e-4 at cond 3.1e5. A fixed 99th-percentile bound
# (session 3's test) failed on this CPU: Sawyer's three worst states lie at cond 8.6e3 to 3.1e5.
F32_COND_FREE = 1e3


def _lambda_inv_cond(z, control):
    j, m = z[f"{control}_jac"].astype(np.float64), z[f"{control}_mass"].astype(np.float64)
    return np.linalg.cond(j @ np.linalg.solve(m, np.swapaxes(j, -1, -2)))


@pytest.mark.robosuite
@pytest.mark.parametrize("control", ["osc", "jnt"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_formulas_in_float32(robot, control):
    """The trainer's dtype: JNT within 1e-5 like float64; OSC within 1e-5 on every
    well-conditioned state, the bound growing with cond(J M^-1 J^T) beyond 1e3 (float32
    rounding through the task-space solves)."""
    z = _ref(robot)
    with jax.enable_x64(False):  # also where a module-scoped x64 fixture is active
        s = jax.tree.map(lambda x: x.astype(jnp.float32), _state_from(z, control))
        tau = _torques(_arm_ranges(load_scene(robot, "lift")), s, z, control)
    assert tau.dtype == jnp.float32
    err = _rel_err(tau, z[f"{control}_tau_raw"])
    if control == "jnt":
        assert err.max() < RTOL, f"{robot} jnt float32: max rel err {err.max():.2e}"
    else:
        cond = _lambda_inv_cond(z, control)
        tol = RTOL * np.maximum(1.0, cond / F32_COND_FREE)
        worst = int(np.argmax(err / tol))
        assert (cond <= F32_COND_FREE).mean() > 0.9, f"{robot}: most states ill-conditioned"
        assert (err <= tol).all(), (f"{robot} osc float32: state {worst} rel err "
                                    f"{err[worst]:.2e} > {tol[worst]:.2e} (cond {cond[worst]:.1e})")


# ----------------------------------------------------------------- exported scene (C MuJoCo)
def _scene_inputs(scene, spec, z, c, qpos=None, qvel=None):
    """ArmState batch from the exported scene by C MuJoCo (float64) at the oracle's states."""
    m = scene.mj_model
    d = mujoco.MjData(m)
    jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, str(n))
    gq = [m.jnt_qposadr[jid(n)] for n in z["grip_joint_names"]]
    gv = [m.jnt_dofadr[jid(n)] for n in z["grip_joint_names"]]
    out = {k: [] for k in ("q", "qd", "eef_pos", "eef_mat", "eef_vel", "base_pos", "base_mat",
                           "base_vel", "jac", "mass", "bias")}
    n = len(z[f"{c}_arm_qpos"]) if qpos is None else len(qpos[0])
    for i in range(n):
        d.qpos[:] = scene.spec.init_qpos
        d.qvel[:] = 0
        if qpos is None:
            d.qpos[spec.arm_qpos], d.qvel[spec.arm_dof] = z[f"{c}_arm_qpos"][i], z[f"{c}_arm_qvel"][i]
            d.qpos[gq], d.qvel[gv] = z[f"{c}_grip_qpos"][i], z[f"{c}_grip_qvel"][i]
        else:
            d.qpos[qpos[1]], d.qvel[qvel[1]] = qpos[0][i], qvel[0][i]
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, spec.eef_site)
        bp, br = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, bp, br, spec.base_site)
        jac = np.vstack([jp, jr])[:, spec.arm_dof]
        out["q"].append(d.qpos[spec.arm_qpos].copy())
        out["qd"].append(d.qvel[spec.arm_dof].copy())
        out["eef_pos"].append(d.site_xpos[spec.eef_site].copy())
        out["eef_mat"].append(d.site_xmat[spec.eef_site].reshape(3, 3).copy())
        out["eef_vel"].append(jac @ d.qvel[spec.arm_dof])
        out["base_pos"].append(d.site_xpos[spec.base_site].copy())
        out["base_mat"].append(d.site_xmat[spec.base_site].reshape(3, 3).copy())
        out["base_vel"].append(np.vstack([bp, br]) @ d.qvel)
        out["jac"].append(jac)
        out["mass"].append(full[np.ix_(spec.arm_dof, spec.arm_dof)])
        out["bias"].append(d.qfrc_bias[spec.arm_dof].copy())
    return ctl.ArmState(**{k: jnp.asarray(np.array(v)) for k, v in out.items()})


@pytest.mark.robosuite
@pytest.mark.parametrize("control", ["osc", "jnt"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_exported_scene_torques_match_robosuite(x64, robot, control):
    z = _ref(robot)
    scene = load_scene(robot, "lift")
    spec = ctl.ArmSpec.from_scene(scene)
    assert list(z["arm_joint_names"]) == list(scene.spec.arm_joint_names)
    s = _scene_inputs(scene, spec, z, control)
    tau = _torques(_arm_ranges(scene), s, z, control)
    err = _rel_err(tau, z[f"{control}_tau_raw"])
    assert err.max() < RTOL, f"{robot} {control}: max rel err {err.max():.2e} (median {np.median(err):.1e})"
    # the clipped ctrl robosuite wrote, arm and gripper (gripper ramp from the recorded state)
    lo, hi = _arm_ranges(scene)
    np.testing.assert_allclose(np.clip(tau, lo, hi), z[f"{control}_ctrl"][:, :7],
                               atol=RTOL * np.abs(hi).max())
    if spec.n_grip_act:
        def grip(prev, a):
            cs = ctl.gripper_set_goal(spec, _fresh(jnp.zeros(7), prev), a)
            g = scene.spec.gripper_ctrlrange
            return cs.grip, ctl.gripper_ctrl(cs, jnp.asarray(g[:, 0]), jnp.asarray(g[:, 1]))
        na = 6 if control == "osc" else 7
        ramp, gctrl = jax.vmap(grip)(jnp.asarray(z[f"{control}_grip_prev"]),
                                     jnp.asarray(z[f"{control}_action"][:, na]))
        np.testing.assert_allclose(ramp, z[f"{control}_grip_next"], atol=1e-12)
        np.testing.assert_allclose(gctrl, z[f"{control}_ctrl"][:, 7:], atol=1e-12)


# ----------------------------------------------------------------- MJX arm_state
def test_mjx_arm_state_matches_robosuite(x64):
    """MJX's kinematics/inertia/bias on the exported IIWA scene (its OSC origin turns with
    joint 1) give robosuite's torques, on a few states. One jitted program of these stages
    (about 12 s to trace and compile on the 2-core CPU; eagerly, op by op, the first state
    alone took 31 s)."""
    robot, n = "IIWA", 3
    z = _ref(robot)
    scene = load_scene(robot, "lift")
    spec = ctl.ArmSpec.from_scene(scene)
    assert spec.base_dof.tolist() == [0]
    m = mjx.put_model(scene.mj_model)
    d0 = mjx.make_data(m).replace(qpos=jnp.asarray(scene.spec.init_qpos))
    jid = lambda nm: mujoco.mj_name2id(scene.mj_model, mujoco.mjtObj.mjOBJ_JOINT, str(nm))
    gq = np.array([scene.mj_model.jnt_qposadr[jid(nm)] for nm in z["grip_joint_names"]])
    gv = np.array([scene.mj_model.jnt_dofadr[jid(nm)] for nm in z["grip_joint_names"]])
    k = lambda s: np.asarray(z[f"osc_{s}"])[:n]
    stages = jax.jit(lambda d: ctl.arm_state(m, ctl.smooth_stages(m, d), spec))
    states = []
    for i in range(n):
        d = d0.replace(qpos=d0.qpos.at[spec.arm_qpos].set(k("arm_qpos")[i]).at[gq].set(k("grip_qpos")[i]),
                       qvel=d0.qvel.at[spec.arm_dof].set(k("arm_qvel")[i]).at[gv].set(k("grip_qvel")[i]))
        states.append(stages(d))
    s = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *states)
    for name in ("mass", "jac", "bias", "eef_pos", "base_vel"):
        ref = k(name)
        np.testing.assert_allclose(np.asarray(getattr(s, name)).reshape(ref.shape), ref,
                                   atol=1e-6 * max(np.abs(ref).max(), 1.0), err_msg=name)
    tau = _osc_batch(s, jnp.asarray(k("action")), jnp.asarray(z["osc_q0"]))
    err = _rel_err(tau, k("tau_raw"))
    assert err.max() < RTOL, f"max rel err {err.max():.2e}"


# ----------------------------------------------------------------- substep replay
def _replay_sequence(spec, control, s, q0, actions, lo, hi, glo, ghi):
    """Python-static replay (control and spec are static): [steps, subs] ctrl of the arm+gripper."""

    @jax.jit
    def run(s, q0, actions):
        def step(cs, xs):
            s_sub, a = xs
            na = 6 if control == "osc" else spec.n_arm
            grip_a = a[na] if spec.n_grip_act else jnp.zeros(())
            arm_a = a[:na]

            def sub(cs, x):
                s1, first = x
                cs_goal = ctl.set_goal(control, spec, s1, cs, arm_a, grip_a)
                cs = jax.tree_util.tree_map(lambda u, v: jnp.where(first, u, v), cs_goal, cs)
                if control == "osc":
                    tau = jnp.clip(ctl.osc_torque(s1, cs), lo, hi)
                else:
                    tau, _, cs = ctl.jv_torque(s1, cs, lo, hi)
                g = jnp.clip(ctl.gripper_ctrl(cs, glo, ghi), glo, ghi)
                return cs, jnp.concatenate([tau, g])

            n_sub = s_sub.q.shape[0]
            firsts = jnp.arange(n_sub) == 0
            return jax.lax.scan(sub, cs, (s_sub, firsts))

        cs0 = ctl.init_controller_state(spec, q0)
        _, ctrl = jax.lax.scan(step, cs0, (s, actions))
        return ctrl

    return run(s, q0, actions)


@pytest.mark.robosuite
@pytest.mark.parametrize("control", ["osc", "jnt"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_env_step_substeps_match_robosuite(x64, robot, control):
    """robosuite's env.step(), recorded at each of its 3 x 25 substeps, replayed: same ctrl."""
    z = _ref(robot)
    scene = load_scene(robot, "lift")
    spec = ctl.ArmSpec.from_scene(scene)
    m = scene.mj_model
    names = [str(n) for n in z["robot_joint_names"]]
    jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    qa = np.array([m.jnt_qposadr[j] for j in jid])
    va = np.array([m.jnt_dofadr[j] for j in jid])
    qpos = z[f"seq_{control}_qpos"]  # [steps, subs, nj]
    steps, subs = qpos.shape[:2]
    flat = _scene_inputs(scene, spec, z, control, qpos=(qpos.reshape(steps * subs, -1), qa),
                         qvel=(z[f"seq_{control}_qvel"].reshape(steps * subs, -1), va))
    s = jax.tree_util.tree_map(lambda x: x.reshape((steps, subs) + x.shape[1:]), flat)
    lo, hi = (jnp.asarray(x) for x in _arm_ranges(scene))
    g = scene.spec.gripper_ctrlrange
    ctrl = _replay_sequence(spec, control, s, jnp.asarray(z[f"seq_{control}_q0"]),
                            jnp.asarray(z[f"seq_{control}_actions"]), lo, hi,
                            jnp.asarray(g[:, 0]), jnp.asarray(g[:, 1]))
    ref = z[f"seq_{control}_ctrl"]
    err = _rel_err(np.asarray(ctrl).reshape(steps * subs, -1), ref.reshape(steps * subs, -1))
    # robosuite quirk: on the first substep after a reset its controller reuses M, J and the eef
    # pose cached while resetting (Controller.update skips while new_update is False), and that
    # cache was filled before robot.reset moved the gripper to its init qpos. Only that one
    # substep differs (by the gripper's effect on the arm inertia): checked loosely.
    assert err[0] < 1e-3, f"{robot} {control}: first substep rel err {err[0]:.2e}"
    assert err[1:].max() < RTOL, f"{robot} {control}: max rel err {err[1:].max():.2e} at {np.argmax(err[1:]) + 1}"


# ----------------------------------------------------------------- live oracle
@pytest.mark.robosuite
def test_live_oracle_subprocess(x64, tmp_path):
    """Runs tools/oracle_controllers.py in the robosuite venv now, on fresh random states."""
    py = os.environ.get("MANIMORPH_ROBOSUITE_PYTHON", str(REPO / ".venv-robosuite" / "bin" / "python"))
    if not pathlib.Path(py).exists():
        pytest.fail(f"robosuite python {py} not found; run `make venv-robosuite`")
    cmd = [py, str(REPO / "tools" / "oracle_controllers.py"), "--robots", "Sawyer", "--n", "6",
           "--seed", "1234", "--no-seq", "--out", str(tmp_path)]
    res = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=240)
    assert res.returncode == 0, res.stderr[-2000:]
    z = dict(np.load(tmp_path / "controllers_Sawyer.npz"))
    scene = load_scene("Sawyer", "lift")
    spec = ctl.ArmSpec.from_scene(scene)
    for control in ("osc", "jnt"):
        s = _scene_inputs(scene, spec, z, control)
        tau = _torques(_arm_ranges(scene), s, z, control)
        err = _rel_err(tau, z[f"{control}_tau_raw"])
        assert err.max() < RTOL, f"live {control}: max rel err {err.max():.2e}"


def test_bad_names_rejected():
    m = load_scene("Sawyer", "lift").mj_model
    with pytest.raises(ValueError, match="unknown gripper 'Claw'; valid: "):
        ctl.ArmSpec.from_mj_model(m, "Sawyer", gripper_type="Claw")
    with pytest.raises(ValueError, match="unknown robot 'Panda'; valid: Jaco, IIWA, Kinova3, Sawyer"):
        ctl.ArmSpec.from_mj_model(m, "Panda")
    with pytest.raises(ValueError, match="unknown control 'ik'; valid: osc, jnt"):
        ctl.set_goal("ik", None, None, None, None, None)
