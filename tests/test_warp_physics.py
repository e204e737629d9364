"""The envs under MJX's Warp implementation (EnvConfig.impl "warp", manimorph_jax.warp_physics).

Against robosuite itself, with test_tasks' and test_env's oracle helpers: Lift's grasp and Wipe's
contacts (per world from Warp's shared contact arrays) on robosuite's states, and the OSC
reaching path. Then the per-world reduction over the shared slots, the env's batch copies, a
batched env step (worlds do not see each other's contacts; auto-reset), and the errors. One file,
so that one test worker compiles Warp's CPU kernels (about 100 s into an empty kernel cache).
"""

from __future__ import annotations

import dataclasses
import importlib.util

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from manimorph_jax import config, env as env_lib, warp_physics
from manimorph_jax.layout import A_SLOT, N_MAX
from test_env import _trajectory_error
from test_tasks import evaluate_states, load_ref, robots_for, unpack, wipe_tstate_fn


@dataclasses.dataclass
class _Impl:
    nacon: jax.Array
    contact__worldid: jax.Array


@jax.tree_util.register_pytree_node_class
@dataclasses.dataclass
class _Data:
    """Just what per_world reads: qpos (batched under vmap) and the shared slots."""

    qpos: jax.Array
    _impl: _Impl

    def tree_flatten(self):
        return (self.qpos,), self._impl

    @classmethod
    def tree_unflatten(cls, impl, children):
        return cls(children[0], impl)


def test_per_world_sums_each_worlds_used_slots():
    world = jnp.array([2, 0, 2, 1, 0, 3], jnp.int32)  # slot 5 is past nacon
    values = jnp.array([1, 10, 100, 1000, 10000, 5], jnp.int32)
    impl = _Impl(nacon=jnp.array([5], jnp.int32), contact__worldid=world)
    qpos = jnp.zeros((4, 2))
    out = jax.jit(jax.vmap(lambda q: warp_physics.per_world(_Data(q, impl), values)))(qpos)
    np.testing.assert_array_equal(np.asarray(out), [10010, 1000, 101, 0])
    # One world, no vmap: every used slot is world 0's.
    one = _Impl(nacon=jnp.array([2], jnp.int32), contact__worldid=jnp.zeros(3, jnp.int32))
    assert int(warp_physics.per_world(_Data(qpos[0], one), jnp.array([3, 4, 50]))) == 7


def test_per_world_refuses_batched_slot_values():
    impl = _Impl(nacon=jnp.array([2], jnp.int32), contact__worldid=jnp.zeros(2, jnp.int32))
    with pytest.raises(NotImplementedError, match="shared arrays"):
        jax.vmap(lambda q, v: warp_physics.per_world(_Data(q, impl), v))(
            jnp.zeros((3, 1)), jnp.ones((3, 2), jnp.int32))


class _FakeCore:
    """warp's runtime.core as Stream's constructor and destructor call it: the registry that
    the native library keeps, one entry per stream address."""

    def __init__(self):
        self.registered: set[int] = set()

    def wp_cuda_stream_register(self, context, stream):
        self.registered.add(stream)

    def wp_cuda_stream_unregister(self, context, stream):
        self.registered.discard(stream)


def test_stream_stays_registered_while_any_wrapper_lives():
    """Two wrappers of XLA's stream (two call sites' captures): freeing the first must leave the
    stream registered for the second's capture (warp-lang alone unregisters it: "Warp error:
    unknown stream"), freeing the last unregisters it, and counting is installed once."""
    core = _FakeCore()
    registry = warp_physics.count_stream_registrations(core)
    assert warp_physics.count_stream_registrations(core) is registry
    xla, other = 0x7F00, 0x7F40
    core.wp_cuda_stream_register(None, xla)  # call site A's wrapper
    core.wp_cuda_stream_register(None, xla)  # call site B's wrapper
    core.wp_cuda_stream_register(None, other)
    core.wp_cuda_stream_unregister(None, xla)  # A's wrapper freed (graph dropped, gc)
    assert core.registered == {xla, other}
    core.wp_cuda_stream_unregister(None, xla)
    assert core.registered == {other} and registry.counts == {other: 1}
    core.wp_cuda_stream_register(None, xla)  # a later call site registers it afresh
    assert xla in core.registered
    plain = _FakeCore()  # without the counts: the failure this guards against
    plain.wp_cuda_stream_register(None, xla)
    plain.wp_cuda_stream_register(None, xla)
    plain.wp_cuda_stream_unregister(None, xla)
    assert xla not in plain.registered


