"""Env and multi-env: auto-reset, truncation vs termination, NaN guard, action routing, padding,
no recompilation, and robosuite's 1 s reaching trajectory on an exported scene.

Most tests run a tiny inline 7-joint arm (robosuite's naming, no contacts, no joint limits, so
no constraint rows and a small compile) with a local "reach"
task stub so that compiles stay small; one test compiles the full Sawyer_Lift scene with the real
Lift task and compares the grip-site trajectory with robosuite's (tests/reference/).
"""

import dataclasses
import pathlib

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax import env as env_lib
from manimorph_jax import multi_env as menv
from manimorph_jax.graph import F_CTX, F_OBS
from manimorph_jax.layout import A_SLOT, N_MAX

REF = pathlib.Path(__file__).resolve().parents[1] / "tests" / "reference"

ARM_XML = """
<mujoco model="toy">
  <option timestep="0.002" integrator="Euler"/>
  <default><geom contype="0" conaffinity="0" density="500"/><joint damping="0.5" armature="0.05"/></default>
  <worldbody>
    <body name="robot0_base" pos="0 0 0.5">
      <site name="robot0_right_center"/>
      <geom type="cylinder" size="0.06 0.03"/>
      <body name="robot0_l1"><joint name="robot0_j1" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.15" size="0.04"/>
        <body name="robot0_l2" pos="0 0 0.15"><joint name="robot0_j2" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.2" size="0.035"/>
          <body name="robot0_l3" pos="0 0 0.2"><joint name="robot0_j3" axis="0 0 1"/>
            <geom type="capsule" fromto="0 0 0 0 0 0.15" size="0.03"/>
            <body name="robot0_l4" pos="0 0 0.15"><joint name="robot0_j4" axis="0 1 0"/>
              <geom type="capsule" fromto="0 0 0 0 0 0.15" size="0.03"/>
              <body name="robot0_l5" pos="0 0 0.15"><joint name="robot0_j5" axis="0 0 1"/>
                <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.025"/>
                <body name="robot0_l6" pos="0 0 0.1"><joint name="robot0_j6" axis="0 1 0"/>
                  <geom type="capsule" fromto="0 0 0 0 0 0.08" size="0.025"/>
                  <body name="robot0_l7" pos="0 0 0.08"><joint name="robot0_j7" axis="0 0 1"/>
                    <geom type="box" size="0.02 0.02 0.02"/>
                    <body name="robot0_right_hand" pos="0 0 0.04">
                      <geom type="box" size="0.03 0.05 0.01"/>
                      <site name="gripper0_right_grip_site" pos="0 0 0.08"/>
                      <body name="gripper0_right_l_finger" pos="0 0.02 0.04">
                        <joint name="gripper0_right_l" type="slide" axis="0 1 0"/>
                        <geom type="box" size="0.005 0.005 0.03"/>
                      </body>
                      <body name="gripper0_right_r_finger" pos="0 -0.02 0.04">
                        <joint name="gripper0_right_r" type="slide" axis="0 1 0"/>
                        <geom type="box" size="0.005 0.005 0.03"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="robot0_m1" joint="robot0_j1" ctrlrange="-40 40"/>
    <motor name="robot0_m2" joint="robot0_j2" ctrlrange="-40 40"/>
    <motor name="robot0_m3" joint="robot0_j3" ctrlrange="-20 20"/>
    <motor name="robot0_m4" joint="robot0_j4" ctrlrange="-20 20"/>
    <motor name="robot0_m5" joint="robot0_j5" ctrlrange="-10 10"/>
    <motor name="robot0_m6" joint="robot0_j6" ctrlrange="-10 10"/>
    <motor name="robot0_m7" joint="robot0_j7" ctrlrange="-5 5"/>
    <position name="gripper0_right_r" joint="gripper0_right_r" kp="200" ctrlrange="-0.02 0.01"/>
    <position name="gripper0_right_l" joint="gripper0_right_l" kp="200" ctrlrange="-0.01 0.02"/>
  </actuator>
</mujoco>
"""
INIT = (0.0, 0.5, 0.0, 1.2, 0.0, 0.6, 0.0)


