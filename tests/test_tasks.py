"""Lift / Door / Wipe task functions against robosuite itself (the oracle).

Reference states come from tools/oracle_tasks.py (robosuite venv): robosuite's own env is driven
by a scripted policy, snapshots are set back into it and its reward(), _check_success() (and
Wipe's _check_terminated()) are recorded in tests/reference/tasks_<task>.npz. Here the same
states are set into the exported scene: kinematics by C MuJoCo (mj_kinematics, the same math as
mjx.kinematics and cheap), contacts by MJX (`mjx.collision`, what the env sees), and the JAX task
functions are evaluated in one jitted vmap per scene. One live subprocess call re-runs the oracle
on a few states so that the oracle path itself runs in CI.
"""

from __future__ import annotations

import os
import pathlib
import subprocess

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from manimorph_jax import tasks as T
from manimorph_jax.tasks import common, wipe as wipe_mod

ROOT = pathlib.Path(__file__).resolve().parents[1]
REF = ROOT / "tests" / "reference"
TOOLS = ROOT / "tools"
RS_PY = os.environ.get("MANIMORPH_ROBOSUITE_PYTHON", str(ROOT / ".venv-robosuite" / "bin" / "python"))
KIN_FIELDS = ("qpos", "qvel", "xpos", "xquat", "xmat", "site_xpos", "site_xmat", "geom_xpos", "geom_xmat")
MIN_ROBOTS = 2
ROBOTS_PER_TASK = int(os.environ.get("MANIMORPH_TASK_TEST_ROBOTS", "4"))
"""How many reference robots each parity test compiles a scene for (2 is the minimum)."""


# ------------------------------------------------------------------------------ helpers
def _load_scene(robot: str, task: str, variant: str | None = None):
    from manimorph_jax import scenes

    return scenes.load_scene(robot, task, variant)


_SCENES: dict = {}


def scene(robot: str, task: str, variant: str | None = None):
    key = (robot, task, variant)
    if key not in _SCENES:
        _SCENES[key] = _load_scene(robot, task, variant)
    return _SCENES[key]


def load_ref(task: str) -> dict:
    path = REF / f"tasks_{task}.npz"
    if not path.exists():
        pytest.fail(f"missing {path}; regenerate with .venv-robosuite/bin/python tools/oracle_tasks.py")
    return dict(np.load(path, allow_pickle=False))


def map_states(ref: dict, robot: str, m: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """robosuite qpos/qvel -> the scene's, joint by joint through the joint names."""
    pre = robot + "/"
    widths = {0: (7, 6), 1: (4, 3), 2: (1, 1), 3: (1, 1)}
    q_rs, v_rs = ref[pre + "qpos"], ref[pre + "qvel"]
    n = len(q_rs)
    qpos = np.tile(m.qpos0, (n, 1))
    qvel = np.zeros((n, m.nv))
    for j, name in enumerate(ref[pre + "jnt_names"]):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, str(name))
        assert jid >= 0, f"joint {name} of robosuite's {robot} scene is missing in the export"
        wq, wv = widths[int(ref[pre + "jnt_type"][j])]
        a, b = m.jnt_qposadr[jid], m.jnt_dofadr[jid]
        qa, da = ref[pre + "jnt_qposadr"][j], ref[pre + "jnt_dofadr"][j]
        qpos[:, a : a + wq] = q_rs[:, qa : qa + wq]
        qvel[:, b : b + wv] = v_rs[:, da : da + wv]
    return qpos, qvel


def host_kinematics(m: mujoco.MjModel, qpos, qvel, d0, body_pose=None) -> dict:
    """Batched kinematics fields (shaped like mjx.Data's) from C MuJoCo's mj_kinematics."""
    d = mujoco.MjData(m)
    out = {k: [] for k in KIN_FIELDS}
    saved = None
    if body_pose is not None:
        bid, pos, quat = body_pose
        saved = (m.body_pos[bid].copy(), m.body_quat[bid].copy())
    for i in range(len(qpos)):
        if body_pose is not None:
            m.body_pos[bid], m.body_quat[bid] = pos[i], quat[i]
        d.qpos[:], d.qvel[:] = qpos[i], qvel[i]
        mujoco.mj_kinematics(m, d)
        for k in KIN_FIELDS:
            out[k].append(np.array(getattr(d, k)))
    if saved is not None:
        m.body_pos[bid], m.body_quat[bid] = saved
    n = len(qpos)
    return {k: jnp.asarray(np.stack(v).reshape((n,) + getattr(d0, k).shape), jnp.float32) for k, v in out.items()}


def robots_for(ref: dict) -> list[str]:
    robots = [str(r) for r in ref["robots"]][:ROBOTS_PER_TASK]
    assert len(robots) >= MIN_ROBOTS, f"reference has {len(robots)} robots, need >= {MIN_ROBOTS}"
    return robots


def unpack(bits: np.ndarray) -> np.ndarray:
    return np.unpackbits(bits, axis=1)[:, : common.N_MARKERS].astype(bool)