def test_bad_impl_and_options_are_refused(monkeypatch):
    with pytest.raises(ValueError, match="unknown impl 'cuda'; valid: jax, warp"):
        env_lib.EnvConfig(impl="cuda")
    with pytest.raises(ValueError, match="apply to impl 'jax' only"):
        env_lib.EnvConfig(impl="warp", ls_loop="while")
    with pytest.raises(config.ConfigError, match="unknown env.impl 'x'; valid choices: jax, warp"):
        config.apply_overrides(config.get_experiment("sawyer_lift_osc"), ["--env.impl", "x"])
    modes = "NONE, JAX, WARP, WARP_STAGED, WARP_STAGED_EX"
    with pytest.raises(ValueError, match=f"unknown warp_graph_mode 'CUDA'; valid: {modes}"):
        env_lib.EnvConfig(impl="warp", warp_graph_mode="CUDA")
    with pytest.raises(ValueError, match="unknown warp_substep 'both'; valid: split, forward"):
        env_lib.EnvConfig(impl="warp", warp_substep="both")
    with pytest.raises(config.ConfigError, match=f"unknown env.warp_graph_mode 'x'; valid choices: {modes}"):
        config.apply_overrides(config.get_experiment("sawyer_lift_osc"),
                               ["--env.impl", "warp", "--env.warp-graph-mode", "x"])
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "warp" else real(name, *a))
    with pytest.raises(warp_physics.WarpUnavailable, match=r"pip install 'manimorph_jax\[warp\]'"):
        env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(impl="warp"))


@pytest.fixture(scope="module")
def lift():
    return env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(impl="warp", horizon=2))


def test_batch_copies_size_the_shared_contact_arrays(lift):
    assert lift.for_batch(1) is lift and lift.batch == 1
    e3 = lift.for_batch(3)
    assert e3 is lift.for_batch(3) and e3 is e3.for_batch(3) and e3.batch == 3
    assert e3._data0._impl.contact__worldid.shape[0] == 3 * env_lib.CONTACT_CAP
    assert lift._data0._impl.contact__worldid.shape[0] == env_lib.CONTACT_CAP
    assert e3.free_model.opt.disableflags != lift.mjx_model.opt.disableflags
    assert (int(lift.mjx_model.opt.iterations), int(lift.mjx_model.opt.ls_iterations)) == \
        env_lib.SOLVER_CAPS
    from mujoco.mjx.third_party.mujoco_warp._src.types import OverflowType

    import warp

    core = warp._src.context.runtime.core  # put_models counted the stream registrations
    assert core.wp_cuda_stream_register == core._manimorph_stream_registry.register
    assert core.wp_cuda_stream_unregister == core._manimorph_stream_registry.unregister
    for mx in (lift.mjx_model, lift.free_model):  # the caps' own warnings off, the rest on
        warn = int(mx.opt._impl.warn_overflow)
        assert warn & int(OverflowType.ITERATIONS | OverflowType.LS_ITERATIONS) == 0
        assert warn & int(OverflowType.NARROWPHASE | OverflowType.NEFC) != 0