@dataclasses.dataclass(frozen=True)
class ToyScene:
    mj_model: mujoco.MjModel
    mjx_model: mjx.Model
    arm_spec: ctl.ArmSpec


def toy_scene():
    m = mujoco.MjModel.from_xml_string(ARM_XML)
    spec = ctl.ArmSpec.from_mj_model(m, "toy", gripper_type="RethinkGripper", init_qpos=INIT)
    return ToyScene(m, mjx.put_model(m), spec)


class ReachTask:
    """Test-only stand-in for a manimorph_jax.tasks task: reach a fixed point.

    terminate_at: episode terminates (done) when its step counter reaches this value.
    """

    horizon = 500

    def __init__(self, scene, target=(0.3, 0.0, 1.0), terminate_at=10**9, task_id=0,
                 mass_scale=None):
        self.site = scene.arm_spec.eef_site
        self.target = np.asarray(target, np.float32)
        self.terminate_at = terminate_at
        self.task_id = task_id
        self.mass_scale = mass_scale  # (lo, hi): every reset scales the link masses (per world)
        self.model_fields = ("body_mass",) if mass_scale else ()
        self.model_changes_context = bool(mass_scale)  # the context reports the world's mass

    def randomize_model(self, key, m):
        s = jax.random.uniform(key, (), minval=self.mass_scale[0], maxval=self.mass_scale[1])
        return m.replace(body_mass=m.body_mass * s)

    def reset(self, key, m, d):
        return d, {"t": jnp.zeros((), jnp.int32), "goal": jnp.asarray(self.target)
                   + 0.01 * jax.random.normal(key, (3,))}

    def after_step(self, m, d, ts):
        return {**ts, "t": ts["t"] + 1}

    def reward_terms(self, m, d, ts):
        dist = jnp.linalg.norm(d.site_xpos[self.site] - ts["goal"])
        return {"dist": dist, "reach": 1.0 - jnp.tanh(10.0 * dist)}

    def reward(self, terms):
        return terms["reach"]

    def success(self, m, d, ts):
        return self.reward_terms(m, d, ts)["dist"] < 0.05

    def terminated(self, m, d, ts):
        return ts["t"] >= self.terminate_at

    def object_features(self, m, d, ts):
        return jnp.concatenate([ts["goal"] - d.site_xpos[self.site], ts["goal"]])

    def object_context(self, scene, m=None):
        if m is None:
            return np.array([0.05, 1.0])
        return jnp.stack([jnp.asarray(0.05), m.body_mass[1]])


N_SUB = 3
B_OSC, B_JNT = 3, 3


@pytest.fixture(scope="module")
def toy():
    """One MultiEnv of two toy groups, compiled once for every toy test:
    group 0 OSC, 3 worlds, horizon 5, never terminates (truncation);
    group 1 JNT, 3 worlds, horizon 6, task terminates at its 3rd step (termination), link masses
    re-sampled per world at every reset (a per-world model)."""
    scene = toy_scene()
    envs = {
        "osc": env_lib.Env(scene, ReachTask(scene, task_id=0),
                           env_lib.EnvConfig(control="osc", n_substeps=N_SUB, horizon=5)),
        "jnt": env_lib.Env(scene, ReachTask(scene, terminate_at=3, task_id=2, mass_scale=(0.5, 2.0)),
                           env_lib.EnvConfig(control="jnt", n_substeps=N_SUB, horizon=6)),
    }
    me = menv.MultiEnv([menv.Group(envs["osc"], B_OSC), menv.Group(envs["jnt"], B_JNT)])
    traces = [0]

    def f(s, a):
        traces[0] += 1  # runs only while tracing
        return me.step(s, a)

    return scene, envs, me, jax.jit(f), jax.jit(me.reset), traces