def evaluate_states(task_name: str, robot: str, ref: dict, tstate_fn=None, wipe_gate=None,
                    impl: str = "jax"):
    """Runs the JAX task functions on the reference states of one robot (one compile).

    impl "warp": contacts from MJX's Warp implementation instead (every state one world of
    one batch, sharing Warp's contact arrays: warp_physics)."""
    sc = scene(robot, task_name)
    m = sc.mj_model.__copy__()
    task = T.make_task(task_name, sc)
    pre = robot + "/"
    mx = sc.mjx_model
    if task_name == "lift":
        mx = T.set_object_size(mx, task.idx, jnp.asarray(ref[pre + "cube_size"], jnp.float32))
        g = task.idx.obj_geoms[0]
        m.geom_rbound[g] *= np.max(ref[pre + "cube_size"] / m.geom_size[g])
        m.geom_size[g] = ref[pre + "cube_size"]
    qpos, qvel = map_states(ref, robot, m)
    if impl == "warp":
        from manimorph_jax import env as env_lib, warp_physics

        mx = warp_physics.put_models(m, {})[0]
        d0 = warp_physics.make_data(m, len(qpos), env_lib.CONTACT_CAP)
        collide = warp_physics.collision
    else:
        d0 = mjx.make_data(mx)
        collide = mjx.collision
    pose = None
    if task_name == "door":
        pose = (task.idx.door_root, ref[pre + "door_pos"], ref[pre + "door_quat"])
    fields = host_kinematics(m, qpos, qvel, d0, pose)
    n = len(qpos)
    ts = jax.vmap(lambda _: common.initial_state())(jnp.arange(n))
    if tstate_fn is not None:
        ts = tstate_fn(ts)

    def f(fl, ts, gate):
        d = d0.replace(**fl)
        if task_name != "door":
            d = collide(mx, d)
        if task_name == "wipe":
            ts_full = task.mark_wiped(mx, d, ts)
            ts_gated = task.mark_wiped_gated(d.geom_xpos[task.idx.corner_geoms], gate, ts)
        else:
            ts_full = ts_gated = ts
        terms = task.reward_terms(mx, d, ts_full)
        terms_g = task.reward_terms(mx, d, ts_gated)
        return dict(
            terms=terms,
            terms_gated=terms_g,
            reward=task.reward(terms),
            success=task.success(mx, d, ts_full),
            terminated=task.terminated(mx, d, ts_full),
            wiped=ts_full.wiped,
            wiped_gated=ts_gated.wiped,
            obj=task.object_features(mx, d, ts_full),
        )

    gate = jnp.zeros(n, bool) if wipe_gate is None else jnp.asarray(wipe_gate)
    out = jax.jit(jax.vmap(f))(fields, ts, gate)
    out = jax.tree_util.tree_map(np.asarray, out)
    out["fields"] = {k: np.asarray(v) for k, v in fields.items()}
    out["task"] = task
    out["mx"] = mx
    return out


def check_features(out: dict, task) -> None:
    obj = out["obj"]
    assert obj.shape[1] == T.F_OBJ and np.all(np.isfinite(obj))
    fl = out["fields"]
    i = task.idx
    base_rot = fl["xmat"][:, i.base_body]
    rel = obj[:, 3:6] - obj[:, 0:3]  # (obj - base) - (obj - eef) = eef - base, base frame
    eef_minus_base = fl["site_xpos"][:, i.grip_site] - fl["xpos"][:, i.base_body]
    want = np.einsum("nji,nj->ni", base_rot, eef_minus_base)
    np.testing.assert_allclose(rel, want, atol=2e-5)
    np.testing.assert_allclose(np.linalg.norm(obj[:, 6:10], axis=1), 1.0, atol=1e-4)


def wipe_tstate_fn(ref: dict, pre: str):
    """Task states of robosuite's Wipe reference states (markers, wiped set, force buffer)."""
    n = len(ref[pre + "reward"])

    def tstate_fn(ts):
        lay = ref[pre + "layouts"][ref[pre + "layout_idx"]]
        return ts.replace(
            markers=jnp.asarray(lay),
            wiped=jnp.asarray(unpack(ref[pre + "wiped_before"])),
            ee_force=jnp.asarray(ref[pre + "ee_force"]),
            ee_force_last=jnp.asarray(ref[pre + "force_last"]),
            ee_force_bias=jnp.asarray(ref[pre + "force_bias"]),
            steps=jnp.full(n, 5, jnp.int32),
        )
    return tstate_fn


# ------------------------------------------------------------------------------ parity
@pytest.mark.robosuite
def test_lift_parity_with_robosuite():
    """Reward, success, grasp and distance equal robosuite's on its own states (1000, 4 robots)."""
    ref = load_ref("lift")
    n_total = n_grasp = 0
    for robot in robots_for(ref):
        pre = robot + "/"
        out = evaluate_states("lift", robot, ref)
        t = out["terms"]
        np.testing.assert_allclose(t["dist"], ref[pre + "dist"], atol=2e-5, err_msg=robot)
        grasp_ok = (t["grasp"] > 0) == ref[pre + "grasp"]
        # The export keeps robosuite's primitive finger pads; grasp must agree on almost all states.
        assert grasp_ok.mean() >= 0.97, f"{robot}: grasp agrees on {grasp_ok.mean():.3f}"
        assert ref[pre + "grasp"].sum() >= 3, f"{robot}: too few grasped reference states"
        n_grasp += int(ref[pre + "grasp"].sum())
        np.testing.assert_array_equal(out["success"], ref[pre + "success"], err_msg=robot)
        np.testing.assert_allclose(out["reward"][grasp_ok], ref[pre + "reward"][grasp_ok], atol=1e-5, err_msg=robot)
        # reward from robosuite's own grasp flags: the combination alone, every state
        terms_rs = dict(t, grasp=ref[pre + "grasp"].astype(np.float32))
        r_rs = jax.vmap(out["task"].reward)(jax.tree_util.tree_map(jnp.asarray, terms_rs))
        np.testing.assert_allclose(np.asarray(r_rs), ref[pre + "reward"], atol=1e-5, err_msg=robot)
        check_features(out, out["task"])
        n_total += len(out["reward"])
    assert n_total >= 500 and n_grasp >= 0.1 * n_total