def test_batched_step_keeps_worlds_apart_and_auto_resets(lift):
    """Three worlds of a batch (their contacts in shared arrays: the cube on the table) step
    as each does alone in a batch of one, and at the horizon (2) every world restarts."""
    keys = jax.random.split(jax.random.PRNGKey(0), 3)
    action = jax.random.uniform(jax.random.PRNGKey(1), (3, N_MAX, A_SLOT), minval=-1, maxval=1)
    reset = jax.jit(lambda k: jax.vmap(lift.for_batch(k.shape[0]).reset)(k))
    step = jax.jit(lambda s, a: env_lib.batch_step(lift, s, a))
    s3 = reset(keys)
    s1 = reset(keys[1:2])
    a1 = step(s3, action)
    b1 = step(s1, action[1:2])
    assert a1.data._impl.contact__worldid.shape[0] == 3 * env_lib.CONTACT_CAP
    np.testing.assert_allclose(np.asarray(a1.data.qpos[1]), np.asarray(b1.data.qpos[0]), atol=1e-6)
    np.testing.assert_allclose(np.asarray(a1.reward[1]), np.asarray(b1.reward[0]), rtol=1e-5)
    assert np.asarray(a1.data._impl.nacon)[0] > 0, "the cubes should touch their tables"
    assert not np.asarray(a1.truncation).any() and np.all(np.asarray(a1.info["steps"]) == 1)
    moved = np.abs(np.asarray(a1.data.qpos) - np.asarray(s3.data.qpos)).max()
    assert moved > 1e-3
    a2 = step(a1, action)
    assert np.asarray(a2.truncation).all() and np.all(np.asarray(a2.info["steps"]) == 0)
    # The restarted worlds hold their fresh resets' state (Data.where; the step program's own
    # copy of the reset may round differently).
    fresh = reset(jax.vmap(env_lib.fresh_key)(a1))
    np.testing.assert_allclose(np.asarray(a2.data.qpos), np.asarray(fresh.data.qpos), atol=1e-6)
    assert np.abs(np.asarray(a2.data.qpos) - np.asarray(a1.data.qpos)).max() > 1e-3
    assert np.all(np.asarray(a2.metrics["env/nan_reset"]) == 0)
    assert np.all(np.asarray(a2.metrics["env/contact_cap_full"]) == 0)


# ------------------------------------------------------------------ against robosuite
WARP_ROBOTS = 2
"""Reference robots the Warp contact tests compile a scene for."""


def test_split_substep_equals_forward_then_step(lift):
    """The "split" substep (step1, the controller, step2: warp_physics.split_step) and the
    "forward" one (a constraint-free forward for the controller, then mjx.step) are the same
    physics: three worlds' control steps (25 substeps each, OSC, random actions) agree bit for
    bit in qpos, qvel and reward, as do step2(step1(d)) and mjx.step(d) for random ctrl."""
    from mujoco import mjx

    fwd = env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(impl="warp", horizon=2,
                                                               warp_substep="forward"))
    keys = jax.random.split(jax.random.PRNGKey(4), 3)
    action = jax.random.uniform(jax.random.PRNGKey(5), (3, N_MAX, A_SLOT), minval=-1, maxval=1)
    reset = jax.jit(lambda k: jax.vmap(lift.for_batch(3).reset)(k))
    s0 = reset(keys)
    a = jax.jit(lambda s, x: env_lib.batch_step(lift, s, x))(s0, action)
    b = jax.jit(lambda s, x: env_lib.batch_step(fwd, s, x))(s0, action)
    for f in ("qpos", "qvel"):
        np.testing.assert_array_equal(np.asarray(getattr(a.data, f)), np.asarray(getattr(b.data, f)))
    np.testing.assert_array_equal(np.asarray(a.reward), np.asarray(b.reward))
    assert np.abs(np.asarray(a.data.qpos) - np.asarray(s0.data.qpos)).max() > 1e-3
    step1, step2 = warp_physics.split_step()
    m = lift.mjx_model
    ctrl = jax.random.uniform(jax.random.PRNGKey(6), s0.data.ctrl.shape, minval=-1, maxval=1)
    whole = jax.jit(jax.vmap(lambda d, u: mjx.step(m, d.replace(ctrl=u))))(s0.data, ctrl)
    split = jax.jit(jax.vmap(lambda d, u: step2(m, step1(m, d).replace(ctrl=u))))(s0.data, ctrl)
    for f in ("qpos", "qvel", "qacc", "time"):
        np.testing.assert_array_equal(np.asarray(getattr(whole, f)), np.asarray(getattr(split, f)))