def _zeros(b=B_OSC + B_JNT):
    return jnp.zeros((b, N_MAX, A_SLOT), jnp.float32)


def test_reset_obs_layout(toy):
    scene, envs, me, step, reset, _ = toy
    s = reset(jax.random.PRNGKey(0))
    assert me.batch == 6 and me.offsets == (0, 3, 6)
    assert s.obs.tokens.shape == (6, N_MAX, F_OBS) and s.obs.context.shape == (6, N_MAX, F_CTX)
    assert s.obs.node_mask[0].tolist() == [True] * 10 + [False] * 2
    assert s.obs.task_id.tolist() == [0, 0, 0, 2, 2, 2]
    assert s.obs.act_mask[:, :, 0].sum(1).tolist() == [1, 1, 1, 7, 7, 7]  # OSC hand vs JNT joints
    assert np.all(np.asarray(s.obs.tokens)[:, 10:] == 0)
    q = np.asarray(s.groups[0].data.qpos)[:, scene.arm_spec.arm_qpos]
    assert np.all(np.abs(q - INIT) < 0.1) and np.std(q[:, 1]) > 0  # robosuite's init noise
    assert np.all(np.isfinite(np.asarray(s.obs.tokens)))


def test_truncation_vs_termination_and_auto_reset(toy):
    _, envs, me, step, reset, traces = toy
    s = reset(jax.random.PRNGKey(1))
    log = []
    for t in range(1, 8):
        s = step(s, _zeros())
        log.append((s.done.tolist(), s.truncation.tolist(), s.info["steps"].tolist()))
        ended = np.asarray(s.done | s.truncation)
        fin, now = np.asarray(s.info["final_obs"].tokens), np.asarray(s.obs.tokens)
        for w in range(6):  # after an auto-reset obs is the new episode's, final_obs the old one's
            assert np.allclose(fin[w], now[w]) != ended[w]
        assert np.all(np.asarray(s.info["episode_return"])[ended] == 0)
    osc = [(d[0], tr[0], n[0]) for d, tr, n in log]
    jnt = [(d[3], tr[3], n[3]) for d, tr, n in log]
    # OSC: horizon 5 -> truncation (not done) at step 5, counter restarts
    assert osc[3] == (False, False, 4) and osc[4] == (False, True, 0) and osc[5] == (False, False, 1)
    # JNT: the task terminates at step 3 -> done (not truncation), every 3 steps
    assert jnt[1] == (False, False, 2) and jnt[2] == (True, False, 0) and jnt[5] == (True, False, 0)
    assert not any(tr[3] for _, tr, _ in log)