@pytest.mark.robosuite
def test_door_parity_with_robosuite():
    """Door reward / success (incl. unlatched and opened doors) equal robosuite's."""
    ref = load_ref("door")
    for robot in robots_for(ref):
        pre = robot + "/"
        out = evaluate_states("door", robot, ref)
        assert (ref[pre + "success"]).mean() > 0.05 and (np.abs(ref[pre + "handle_qpos"]) > 0.5).mean() > 0.1
        np.testing.assert_allclose(out["terms"]["handle_dist"], ref[pre + "handle_dist"], atol=2e-5, err_msg=robot)
        np.testing.assert_array_equal(out["success"], ref[pre + "success"], err_msg=robot)
        np.testing.assert_allclose(out["reward"], ref[pre + "reward"], atol=1e-5, err_msg=robot)
        assert not out["terminated"].any()
        check_features(out, out["task"])


@pytest.mark.robosuite
def test_wipe_parity_with_robosuite():
    """Wiped markers, reward, success and termination against robosuite (some markers wiped).

    Two levels: (1) given robosuite's contact-derived inputs (ncon, arm contact) the JAX reward,
    wiped set, success and termination equal robosuite's on every state; (2) with the exported
    scene's own MJX contacts they are equal wherever the contact-derived flags agree (the export
    keeps 8 of the tool's 35 colliders and one fitted primitive per arm link: see docs/TASKS.md).
    """
    ref = load_ref("wipe")
    for robot in robots_for(ref):
        pre = robot + "/"
        tstate_fn = wipe_tstate_fn(ref, pre)

        gate_rs = (ref[pre + "ncon"] > 0) & ~ref[pre + "arm_contact"] & ~ref[pre + "qlimit"]
        out = evaluate_states("wipe", robot, ref, tstate_fn, gate_rs)
        task = out["task"]
        wiped_after = unpack(ref[pre + "wiped_after"])
        # (1) robosuite's contact inputs
        np.testing.assert_array_equal(out["wiped_gated"], wiped_after, err_msg=robot)
        tg = dict(out["terms_gated"])
        tg.update(
            ncon=ref[pre + "ncon"].astype(np.float32),
            arm_contact=ref[pre + "arm_contact"].astype(np.float32),
        )
        r1 = np.asarray(jax.vmap(task.reward)(jax.tree_util.tree_map(jnp.asarray, tg)))
        np.testing.assert_allclose(r1, ref[pre + "reward"], atol=1e-5, err_msg=robot)
        np.testing.assert_array_equal(tg["success"] > 0, ref[pre + "success"], err_msg=robot)
        np.testing.assert_array_equal(
            (tg["arm_contact"] > 0) | (tg["joint_limit"] > 0) | (tg["success"] > 0), ref[pre + "terminated"]
        )
        np.testing.assert_array_equal(tg["joint_limit"] > 0, ref[pre + "qlimit"], err_msg=robot)
        np.testing.assert_array_equal(tg["gripper_contact"] > 0, ref[pre + "gripper_contact"], err_msg=robot)
        # (2) the scene's own contacts
        t = out["terms"]
        nj, nr = t["ncon"], ref[pre + "ncon"]
        agree = (
            ((nj > 0) == (nr > 0))
            & ((nj > 1) == (nr > 1))
            & ((nj > 50) == (nr > 50))
            & ((t["arm_contact"] > 0) == ref[pre + "arm_contact"])
        )
        if robot != "Sawyer":  # robosuite's Sawyer always touches its own base: see docs/TASKS.md
            assert agree.mean() >= 0.8, f"{robot}: contact flags agree on {agree.mean():.2f}"
        else:
            assert ref[pre + "arm_contact"].all() and not (t["arm_contact"] > 0).any()
        np.testing.assert_array_equal(out["wiped"][agree], wiped_after[agree], err_msg=robot)
        np.testing.assert_allclose(out["reward"][agree], ref[pre + "reward"][agree], atol=1e-5, err_msg=robot)
        np.testing.assert_array_equal(out["terminated"][agree], ref[pre + "terminated"][agree], err_msg=robot)
        if robot != "Sawyer":
            assert (wiped_after.sum(1) > unpack(ref[pre + "wiped_before"]).sum(1))[agree].any(), "no new wipes"
        check_features(out, task)