@pytest.mark.robosuite
def test_warp_lift_grasp_parity_with_robosuite():
    """MJX's Warp implementation (EnvConfig.impl "warp"): each of robosuite's Lift states is one
    world of one batch whose contacts share Warp's arrays; every world's grasp flag, reward and
    success (warp_physics.per_world picks its own contacts) agree with robosuite's as the JAX
    implementation's do (test_lift_parity_with_robosuite)."""
    ref = load_ref("lift")
    for robot in robots_for(ref)[:WARP_ROBOTS]:
        pre = robot + "/"
        out = evaluate_states("lift", robot, ref, impl="warp")
        t = out["terms"]
        grasp_ok = (t["grasp"] > 0) == ref[pre + "grasp"]
        print(f"{robot}: warp grasp agrees on {grasp_ok.mean():.3f} of {len(grasp_ok)} states "
              f"({int(ref[pre + 'grasp'].sum())} grasped)")
        assert grasp_ok.mean() >= 0.97, f"{robot}: grasp agrees on {grasp_ok.mean():.3f}"
        assert ((t["grasp"] > 0) & ref[pre + "grasp"]).sum() >= 3, f"{robot}: no grasp found"
        np.testing.assert_array_equal(out["success"], ref[pre + "success"], err_msg=robot)
        np.testing.assert_allclose(out["reward"][grasp_ok], ref[pre + "reward"][grasp_ok],
                                   atol=1e-5, err_msg=robot)


@pytest.mark.robosuite
def test_warp_wipe_contacts_parity_with_robosuite():
    """Wipe's contact count and arm-contact flag (per world from Warp's shared contact arrays)
    against robosuite's on its states, as test_wipe_parity_with_robosuite checks the JAX
    implementation's; rewards and terminations equal wherever the flags agree."""
    ref = load_ref("wipe")
    robots = [r for r in robots_for(ref) if r != "Sawyer"][:WARP_ROBOTS]
    for robot in robots:
        pre = robot + "/"
        out = evaluate_states("wipe", robot, ref, wipe_tstate_fn(ref, pre), impl="warp")
        t = out["terms"]
        nj, nr = t["ncon"], ref[pre + "ncon"]
        agree = (((nj > 0) == (nr > 0)) & ((nj > 1) == (nr > 1)) & ((nj > 50) == (nr > 50))
                 & ((t["arm_contact"] > 0) == ref[pre + "arm_contact"]))
        print(f"{robot}: warp contact flags agree on {agree.mean():.3f} of {len(agree)} states "
              f"({int((nr > 0).sum())} with contacts, {int(ref[pre + 'arm_contact'].sum())} arm)")
        assert agree.mean() >= 0.8, f"{robot}: contact flags agree on {agree.mean():.2f}"
        assert (nr > 0)[agree].any() and ((nj > 0) & agree).any(), f"{robot}: no contact states"
        wiped_after = unpack(ref[pre + "wiped_after"])
        np.testing.assert_array_equal(out["wiped"][agree], wiped_after[agree], err_msg=robot)
        np.testing.assert_allclose(out["reward"][agree], ref[pre + "reward"][agree], atol=1e-5,
                                   err_msg=robot)
        np.testing.assert_array_equal(out["terminated"][agree], ref[pre + "terminated"][agree],
                                      err_msg=robot)


@pytest.mark.robosuite
def test_warp_reaching_trajectory_matches_robosuite():
    """EnvConfig.impl "warp" (the controller's inputs from a constraint-free Warp forward, then
    Warp's step): the OSC reaching motion of test_reaching_trajectory_matches_robosuite, within
    1 cm of robosuite's path."""
    travel, err = _trajectory_error("Sawyer", "osc", impl="warp")
    assert travel > 0.05, "the reference motion should actually move the hand"
    assert err < 0.01, f"max eef deviation {err * 100:.2f} cm over 1 s"