def test_nan_guard_resets_only_that_world(toy):
    _, envs, me, step, reset, _ = toy
    s = step(reset(jax.random.PRNGKey(3)), _zeros())
    g0 = s.groups[0]
    bad = s.replace(groups=(g0.replace(data=g0.data.replace(qvel=g0.data.qvel.at[1].set(jnp.nan))),
                            s.groups[1]))
    out = step(bad, _zeros())
    for g in out.groups:
        assert np.all(np.isfinite(np.asarray(g.data.qpos)))
    assert np.all(np.isfinite(np.asarray(out.obs.tokens))) and np.all(np.isfinite(np.asarray(out.reward)))
    assert out.metrics["env/nan_reset"].tolist() == [0.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    assert out.info["steps"].tolist()[:3] == [2, 0, 2] and out.done.tolist()[:3] == [False, True, False]
    ref = step(s, _zeros())  # the other worlds are unaffected
    np.testing.assert_allclose(out.groups[0].data.qpos[0], ref.groups[0].data.qpos[0])
    np.testing.assert_allclose(out.groups[1].data.qpos, ref.groups[1].data.qpos)


def test_step_from_a_reset_pool(toy):
    """Env.step(state, action, fresh) (ppo's reset pool): the worlds that end start from `fresh`,
    the others are untouched; given the resets that the step itself would draw
    (env.fresh_key), the result is the in-step reset's."""
    _, envs, me, step, reset, _ = toy
    s = reset(jax.random.PRNGKey(4))
    for _ in range(4):  # OSC worlds (horizon 5) truncate at the next step, JNT ones run on
        s = step(s, _zeros())
    ref = step(s, _zeros())
    ended = np.asarray(ref.done | ref.truncation)
    assert ended.tolist() == [True] * 3 + [False] * 3
    pool_step = jax.jit(me.step)
    own = jax.jit(lambda s: me.from_groups([jax.vmap(g.env.reset)(jax.vmap(env_lib.fresh_key)(gs))
                                            for g, gs in zip(me.groups, s.groups)]))(s)
    same = pool_step(s, _zeros(), own)
    for x, y in zip(jax.tree.leaves(ref), jax.tree.leaves(same)):  # two programs: float rounding
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=2e-5, atol=1e-6)
    other = reset(jax.random.PRNGKey(5))
    out = pool_step(s, _zeros(), other)
    for a, b, w in ((out.obs.tokens, other.obs.tokens, ended), (out.obs.tokens, ref.obs.tokens, ~ended),
                    (out.info["final_obs"].tokens, ref.info["final_obs"].tokens, slice(None))):
        np.testing.assert_allclose(np.asarray(a)[w], np.asarray(b)[w], rtol=2e-5, atol=1e-6)
    q_new = np.asarray(out.groups[0].data.qpos)
    assert np.allclose(q_new, np.asarray(other.groups[0].data.qpos))  # the ended group's worlds
    assert not np.allclose(q_new, np.asarray(ref.groups[0].data.qpos))
    np.testing.assert_array_equal(np.asarray(out.groups[0].info["key"]),
                                  np.asarray(other.groups[0].info["key"]))


def test_batch_step_resets_only_on_steps_where_a_world_ends(toy):
    """env.batch_step without `fresh` computes its resets under a batch-level lax.cond: the same
    States as Env.step's reset of every world (vmapped) on a step where no world of the group
    ends and on one where some do, and a step program that holds the branch."""
    _, envs, me, step, reset, _ = toy
    s = reset(jax.random.PRNGKey(6))
    g, gs = me.groups[1], s.groups[1]  # JNT: terminates at its 3rd step
    a = jnp.zeros((g.batch, N_MAX, A_SLOT), jnp.float32)
    per_world = jax.jit(jax.vmap(g.env.for_batch(g.batch).step))  # a reset inside every world
    branched = jax.jit(lambda s, a: env_lib.batch_step(g.env, s, a))
    ends = []
    for _ in range(3):
        ref, out = per_world(gs, a), branched(gs, a)
        ends.append(bool(np.any(np.asarray(ref.done | ref.truncation))))
        for x, y in zip(jax.tree.leaves(ref), jax.tree.leaves(out)):
            np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=2e-5, atol=1e-6)
        gs = out
    assert ends == [False, False, True]
    conds = [str(jax.make_jaxpr(f)(gs, a)).count("cond[") for f in (per_world, branched)]
    assert conds[1] == conds[0] + 1  # the batch-level branch (the controller has its own)


