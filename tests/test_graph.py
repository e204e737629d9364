"""Morphology graph: node order, masks, context, and per-step tokens (no jit)."""

import mujoco
import numpy as np
import pytest
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax import graph as G
from manimorph_jax.layout import A_SLOT, N_MAX, ROBOTS
from manimorph_jax.scenes import load_scene


@pytest.fixture(scope="module", params=ROBOTS)
def lift(request):
    scene = load_scene(request.param, "lift")
    arm = ctl.ArmSpec.from_scene(scene)
    return scene, arm, G.build_graph(scene.mj_model, arm, np.arange(1, 5, dtype=np.float64))


def _depth(m, b):
    n = 0
    while b:
        b = int(m.body_parentid[b])
        n += 1
    return n


def test_node_order_and_masks(lift):
    scene, arm, g = lift
    m = scene.mj_model
    assert g.node_types.tolist() == [G.BASE] + [G.JOINT] * 7 + [G.HAND, G.OBJECT]
    # joint nodes are the SceneSpec's arm joints, in kinematic (depth-first) order
    assert tuple(g.node_names[1:8]) == tuple(scene.spec.arm_joint_names)
    depths = [_depth(m, int(m.jnt_bodyid[j])) for j in scene.spec.arm_joint_ids]
    assert depths == sorted(depths) and len(set(depths)) == 7
    assert g.node_names[0] == "robot0_base" and g.node_names[8] == "robot0_right_hand"
    assert g.parents.tolist() == [-1, 0, 1, 2, 3, 4, 5, 6, 7, 8]
    assert g.node_mask.tolist() == [True] * 10 + [False] * (N_MAX - 10)
    # context: node-type one-hot first, zero rows for padding, object context in its columns
    assert np.array_equal(g.context[:10, :4].argmax(1), g.node_types)
    assert np.all(g.context[10:] == 0)
    assert np.allclose(g.context[9, G.CTX_OBJ_COLS][:4], [1, 2, 3, 4])
    assert np.all(g.context[:9, G.CTX_OBJ_COLS] == 0)
    for i, j in enumerate(scene.spec.arm_joint_ids):
        row = g.context[1 + i]
        assert row[4] == 1.0  # hinge
        np.testing.assert_allclose(row[9:12], [m.dof_damping[m.jnt_dofadr[j]],
                                              m.dof_frictionloss[m.jnt_dofadr[j]],
                                              m.dof_armature[m.jnt_dofadr[j]]], rtol=1e-6)
        assert row[12] >= m.body_mass[m.jnt_bodyid[j]] * (1 - 1e-6)
        np.testing.assert_allclose(row[23], np.abs(scene.spec.arm_ctrlrange[i]).max(), rtol=1e-6)


def test_act_mask_per_control(lift):
    _, _, g = lift
    osc, jnt = g.act_mask("osc"), g.act_mask("jnt")
    assert osc.shape == jnt.shape == (N_MAX, A_SLOT)
    assert np.argwhere(osc).tolist() == [[8, s] for s in range(7)]
    assert np.argwhere(jnt).tolist() == [[n, 0] for n in range(1, 8)] + [[8, 6]]
    with pytest.raises(ValueError, match="unknown control 'ik'; valid: osc, jnt"):
        g.act_mask("ik")


def test_wipe_has_no_gripper_slot():
    scene = load_scene("Kinova3", "wipe")
    arm = ctl.ArmSpec.from_scene(scene)
    g = G.build_graph(scene.mj_model, arm)
    assert not g.has_gripper and arm.n_grip_act == 0
    assert not g.act_mask("osc")[:, 6].any() and g.act_mask("osc").sum() == 6
    assert g.act_mask("jnt").sum() == 7


def test_tokens_match_mujoco_and_padding_is_zero(lift):
    scene, arm, g = lift
    m = scene.mj_model
    rng = np.random.default_rng(0)
    d = mujoco.MjData(m)
    d.qpos[:] = scene.spec.init_qpos
    d.qpos[arm.arm_qpos] += rng.uniform(-0.5, 0.5, 7)
    d.qvel[arm.arm_dof] = rng.uniform(-1, 1, 7)
    mujoco.mj_forward(m, d)
    mx = mjx.put_model(m)
    dx = mjx.put_data(m, d)
    cs = ctl.init_controller_state(arm, dx.qpos[arm.arm_qpos]).replace(
        grip=np.full(arm.n_grip_act, 0.4))
    feats = np.linspace(-1, 1, 20)
    tok = np.asarray(G.node_tokens(g, arm, mx, dx, cs, feats))
    assert tok.shape == (N_MAX, G.F_OBS)
    assert np.all(tok[g.num_nodes:] == 0)  # padded rows carry nothing
    q, qd = d.qpos[arm.arm_qpos], d.qvel[arm.arm_dof]
    np.testing.assert_allclose(tok[1:8, 0:3], np.stack([np.cos(q), np.sin(q), qd], -1), atol=1e-5)
    assert np.all(tok[1:8, 3:] == 0) and np.all(tok[0, :3] == 0) and np.all(tok[0, 10:] == 0)
    base = scene.spec.base_body_id
    rb = d.xmat[base].reshape(3, 3)
    np.testing.assert_allclose(tok[0, 3:6], d.xpos[base], atol=1e-5)
    eef = d.site_xpos[scene.spec.eef_site_id]
    np.testing.assert_allclose(tok[8, 10:13], rb.T @ (eef - d.xpos[base]), atol=1e-5)
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, scene.spec.eef_site_id, vel, 0)
    np.testing.assert_allclose(tok[8, 19:22], rb.T @ vel[3:], atol=1e-4)  # linear, base frame
    np.testing.assert_allclose(tok[8, 22:25], rb.T @ vel[:3], atol=1e-4)  # angular
    np.testing.assert_allclose(tok[8, 29], 0.4, atol=1e-6)  # gripper ramp
    np.testing.assert_allclose(tok[9, G.OBJ_COLS][:20], feats, atol=1e-6)
    assert np.all(tok[9, :G.OBJ_COLS.start] == 0)


def test_bad_object_features_rejected(lift):
    scene, arm, g = lift
    with pytest.raises(ValueError, match="more than F_OBJ_CTX_MAX"):
        G.build_graph(scene.mj_model, arm, np.zeros(G.F_OBJ_CTX_MAX + 1))