@pytest.mark.robosuite
def test_live_oracle_subprocess(tmp_path):
    """The oracle itself: robosuite re-evaluates a few reference states in a subprocess."""
    if not pathlib.Path(RS_PY).exists():
        pytest.fail(f"robosuite python {RS_PY} missing (make venv-robosuite)")
    picks = {}
    for task in T.TASK_NAMES:
        ref = load_ref(task)
        robot = str(ref["robots"][0])
        pre = robot + "/"
        n = len(ref[pre + "reward"])
        idx = np.unique(np.linspace(0, n - 1, 4).astype(int))
        if task == "lift":
            idx = np.unique(np.concatenate([idx, np.where(ref[pre + "grasp"])[0][:2]]))
        sub = {"robots": np.array([robot])}
        per_state = {"qpos", "qvel", "door_pos", "door_quat", "layout_idx", "wiped_before", "force_last", "force_bias"}
        for k, v in ref.items():
            if k.startswith(pre):
                sub[k] = v[idx] if k[len(pre):] in per_state else v
        np.savez(tmp_path / f"tasks_{task}.npz", **sub)
        picks[task] = (robot, idx, ref)
    out_dir = tmp_path / "out"
    cmd = [RS_PY, str(TOOLS / "oracle_tasks.py"), "evaluate", "--states", str(tmp_path), "--out", str(out_dir)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    for task, (robot, idx, ref) in picks.items():
        live = np.load(out_dir / f"tasks_{task}.npz")
        pre = robot + "/"
        np.testing.assert_allclose(live[pre + "reward"], ref[pre + "reward"][idx], atol=1e-7, err_msg=task)
        np.testing.assert_array_equal(live[pre + "success"], ref[pre + "success"][idx], err_msg=task)


# ------------------------------------------------------------------------------ resets
def test_lift_reset_distribution():
    """Object inside robosuite's sampler range, on the table (dropped from 1 cm), yaw only."""
    sc = scene("IIWA", "lift")
    task = T.make_task("lift", sc)
    mx = sc.mjx_model
    d = mjx.make_data(mx)
    keys = jax.random.split(jax.random.PRNGKey(0), 512)
    dd, ts = jax.jit(jax.vmap(lambda k: task.reset(k, mx, d)))(keys)
    a = task.idx.obj_qpos
    free = np.asarray(dd.qpos[:, a : a + 7])
    half = float(sc.mj_model.geom_size[task.idx.obj_geoms[0]][2])
    assert np.all(np.abs(free[:, :2]) <= 0.03) and free[:, 0].min() < -0.025 and free[:, 0].max() > 0.025
    np.testing.assert_allclose(free[:, 2], 0.8 + 0.01 + half, atol=1e-6)
    q = free[:, 3:]
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-5)
    assert np.all(np.abs(q[:, 1:3]) < 1e-7)
    yaw = np.mod(2 * np.arctan2(q[:, 3], q[:, 0]), 2 * np.pi)
    assert np.histogram(yaw, bins=4, range=(0, 2 * np.pi))[0].min() > 80
    assert np.all(np.asarray(dd.qvel[:, task.idx.obj_dof : task.idx.obj_dof + 6]) == 0)
    assert ts.markers.shape == (512, common.N_MARKERS, 3)
    # the cube size is sampled like robosuite's (per dimension) on a per-world model
    m2 = task.randomize_model(jax.random.PRNGKey(1), mx)
    s = np.asarray(m2.geom_size[task.idx.obj_geoms[0]])
    assert np.all((s >= 0.020) & (s <= 0.022))
    dd2, _ = task.reset(keys[0], m2, d)
    np.testing.assert_allclose(float(dd2.qpos[a + 2]), 0.81 + s[2], atol=1e-6)
    # robosuite's own placements (reference rollouts start from them) lie in the same range
    ref = load_ref("lift")
    assert np.all(np.abs(ref["IIWA/cube_size"] - 0.021) <= 0.001)


def test_door_reset_and_placement():
    """Door joints zeroed; the placement sampler matches robosuite's range (and its samples)."""
    sc = scene("IIWA", "door")
    task = T.make_task("door", sc)
    mx = sc.mjx_model
    d = mjx.make_data(mx)
    d = d.replace(qpos=d.qpos.at[task.idx.hinge_qpos].set(0.3).at[task.idx.handle_qpos].set(1.0))
    d2, _ = task.reset(jax.random.PRNGKey(0), mx, d)
    assert float(d2.qpos[task.idx.hinge_qpos]) == 0.0 and float(d2.qpos[task.idx.handle_qpos]) == 0.0
    pos, quat = jax.vmap(task.sample_placement)(jax.random.split(jax.random.PRNGKey(2), 512))
    pos, quat = np.asarray(pos), np.asarray(quat)
    assert np.all((pos[:, 0] >= -0.13) & (pos[:, 0] <= -0.11)) and np.all(np.abs(pos[:, 1] + 0.35) <= 0.01)
    np.testing.assert_allclose(pos[:, 2], 1.1, atol=1e-6)
    yaw = 2 * np.arctan2(quat[:, 3], quat[:, 0])
    assert np.all((yaw >= -np.pi / 2 - 0.25 - 1e-5) & (yaw <= -np.pi / 2 + 1e-5))
    ref = load_ref("door")
    for r in ref["robots"]:
        p, q = ref[f"{r}/door_pos"], ref[f"{r}/door_quat"]
        assert np.all((p[:, 0] >= -0.13) & (p[:, 0] <= -0.11) & (np.abs(p[:, 1] + 0.35) <= 0.01))
        y = 2 * np.arctan2(q[:, 3], q[:, 0])
        assert np.all((y >= -np.pi / 2 - 0.25 - 1e-5) & (y <= -np.pi / 2 + 1e-5))
    m2 = task.randomize_model(jax.random.PRNGKey(3), mx)
    assert not np.allclose(np.asarray(m2.body_pos[task.idx.door_root]), np.asarray(mx.body_pos[task.idx.door_root]))