def test_action_slots_route_to_actuators(toy):
    scene, envs, me, step, reset, _ = toy
    s = reset(jax.random.PRNGKey(4))
    g = envs["jnt"].graph
    a = np.zeros((6, N_MAX, A_SLOT), np.float32)
    a[0, g.hand_node, 2] = 1.0  # OSC world 0: +z
    for k, node in enumerate(g.joint_nodes):
        a[3, node, 0] = 0.1 * (k + 1)  # JNT world 3: joint k gets goal 0.05 (k + 1)
    a[4, g.hand_node, 6] = 1.0  # JNT world 4: close the gripper
    # worlds 2 (OSC) and 5 (JNT): garbage in every masked slot must change nothing
    rng = np.random.default_rng(0)
    a[2] = np.where(envs["osc"].act_mask, 0.0, rng.uniform(-1, 1, (N_MAX, A_SLOT)))
    a[5] = np.where(envs["jnt"].act_mask, 0.0, rng.uniform(-1, 1, (N_MAX, A_SLOT)))
    out = step(s, jnp.asarray(a))
    zero = step(s, _zeros())
    cj, cz = out.groups[1].info["ctrl"], zero.groups[1].info["ctrl"]
    np.testing.assert_allclose(cj.goal_vel[0], 0.05 * np.arange(1, 8), atol=1e-6)
    np.testing.assert_allclose(cj.goal_vel[1:], 0.0)
    np.testing.assert_allclose(cj.grip[1], [0.2, -0.2])  # Rethink: dir (1, -1) x 0.2
    np.testing.assert_allclose(np.asarray(cj.grip)[[0, 2]], 0.0)
    lo, hi = scene.mj_model.actuator_ctrlrange[scene.arm_spec.grip_act].T
    np.testing.assert_allclose(out.groups[1].data.ctrl[1, scene.arm_spec.grip_act],
                               (hi + lo) / 2 + (hi - lo) / 2 * np.array([0.2, -0.2]), atol=1e-6)
    co, czo = out.groups[0].info["ctrl"], zero.groups[0].info["ctrl"]
    np.testing.assert_allclose(co.goal_pos[0] - czo.goal_pos[0], [0, 0, 0.05], atol=1e-5)
    np.testing.assert_allclose(co.goal_pos[1:], czo.goal_pos[1:], atol=1e-6)
    np.testing.assert_array_equal(out.groups[0].data.qpos[2], zero.groups[0].data.qpos[2])
    np.testing.assert_array_equal(out.groups[1].data.qpos[2], zero.groups[1].data.qpos[2])


def test_no_recompilation_and_metrics(toy):
    _, envs, me, step, reset, traces = toy
    s = step(reset(jax.random.PRNGKey(6)), _zeros())
    n = traces[0]
    for i in range(7):  # crosses auto-resets of both groups
        s = step(s, jax.random.uniform(jax.random.PRNGKey(i), (6, N_MAX, A_SLOT), minval=-1, maxval=1))
    assert traces[0] == n == 1
    assert set(s.metrics) >= {"reward/dist", "reward/reach", "env/success", "env/nan_reset"}
    assert all(v.shape == (6,) for v in s.metrics.values())
    with pytest.raises(ValueError, match="action has shape"):
        me.step(s, jnp.zeros((4, N_MAX, A_SLOT)))