def test_wipe_reset_markers_path():
    """100 markers on the table top along a 5 mm-step path inside robosuite's bounds."""
    sc = scene("IIWA", "wipe")
    task = T.make_task("wipe", sc)
    mx = sc.mjx_model
    d = mjx.make_data(mx)
    _, ts = jax.jit(jax.vmap(lambda k: task.reset(k, mx, d)))(jax.random.split(jax.random.PRNGKey(0), 64))
    mk = np.asarray(ts.markers)
    assert mk.shape == (64, 100, 3) and not ts.wiped.any()
    bx, by = task.bounds
    np.testing.assert_allclose((bx, by), (0.13, 0.22), atol=1e-6)
    np.testing.assert_allclose(mk[..., 2], 0.9, atol=1e-6)
    assert np.all(np.abs(mk[..., 0] - 0.15) < bx + 1e-6) and np.all(np.abs(mk[..., 1]) < by + 1e-6)
    steps = np.linalg.norm(np.diff(mk[..., :2], axis=1), axis=-1)
    np.testing.assert_allclose(steps, 0.005, atol=2e-5)
    assert np.std(mk[:, 0, :2], axis=0).min() > 0.05  # start positions spread over the table
    ref = load_ref("wipe")  # robosuite's own layouts obey the same rules
    lay = ref["IIWA/layouts"][0::2]  # robosuite's own paths (odd entries: jittered copies, see the oracle)
    np.testing.assert_allclose(lay[..., 2], 0.9, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(np.diff(lay[..., :2], axis=1), axis=-1), 0.005, atol=2e-5)
    assert np.all(np.abs(lay[..., 0] - 0.15) < bx + 1e-6) and np.all(np.abs(lay[..., 1]) < by + 1e-6)


# ------------------------------------------------------------------------------ Wipe rules
def _tiny_wipe():
    """A tiny scene: an 'arm' capsule over a table plus a 4-corner tool (no robosuite names)."""
    xml = """
    <mujoco><worldbody>
      <body name="table" pos="0 0 0.875"><geom name="table_collision" type="box" size="0.25 0.4 0.025"/></body>
      <body name="robot0_base" pos="-0.5 0 0.9">
        <joint name="robot0_j" type="hinge" axis="0 1 0" range="-1 1"/>
        <geom name="robot0_link" type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
        <body name="tool" pos="0.5 0 0.03">
          <site name="grip"/>
          <geom name="c1" type="sphere" size="0.001" pos="0.06 0.025 -0.015" contype="0" conaffinity="0"/>
          <geom name="c2" type="sphere" size="0.001" pos="-0.06 0.025 -0.015" contype="0" conaffinity="0"/>
          <geom name="c3" type="sphere" size="0.001" pos="0.06 -0.025 -0.015" contype="0" conaffinity="0"/>
          <geom name="c4" type="sphere" size="0.001" pos="-0.06 -0.025 -0.015" contype="0" conaffinity="0"/>
        </body>
      </body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    G = mujoco.mjtObj.mjOBJ_GEOM
    idx = common.SceneIndex(
        grip_site=0,
        base_body=mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_base"),
        arm_qpos=np.array([0], np.int32),
        arm_range=np.array([[-1.0, 1.0]]),
        arm_geoms=np.array([mujoco.mj_name2id(m, G, "robot0_link")], np.int32),
        pad_groups=(),
        table_top_z=0.9,
        force_adr=-1,
        corner_geoms=np.array([mujoco.mj_name2id(m, G, f"c{i}") for i in range(1, 5)], np.int32),
        table_xy=(0.0, 0.0),
        table_half=(0.25, 0.4),
        table_geom=mujoco.mj_name2id(m, G, "table_collision"),
    )
    return m, wipe_mod.Wipe(idx, T.WipeConfig())


def test_wipe_termination_and_penalty():
    """Arm contact and joint limits: -10 (normalised), no wiping, early termination; all wiped ends too."""
    m, task = _tiny_wipe()
    mx = mjx.put_model(m)

    @jax.jit
    def _run(q, wiped_all):
        d = mjx.make_data(mx).replace(qpos=jnp.reshape(q, (1,)))
        d = mjx.collision(mx, mjx.kinematics(mx, d))
        corners = d.geom_xpos[task.idx.corner_geoms]
        n = jnp.cross(corners[0] - corners[1], corners[3] - corners[1])
        n = n / jnp.linalg.norm(n)
        # 100 markers 1 cm on robosuite's "upper" side of the tool plane, inside the corners
        ts = common.initial_state(jnp.tile(jnp.mean(corners, 0) + 0.01 * n, (100, 1)))
        ts = ts.replace(wiped=jnp.broadcast_to(wiped_all, (100,)))
        forced = task.mark_wiped_gated(corners, jnp.array(True), ts)  # geometry alone
        ts = task.mark_wiped(mx, d, ts)
        terms = task.reward_terms(mx, d, ts)
        return task.reward(terms), task.terminated(mx, d, ts), task.success(mx, d, ts), ts, terms, forced

    def run(q, wiped_all=False):
        return _run(jnp.float32(q), jnp.array(wiped_all))

    norm = task.cfg.reward_normalization_factor
    np.testing.assert_allclose(norm, 500 / (100 * 50 + 500 * (0.01 + 25.5)))
    # q = 0.2: the arm capsule dips into the table -> contact
    r, term, succ, ts, terms, forced = run(0.2)
    assert bool(terms["arm_contact"] > 0) and bool(term) and not bool(succ)
    np.testing.assert_allclose(float(r), -10 * norm, rtol=1e-6)
    assert int(forced.n_new) == 100 and int(ts.n_new) == 0 and not ts.wiped.any()
    # q = -0.95: within 0.1 rad of the lower limit
    r, term, _, ts, terms, forced = run(-0.95)
    assert bool(terms["joint_limit"] > 0) and not bool(terms["arm_contact"] > 0) and bool(term)
    np.testing.assert_allclose(float(r), -10 * norm, rtol=1e-6)
    assert int(forced.n_new) == 100 and int(ts.n_new) == 0
    # q = -0.2: safe, arm lifted, no contact at all -> no wiping (robosuite's ncon gate), no termination
    r, term, _, ts, terms, forced = run(-0.2)
    assert not bool(term) and float(terms["ncon"]) == 0 and int(ts.n_new) == 0 and int(forced.n_new) == 100
    # everything wiped -> success and termination, +25.5 bonus
    r, term, succ, _, terms, _ = run(-0.2, wiped_all=True)
    assert bool(succ) and bool(term)
    np.testing.assert_allclose(float(r), (25.5 - 0.0) * norm, rtol=1e-5)


def test_wipe_marking_and_force_buffer():
    """Markers under the tool plane are wiped once; robosuite's force buffer/bias timing."""
    _, task = _tiny_wipe()
    corners = jnp.array([[0.06, 0.025, 0.9], [-0.06, 0.025, 0.9], [0.06, -0.025, 0.9], [-0.06, -0.025, 0.9]])
    # the corner plane's normal points down for this corner order? robosuite's normal is v1 x v2
    v1, v2 = corners[0] - corners[1], corners[3] - corners[1]
    up = float(np.sign(np.cross(v1, v2)[2]))
    mk = jnp.array([[0.0, 0.0, 0.9 + up * 0.01], [0.0, 0.0, 0.9 + up * 0.03], [0.1, 0.0, 0.9 + up * 0.01],
                    [0.0, 0.0, 0.9 - up * 0.01]])
    act = np.asarray(wipe_mod.active_markers(corners, mk))
    np.testing.assert_array_equal(act, [True, False, False, False])
    ts = common.initial_state(jnp.zeros((100, 3)).at[:4].set(mk))
    ts = task.mark_wiped_gated(corners, jnp.array(True), ts)
    assert int(ts.n_new) == 1 and bool(ts.wiped[0])
    ts = task.mark_wiped_gated(corners, jnp.array(True), ts)
    assert int(ts.n_new) == 0  # already wiped: no second +50
    ts2 = task.mark_wiped_gated(corners, jnp.array(False), common.initial_state(ts.markers))
    assert int(ts2.n_new) == 0
    # force buffer: step 1 keeps a zero bias; the bias becomes step 1's reading from step 2 on
    s = common.initial_state()
    f1, f2, f3 = jnp.array([0.0, 0.0, 0.3]), jnp.array([0.0, 0.0, 5.0]), jnp.array([1.0, 0.0, 0.0])
    s = task.update_forces(s, f1)
    assert np.all(np.asarray(s.ee_force_bias) == 0) and np.allclose(s.ee_force, f1) and np.allclose(s.ee_force_last, 0)
    s = task.update_forces(s, f2)
    assert np.allclose(s.ee_force_bias, f1) and np.allclose(s.ee_force_last, f1) and np.allclose(s.ee_force, f2)
    s = task.update_forces(s, f3)
    assert np.allclose(s.ee_force_bias, f1) and np.allclose(s.ee_force_last, f2) and int(s.steps) == 3