def test_per_world_model_drives_dynamics_and_is_resampled_on_reset(toy):
    scene, envs, me, step, reset, traces = toy
    s = reset(jax.random.PRNGKey(3))
    assert s.groups[0].info["model"] == {}
    mass = np.asarray(s.groups[1].info["model"]["body_mass"])  # [3 worlds, nbody]
    assert mass.shape == (B_JNT, scene.mj_model.nbody)
    assert np.ptp(mass[:, 1]) > 1e-3, "each world draws its own masses"
    # The object node's context reports each world's own model (like Lift's sampled cube).
    from manimorph_jax.graph import CTX_OBJ_COLS
    g1 = envs["jnt"].graph
    ctx = np.asarray(s.groups[1].obs.context[:, g1.object_node, CTX_OBJ_COLS.start + 1])
    np.testing.assert_allclose(ctx, mass[:, 1], rtol=1e-6)
    ctx0 = np.asarray(s.groups[0].obs.context[:, envs["osc"].graph.object_node, CTX_OBJ_COLS.start + 1])
    np.testing.assert_array_equal(ctx0, 1.0)
    # Two worlds in the same state but with different masses move differently under the same
    # action; with the same masses they move identically.
    def copy_world0(g, with_model):
        info = dict(g.info)
        tree = {"data": g.data, "ctrl": g.info["ctrl"], "tstate": g.info["tstate"]}
        if with_model:
            tree["model"] = g.info["model"]
        tree = jax.tree_util.tree_map(lambda x: x.at[1].set(x[0]), tree)
        info.update(ctrl=tree["ctrl"], tstate=tree["tstate"], model=tree.get("model", g.info["model"]))
        return g.replace(data=tree["data"], info=info)

    action = jnp.zeros((me.batch, N_MAX, A_SLOT)).at[:, :, 0].set(0.8)
    for with_model, same in ((False, False), (True, True)):
        g1 = copy_world0(s.groups[1], with_model)
        s1 = step(s.replace(groups=(s.groups[0], g1)), action)
        q = np.asarray(s1.groups[1].data.qpos)
        assert np.allclose(q[0], q[1], atol=1e-7) == same, (with_model, np.abs(q[0] - q[1]).max())
    # The fields persist while the episode runs and are re-drawn when it ends (step 3 terminates).
    s1 = step(s, action)
    np.testing.assert_array_equal(np.asarray(s1.groups[1].info["model"]["body_mass"]), mass)
    s3 = step(step(s1, action), action)
    assert bool(np.all(np.asarray(s3.groups[1].done)))
    assert not np.allclose(np.asarray(s3.groups[1].info["model"]["body_mass"]), mass)


def test_group_worlds_share_context_except_the_object_row(toy):
    """What ppo.morphology_groups assumes of a group (train.MjxEnv.groups_share_context): its
    worlds' context, node mask and task id are the same except the object node's context row,
    which a per-world model (Lift's sampled cube, here the sampled masses) may change."""
    _, envs, _, _, reset, _ = toy
    s = reset(jax.random.PRNGKey(4))
    for gs, env in zip(s.groups, (envs["osc"], envs["jnt"])):
        others = np.delete(np.asarray(gs.obs.context), env.graph.object_node, axis=1)
        np.testing.assert_array_equal(others, np.broadcast_to(others[:1], others.shape))
        for x in (gs.obs.node_mask, gs.obs.task_id):
            np.testing.assert_array_equal(np.asarray(x), np.broadcast_to(np.asarray(x)[:1], x.shape))
    obj_rows = np.asarray(s.groups[1].obs.context[:, envs["jnt"].graph.object_node])
    assert np.ptp(obj_rows, axis=0).max() > 1e-3  # the exception is real in this group


def test_bad_config_rejected():
    with pytest.raises(ValueError, match="unknown control 'ik'; valid: osc, jnt"):
        env_lib.EnvConfig(control="ik")
    with pytest.raises(ValueError, match="unknown group set 'multi_xyz'; valid: multi_osc, multi_jnt"):
        menv.groups_for("multi_xyz", 12)
    gs = menv.groups_for("multi_osc", 8192)
    assert len(gs) == 12 and sum(g.batch for g in gs) == 8192 and {g.control for g in gs} == {"osc"}
    with pytest.raises(ValueError, match="ls_iterations must be >= 1"):
        env_lib.EnvConfig(ls_iterations=0)