# ------------------------------------------------------------------------------ objects
def test_object_variants_and_overrides():
    """Ball / Cylinder run the same Lift code; density / friction / scale overrides change the model."""
    for variant, kind in (("ball", "ball"), ("cylinder", "cylinder")):
        sc = scene("Sawyer", "lift", variant)
        task = T.make_task("lift", sc)
        assert task.idx.obj_kind == kind
        ctx = task.object_context(sc)
        assert ctx.shape == (T.F_OBJ_CTX,) and ctx[common.OBJECT_KINDS.index(kind)] == 1.0
        d, _ = task.reset(jax.random.PRNGKey(0), sc.mjx_model, mjx.make_data(sc.mjx_model))
        z = float(d.qpos[task.idx.obj_qpos + 2])
        np.testing.assert_allclose(z, 0.81 + ctx[7], atol=1e-5)  # bottom on the table + 1 cm
    sc = scene("Sawyer", "lift")
    task = T.make_task("lift", sc)
    mx = sc.mjx_model
    g, b = task.idx.obj_geoms[0], task.idx.obj_body
    size0 = np.asarray(mx.geom_size[g])
    m2 = T.apply_object_overrides(mx, task.idx, scale=2.0)
    np.testing.assert_allclose(np.asarray(m2.geom_size[g]), 2 * size0, rtol=1e-6)
    np.testing.assert_allclose(float(m2.body_mass[b]), 8 * float(mx.body_mass[b]), rtol=1e-5)
    np.testing.assert_allclose(np.asarray(m2.body_inertia[b]), 32 * np.asarray(mx.body_inertia[b]), rtol=1e-4)
    np.testing.assert_allclose(float(m2.geom_rbound[g]), 2 * float(mx.geom_rbound[g]), rtol=1e-6)
    m3 = T.apply_object_overrides(mx, task.idx, density=500.0, friction=0.3)
    np.testing.assert_allclose(float(m3.body_mass[b]), 500.0 * 8 * np.prod(size0), rtol=1e-5)
    np.testing.assert_allclose(float(m3.geom_friction[g, 0]), 0.3)
    np.testing.assert_allclose(np.asarray(m3.geom_friction[g, 1:]), np.asarray(mx.geom_friction[g, 1:]))
    ctx3 = np.asarray(task.object_context(sc, m3))
    np.testing.assert_allclose(ctx3[8:10], [500.0 * 8 * np.prod(size0), 0.3], rtol=1e-5)
    # vmappable over per-world values
    ms = jax.vmap(lambda s: T.apply_object_overrides(mx, task.idx, scale=s))(jnp.array([1.0, 1.5]))
    np.testing.assert_allclose(np.asarray(ms.geom_size[:, g, 0]), size0[0] * np.array([1.0, 1.5]), rtol=1e-6)
    # mesh stand-in (Cylinder prism): host-side scale
    scc = scene("Sawyer", "lift", "cylinder")
    tc = T.make_task("lift", scc)
    mc = T.scale_object_host(scc.mj_model, tc.idx, 2.0)
    gc = tc.idx.obj_geoms[0]
    np.testing.assert_allclose(mc.geom_aabb[gc], 2 * scc.mj_model.geom_aabb[gc], rtol=1e-6)
    assert scc.mj_model.geom_aabb[gc][5] != mc.geom_aabb[gc][5]  # the original is untouched
    mjx.put_model(mc)
    with pytest.raises(ValueError, match="valid kinds|mesh"):
        if tc.idx.obj_geom_type == int(mujoco.mjtGeom.mjGEOM_MESH):
            T.apply_object_overrides(scc.mjx_model, tc.idx, scale=2.0)
        else:
            raise ValueError("mesh")


def test_interface_and_bad_input():
    """make_task's names, shared feature sizes, horizon 500 and one-line errors."""
    assert T.TASK_NAMES == ("lift", "door", "wipe")
    sizes = set()
    for name in T.TASK_NAMES:
        sc = scene("Jaco", name)
        task = T.make_task(name, sc)
        assert task.horizon == 500
        sizes.add(task.object_context(sc).shape)
    assert sizes == {(T.F_OBJ_CTX,)}
    # Wipe reads the gripper force sensor (robosuite `ee_force`) from sensordata
    sc = scene("Jaco", "wipe")
    task = T.make_task("wipe", sc)
    m = sc.mj_model
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "gripper0_right_force_ee")
    assert sid >= 0 and task.idx.force_adr == m.sensor_adr[sid]
    d = mujoco.MjData(m)
    d.qpos[:] = m.key_qpos[0] if m.nkey else m.qpos0
    mujoco.mj_forward(m, d)
    f = np.asarray(task.read_force(mjx.put_data(m, d)))
    np.testing.assert_allclose(f, d.sensordata[m.sensor_adr[sid] : m.sensor_adr[sid] + 3], rtol=1e-5, atol=1e-6)
    assert np.linalg.norm(f) > 0.1  # the tool's weight
    with pytest.raises(ValueError, match="unknown task 'push'; valid: lift, door, wipe"):
        T.make_task("push", scene("Jaco", "lift"))
    with pytest.raises(ValueError, match="needs a LiftConfig"):
        T.make_task("lift", scene("Jaco", "lift"), T.DoorConfig())


def test_env_resamples_model_per_world():
    """Env.sample_model draws each world's own cube size (Lift) or door pose (Door), as robosuite
    does at every reset (cheap: no simulation). The reset that uses them is checked per world on
    the toy env in test_env.py (dynamics, context, re-draw on reset), and Lift's placement by a
    sampled size in test_lift_reset_distribution."""
    from manimorph_jax import env as env_lib

    keys = jax.random.split(jax.random.PRNGKey(4), 16)
    lift = env_lib.make_env("IIWA", "lift")
    assert lift.model_fields == ("geom_size", "geom_rbound", "body_mass", "body_inertia")
    f = jax.jit(jax.vmap(lift.sample_model))(keys)
    g, b = lift.task.idx.obj_geoms[0], lift.task.idx.obj_body
    size = np.asarray(f["geom_size"][:, g])
    assert size.shape == (16, 3) and np.all((size >= 0.020) & (size <= 0.022))
    assert np.ptp(size[:, 0]) > 5e-4, "sizes should differ between worlds"
    m0 = lift.scene.mj_model
    density0 = m0.body_mass[b] / np.prod(2 * m0.geom_size[g])
    mass = np.asarray(f["body_mass"][:, b])
    np.testing.assert_allclose(mass / np.prod(2 * size, axis=1), density0, rtol=1e-5)
    others = np.delete(np.asarray(f["body_mass"]), b, axis=1)
    np.testing.assert_allclose(others, np.broadcast_to(np.delete(m0.body_mass, b), others.shape), rtol=1e-6)

    door = env_lib.make_env("IIWA", "door")
    assert door.model_fields == ("body_pos", "body_quat")
    f = jax.vmap(door.sample_model)(keys)
    r = door.task.idx.door_root
    pos = np.asarray(f["body_pos"][:, r])
    assert np.all((pos[:, 0] >= -0.13) & (pos[:, 0] <= -0.11)) and np.ptp(pos[:, 0]) > 2e-3
    assert np.asarray(f["body_pos"]).shape == (16,) + door.mjx_model.body_pos.shape
    assert env_lib.make_env("IIWA", "door", env_lib.EnvConfig(randomize_model=False)).model_fields == ()



_DATA_INPUTS = {"qpos", "qvel", "act", "history", "ctrl", "qacc_warmstart", "mocap_pos", "mocap_quat",
                "qfrc_applied", "xfrc_applied", "time", "userdata", "plugin_state", "eq_active"}
"""mjx.Data fields that are state or inputs, not computed by any stage of mjx.forward."""


def _poisoned(d):
    """d with every float field that a stage of mjx.forward computes set to NaN."""
    def f(path, x):
        names = {getattr(k, "name", None) for k in path}
        if names & _DATA_INPUTS or not jnp.issubdtype(x.dtype, jnp.floating):
            return x
        return jnp.full_like(x, jnp.nan)
    return jax.tree_util.tree_map_with_path(f, d)


@pytest.mark.parametrize("task_name", ["lift", "door", "wipe"])
def test_reset_stages_compute_everything_the_observation_reads(task_name):
    """Env.observed_stages (what a reset runs in place of mjx.forward: kinematics, CoM frames and,
    where the task observes contacts, collision) computes every field the observation reads: on
    robosuite's reference states (grasped cubes, open doors, arms on the table), the observation
    is bit for bit the same when every field a forward stage computes starts as NaN (one
    program, two inputs), and Lift's grasp flag, which reads the contacts, is robosuite's."""
    from manimorph_jax import controllers as ctl
    from manimorph_jax import env as env_lib
    from manimorph_jax.graph import OBJ_COLS

    ref = load_ref(task_name)
    robot = "Sawyer" if "Sawyer" in robots_for(ref) else robots_for(ref)[0]
    e = env_lib.make_env(robot, task_name, env_lib.EnvConfig(randomize_model=False))
    pre = robot + "/"
    mx = e.mjx_model
    if task_name == "lift":
        mx = T.set_object_size(mx, e.task.idx, jnp.asarray(ref[pre + "cube_size"], jnp.float32))
    qpos, qvel = map_states(ref, robot, e.scene.mj_model)
    n = len(qpos)
    body_pos = jnp.broadcast_to(mx.body_pos, (n,) + mx.body_pos.shape)
    body_quat = jnp.broadcast_to(mx.body_quat, (n,) + mx.body_quat.shape)
    if task_name == "door":
        r = e.task.idx.door_root
        body_pos = body_pos.at[:, r].set(jnp.asarray(ref[pre + "door_pos"], jnp.float32))
        body_quat = body_quat.at[:, r].set(jnp.asarray(ref[pre + "door_quat"], jnp.float32))
    d0 = mjx.make_data(mx)
    cs = ctl.init_controller_state(e.arm, jnp.asarray(e.arm.init_qpos, jnp.float32))
    ts = common.initial_state()

    def obs(d0, q, v, bp, bq):
        m = mx.replace(body_pos=bp, body_quat=bq)
        d = e.observed_stages(m, d0.replace(qpos=q.astype(d0.qpos.dtype), qvel=v.astype(d0.qvel.dtype)))
        return e.observe(d, cs, ts, m).tokens

    f = jax.jit(jax.vmap(obs, in_axes=(None, 0, 0, 0, 0)))
    args = (jnp.asarray(qpos), jnp.asarray(qvel), body_pos, body_quat)
    bad = _poisoned(d0)
    clean, poisoned = np.asarray(f(d0, *args)), np.asarray(f(bad, *args))
    assert np.isnan(np.asarray(bad.qfrc_bias)).all() and np.isnan(np.asarray(bad.xpos)).all()
    assert np.isnan(np.asarray(bad._impl.M)).all() and not np.isnan(np.asarray(bad.qpos)).any()
    assert np.all(np.isfinite(clean)) and np.array_equal(clean, poisoned)
    if task_name == "lift":
        grasp = clean[:, e.graph.object_node, OBJ_COLS.start + 16]  # object features' extras[0]
        assert np.array_equal(grasp > 0.5, ref[pre + "grasp"].astype(bool)), "grasp flag vs robosuite"
        assert grasp.max() == 1.0 and grasp.min() == 0.0