def test_solver_caps_override_the_scene():
    scene = toy_scene()
    e = env_lib.Env(scene, ReachTask(scene), env_lib.EnvConfig(solver_iterations=4, ls_iterations=6))
    assert (e.mjx_model.opt.iterations, e.mjx_model.opt.ls_iterations) == (4, 6)
    e = env_lib.Env(scene, ReachTask(scene), env_lib.EnvConfig(solver_iterations=4))
    assert (e.mjx_model.opt.iterations, e.mjx_model.opt.ls_iterations) == (4, env_lib.SOLVER_CAPS[1])
    e = env_lib.Env(scene, ReachTask(scene), env_lib.EnvConfig(solver_iterations=None, ls_iterations=None))
    assert (e.mjx_model.opt.iterations, e.mjx_model.opt.ls_iterations) == (
        scene.mj_model.opt.iterations, scene.mj_model.opt.ls_iterations)
    assert float(e.mjx_model.opt.tolerance) == pytest.approx(env_lib.SOLVER_TOLERANCE)  # tolerance: default
    e = env_lib.Env(scene, ReachTask(scene), env_lib.EnvConfig(
        solver_iterations=None, ls_iterations=None, solver_tolerance=None))
    assert float(e.mjx_model.opt.tolerance) == pytest.approx(scene.mj_model.opt.tolerance)
    assert env_lib.parse_tolerance("scene") is None and env_lib.parse_tolerance("1e-5") == 1e-5
    for bad in ("0", "-1e-6", "x", "nan"):
        with pytest.raises(ValueError, match="bad tolerance"):
            env_lib.parse_tolerance(bad)
    with pytest.raises(ValueError, match="solver_tolerance must be > 0"):
        env_lib.EnvConfig(solver_tolerance=0.0)
    assert e.mjx_model is scene.mjx_model  # no override: the scene's model itself
    e = env_lib.Env(scene, ReachTask(scene))
    assert (e.mjx_model.opt.iterations, e.mjx_model.opt.ls_iterations) == env_lib.SOLVER_CAPS


# ------------------------------------------------------------------ full scene vs robosuite
def _trajectory_error(robot: str, control: str, impl: str = "jax") -> tuple[float, float]:
    """(robosuite's farthest grip-site excursion, our max deviation from its path), in metres.

    The recorded robosuite start state and its 1 s of actions (20 env steps) run through the
    controller and physics of one jitted scan (no task, no auto-reset: one compile); the grip
    site is read by C MuJoCo FK from the qpos after every step, as the reference was recorded.
    The start state is qpos/qvel alone: every substep recomputes the stages from them (and the
    warm start stays zero), so an mjx.forward first would change no step's result (checked
    bitwise on both robots) and cost a second full-scene compile (20-30 s on the 2-core CPU).
    """
    from manimorph_jax.scenes import load_scene
    from manimorph_jax.tasks import make_task

    z = dict(np.load(REF / f"controllers_{robot}.npz"))
    scene = load_scene(robot, "lift")
    e = env_lib.Env(scene, make_task("lift", scene), env_lib.EnvConfig(control=control, impl=impl))
    m = scene.mj_model
    jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, str(n)) for n in z["robot_joint_names"]]
    qa = np.array([m.jnt_qposadr[j] for j in jid])
    va = np.array([m.jnt_dofadr[j] for j in jid])
    d = e._data0  # one world (impl "warp": Warp's data of a batch of 1)
    qpos = jnp.asarray(e._init_qpos, d.qpos.dtype).at[qa].set(z[f"traj_{control}_qpos0"])
    d = d.replace(qpos=qpos, qvel=d.qvel.at[va].set(z[f"traj_{control}_qvel0"]))
    cs = ctl.init_controller_state(e.arm, jnp.asarray(z[f"traj_{control}_q0"], jnp.float32))
    actions = jnp.stack([e.native_to_padded(jnp.asarray(a, jnp.float32)) for a in z[f"traj_{control}_actions"]])

    @jax.jit
    def run(d, cs, actions):
        def body(carry, a):
            d, cs = carry
            arm_a, grip_a = e.split_action(a)
            d, cs = ctl.control_step(control, e.mjx_model, e.arm, d, cs, arm_a, grip_a,
                                     e.cfg.n_substeps, m_free=e.free_model)
            return (d, cs), d.qpos
        return jax.lax.scan(body, (d, cs), actions)[1]

    qpos_path = np.concatenate([np.asarray(d.qpos)[None], np.asarray(run(d, cs, actions))])
    scratch = mujoco.MjData(m)
    eef = []
    for q in qpos_path:
        scratch.qpos[:] = q
        mujoco.mj_kinematics(m, scratch)
        eef.append(scratch.site_xpos[e.arm.eef_site].copy())
    ref = z[f"traj_{control}_eef"]
    err = np.linalg.norm(np.array(eef) - ref, axis=1)
    travel = np.linalg.norm(ref - ref[0], axis=1).max()
    print(f"{robot} {control} ({impl}): robosuite excursion {travel * 100:.1f} cm, max deviation {err.max() * 1000:.2f} mm")
    return float(travel), float(err.max())


@pytest.mark.robosuite
@pytest.mark.slow
def test_reaching_trajectory_matches_robosuite():
    """OSC_POSE, Sawyer Lift: the same start state and 1 s of robosuite's reaching actions move the
    grip site along robosuite's path within 1 cm."""
    travel, err = _trajectory_error("Sawyer", "osc")
    assert travel > 0.05, "the reference motion should actually move the hand"
    assert err < 0.01, f"max eef deviation {err * 100:.2f} cm over 1 s"


@pytest.mark.robosuite
@pytest.mark.slow
def test_joint_velocity_trajectory_matches_robosuite():
    """JOINT_VELOCITY, IIWA Lift: 1 s of robosuite's joint-velocity sines, within 1 cm.

    IIWA: robosuite's Sawyer touches its own base in every state (link0 vs the base collider);
    its recorded joint-velocity path is 39 mm from ours mid-way (1 mm at the end), which we
    attribute to that contact (not verified inside robosuite); IIWA's is within 0.9 mm.
    """
    travel, err = _trajectory_error("IIWA", "jnt")
    assert travel > 0.05, "the reference motion should actually move the hand"
    assert err < 0.01, f"max eef deviation {err * 100:.2f} cm over 1 s"


def test_ls_loop_reaches_the_env_step(monkeypatch):
    """EnvConfig.ls_loop "while" and .newton_loop "fixed": the env's substeps call the solver
    with them (that mjx_solver.solve then traces its loops so is tests/test_physics_options.py's)."""
    from manimorph_jax import mjx_solver

    # The toy arm has no constraint rows (MJX then skips the solver); limited fingers add some.
    m = mujoco.MjModel.from_xml_string(ARM_XML.replace(
        'type="slide" axis="0 1 0"/>', 'type="slide" axis="0 1 0" limited="true" range="-0.03 0.03"/>'))
    spec = ctl.ArmSpec.from_mj_model(m, "toy", gripper_type="RethinkGripper", init_qpos=INIT)
    scene = ToyScene(m, mjx.put_model(m), spec)
    seen, solve = [], mjx_solver.solve
    monkeypatch.setattr(mjx_solver, "solve", lambda m, d, ls_loop="scan", newton="while": (
        seen.append((ls_loop, newton)) or solve(m, d, ls_loop, newton)))
    act = jax.ShapeDtypeStruct((N_MAX, A_SLOT), jnp.float32)
    e = env_lib.Env(scene, ReachTask(scene), env_lib.EnvConfig(ls_loop="while", n_substeps=1))
    s = jax.eval_shape(e.reset, jax.random.PRNGKey(0))  # shapes only: nothing runs
    jaxpr = str(jax.make_jaxpr(e.step)(s, act))
    assert seen == [("while", "while")], seen
    assert "while[" in jaxpr
    # EnvConfig.newton_loop "fixed" likewise (with the scan line search: no while_loop left).
    seen.clear()
    e = env_lib.Env(scene, ReachTask(scene), env_lib.EnvConfig(newton_loop="fixed", n_substeps=1))
    jaxpr = str(jax.make_jaxpr(e.step)(s, act))
    assert seen == [("scan", "fixed")], seen
    assert "while[" not in jaxpr
