"""PPO pieces against hand-computed values and plain-Python references; the jitted iteration.

Networks here are a small local MLP (TinyNets) with the manimorph_jax.networks interface, so
the tests exercise PPO rather than the Transformer and compile in seconds.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from manimorph_jax import layout, ppo
from manimorph_jax.config import PPOConfig
from manimorph_jax.reacher import Reacher

ROOT = Path(__file__).resolve().parents[1]


class TinyNets:
    """A flat MLP policy/value over the padded layout (tests only)."""

    def __init__(self, hidden: int = 32):
        self.hidden = hidden

    def _features(self, obs):
        tok = jnp.where(obs.node_mask[..., None], obs.tokens, 0.0)
        flat = tok.reshape(tok.shape[:-2] + (-1,))
        return jnp.concatenate([flat, jax.nn.one_hot(obs.task_id, len(layout.TASKS))], -1)

    def init(self, key, obs):
        d = self._features(obs).shape[-1]
        k1, k2, k3, k4 = jax.random.split(key, 4)
        out = layout.N_MAX * layout.A_SLOT
        dense = lambda k, i, o, s: {"w": jax.random.normal(k, (i, o)) * s / math.sqrt(i), "b": jnp.zeros(o)}
        return {
            "policy": {"l1": dense(k1, d, self.hidden, 1.0), "l2": dense(k2, self.hidden, out, 0.01),
                       "log_std": jnp.full((layout.A_SLOT,), -0.5)},
            "value": {"l1": dense(k3, d, self.hidden, 1.0), "l2": dense(k4, self.hidden, 1, 1.0)},
        }

    def _mlp(self, p, x):
        return jnp.tanh(x @ p["l1"]["w"] + p["l1"]["b"]) @ p["l2"]["w"] + p["l2"]["b"]

    def policy_apply(self, params, obs, shared=False):
        del shared  # per world either way: any leading dims
        mean = self._mlp(params["policy"], self._features(obs))
        mean = mean.reshape(mean.shape[:-1] + (layout.N_MAX, layout.A_SLOT))
        return mean, jnp.broadcast_to(params["policy"]["log_std"], mean.shape)

    def value_apply(self, params, obs, shared=False):
        del shared
        return self._mlp(params["value"], self._features(obs))[..., 0]


# ----------------------------------------------------------------------------- GAE


def gae_reference(r, v, nv, term, trunc, gamma, lam):
    """Plain-Python GAE, one world and one episode at a time."""
    t_len, b_len = r.shape
    adv = np.zeros_like(r)
    for b in range(b_len):
        running = 0.0
        for t in reversed(range(t_len)):
            if term[t, b]:
                running = r[t, b] - v[t, b]
            elif trunc[t, b]:
                running = r[t, b] + gamma * nv[t, b] - v[t, b]
            elif t == t_len - 1:
                running = r[t, b] + gamma * nv[t, b] - v[t, b]
            else:
                running = r[t, b] + gamma * nv[t, b] - v[t, b] + gamma * lam * running
            adv[t, b] = running
    return adv, adv + v


def test_gae_matches_python_reference():
    rng = np.random.default_rng(0)
    t_len, b_len = 9, 4
    r = rng.normal(size=(t_len, b_len)).astype(np.float32)
    v = rng.normal(size=(t_len, b_len)).astype(np.float32)
    nv = rng.normal(size=(t_len, b_len)).astype(np.float32)
    term = np.zeros((t_len, b_len), np.float32)
    trunc = np.zeros((t_len, b_len), np.float32)
    term[2, 0] = term[6, 1] = term[8, 3] = 1  # a termination on the last step too
    trunc[4, 0] = trunc[8, 1] = trunc[3, 2] = trunc[5, 2] = 1
    term[7, 2] = trunc[7, 2] = 1  # both at once: termination wins (no bootstrap)
    adv, ret = ppo.compute_gae(jnp.asarray(r), jnp.asarray(v), jnp.asarray(nv), jnp.asarray(term),
                               jnp.asarray(trunc), 0.97, 0.9)
    ref_adv, ref_ret = gae_reference(r, v, nv, term, trunc, 0.97, 0.9)
    np.testing.assert_allclose(adv, ref_adv, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(ret, ref_ret, rtol=1e-5, atol=1e-5)


def test_gae_hand_computed_truncation_bootstraps():
    # One world, T=3, truncation at t=1: A1 = r1 + g V(final obs) - V1 and the recursion is cut.
    g, lam = 0.5, 0.5
    r = jnp.array([[1.0], [2.0], [3.0]])
    v = jnp.array([[0.5], [1.0], [2.0]])
    nv = jnp.array([[1.0], [4.0], [6.0]])  # nv[0] = V(s1), nv[1] = V(final obs), nv[2] bootstrap
    zero = jnp.zeros((3, 1))
    adv, _ = ppo.compute_gae(r, v, nv, zero, jnp.array([[0.0], [1.0], [0.0]]), g, lam)
    a2 = 3 + 0.5 * 6 - 2  # 4
    a1 = 2 + 0.5 * 4 - 1  # 3, no a2 term
    a0 = (1 + 0.5 * 1 - 0.5) + 0.25 * a1  # 1.75
    np.testing.assert_allclose(np.asarray(adv)[:, 0], [a0, a1, a2], rtol=1e-6)
    # The same step as a termination drops the bootstrap: A1 = r1 - V1.
    adv, _ = ppo.compute_gae(r, v, nv, jnp.array([[0.0], [1.0], [0.0]]), zero, g, lam)
    np.testing.assert_allclose(np.asarray(adv)[1, 0], 2 - 1, rtol=1e-6)


# ----------------------------------------------------------------------------- loss


class FixedNets:
    """policy/value outputs read straight from params (for hand-computed losses)."""

    def policy_apply(self, params, obs, shared=False):
        return params["mean"], jnp.broadcast_to(params["log_std"], params["mean"].shape)

    def value_apply(self, params, obs, shared=False):
        return params["value"]


def _np_log_prob(mean, log_std, action, mask):
    z = (action - mean) / np.exp(log_std)
    return np.sum(np.where(mask, -0.5 * z**2 - log_std - 0.5 * np.log(2 * np.pi), 0.0), axis=(-2, -1))


@pytest.mark.parametrize("value_clip", [None, 0.2])
def test_ppo_loss_hand_computed(value_clip):
    b, n, a = 4, 2, 3
    rng = np.random.default_rng(1)
    mean = rng.normal(size=(b, n, a)).astype(np.float32) * 0.3
    log_std = np.array([-0.5, 0.0, 0.2], np.float32)
    action = rng.normal(size=(b, n, a)).astype(np.float32)
    mask = np.zeros((b, n, a), bool)
    mask[:, 0, :2] = True
    mask[:, 1, 2] = True
    mask[3, 1, 2] = False
    new_lp = _np_log_prob(mean, log_std, action, mask)
    # Behaviour log-probs chosen so ratios are exp(+-0.5), exp(+-0.05): some clipped.
    old_lp = new_lp - np.array([0.5, -0.5, 0.05, -0.05], np.float32)
    adv = np.array([1.0, -2.0, 0.5, 3.0], np.float32)
    value = np.array([0.9, 0.9, -1.0, 0.0], np.float32)
    old_value = np.array([0.0, 0.5, -0.95, 0.3], np.float32)
    target = np.array([1.0, 0.0, -2.0, 0.4], np.float32)
    obs = layout.Obs(
        tokens=np.zeros((b, n, 1), np.float32), context=np.zeros((b, n, 1), np.float32),
        node_mask=np.ones((b, n), bool), act_mask=mask,
        task_id=np.zeros(b, np.int32), robot_id=np.zeros(b, np.int32),
    )
    batch = ppo.Batch(obs=obs, action=action, log_prob=old_lp, advantage=adv, target=target, value=old_value)
    cfg = PPOConfig(num_envs=4, unroll_length=1, num_minibatches=1, clip_eps=0.2, value_coef=0.7,
                    entropy_coef=0.01, value_clip_eps=value_clip, normalize_observations=False,
                    normalize_advantages=True)
    params = {"mean": mean, "log_std": log_std, "value": value}
    loss, m = ppo.ppo_loss(params, FixedNets(), None, batch, cfg)

    # By hand (numpy), the formulas written out independently.
    ratio = np.exp(new_lp - old_lp)
    nadv = (adv - adv.mean()) / (adv.std() + 1e-8)
    pg = -np.mean(np.minimum(ratio * nadv, np.clip(ratio, 0.8, 1.2) * nadv))
    err = (value - target) ** 2
    if value_clip is not None:
        v_clipped = old_value + np.clip(value - old_value, -value_clip, value_clip)
        err = np.maximum(err, (v_clipped - target) ** 2)
    vl = 0.5 * err.mean()
    ent = np.mean(np.sum(np.where(mask, 0.5 + 0.5 * np.log(2 * np.pi) + log_std, 0.0), axis=(1, 2)))
    total = pg + 0.7 * vl - 0.01 * ent
    np.testing.assert_allclose(m["loss/policy"], pg, rtol=1e-5)
    np.testing.assert_allclose(m["loss/value"], vl, rtol=1e-5)
    np.testing.assert_allclose(m["loss/entropy"], ent, rtol=1e-5)
    np.testing.assert_allclose(loss, total, rtol=1e-5)
    np.testing.assert_allclose(m["loss/clip_fraction"], 0.5, rtol=1e-6)  # exp(+-0.5) are outside
    if value_clip is not None:
        # Sample 0's value moved 0.9 towards its target 1.0: clipped to 0.2, error 0.8^2 is used.
        assert err[0] == pytest.approx(0.64, rel=1e-5)
    # The same samples as a [2 groups, 2] minibatch (shared morphologies): the same loss, the
    # advantages standardised over all four.
    two = lambda x: jnp.reshape(x, (2, 2) + np.shape(x)[1:])
    grouped = ppo.ppo_loss({"mean": two(mean), "log_std": log_std, "value": two(value)},
                           FixedNets(), None, jax.tree_util.tree_map(two, batch), cfg, shared=True)
    np.testing.assert_allclose(grouped[0], total, rtol=1e-5)
    np.testing.assert_allclose(grouped[1]["loss/clip_fraction"], 0.5, rtol=1e-6)


def test_minibatches_stratified_by_group():
    """groups=G: each minibatch holds an equal share of every group's samples, every sample
    once per epoch; groups=1 draws the samples of groups=0 (one permutation of all)."""
    m, nmb, g = 24, 2, 3
    data = {"i": jnp.arange(m), "x": jnp.arange(2 * m).reshape(m, 2)}
    key = jax.random.PRNGKey(5)
    mb = ppo.minibatches(data, key, nmb, groups=g)
    assert mb["i"].shape == (nmb, g, m // (g * nmb)) and mb["x"].shape == (nmb, g, m // (g * nmb), 2)
    ids = np.asarray(mb["i"])
    assert sorted(ids.ravel().tolist()) == list(range(m))
    np.testing.assert_array_equal(ids // (m // g), np.broadcast_to(np.arange(g)[None, :, None], ids.shape))
    np.testing.assert_array_equal(np.asarray(mb["x"])[..., 0], 2 * ids)  # rows stay together
    other = np.asarray(ppo.minibatches(data, jax.random.PRNGKey(6), nmb, groups=g)["i"])
    assert not np.array_equal(other, ids)
    flat = ppo.minibatches(data, key, nmb)
    np.testing.assert_array_equal(np.asarray(ppo.minibatches(data, key, nmb, groups=1)["i"])[:, 0],
                                  np.asarray(flat["i"]))


def test_morphology_groups():
    cfg = PPOConfig(num_envs=8, unroll_length=2, num_minibatches=2)
    two = Reacher(groups=(("Sawyer", "lift", "osc", 4), ("Jaco", "door", "jnt", 4)))
    assert ppo.morphology_groups(two, cfg) == 2
    assert ppo.morphology_groups(two, dataclasses.replace(cfg, share_morphology=False)) == 0
    uneven = Reacher(groups=(("Sawyer", "lift", "osc", 5), ("Jaco", "door", "jnt", 3)))
    assert ppo.morphology_groups(uneven, cfg) == 0

    class Plain:  # an env that does not declare groups_share_context
        num_envs = 8

    assert ppo.morphology_groups(Plain(), cfg) == 0


# ----------------------------------------------------------------------------- normaliser


def test_normalizer_per_slot_over_real_nodes():
    rng = np.random.default_rng(2)
    t_len, b, n, f = 5, 3, 4, 2
    tokens = rng.normal(size=(t_len, b, n, f)).astype(np.float32) * np.array([1.0, 3.0]) + 2.0
    mask = np.ones((t_len, b, n), bool)
    mask[:, 0, 2] = False  # slot 2 is padding in world 0
    mask[:, :, 3] = False  # slot 3 is never a real node
    tokens = np.where(mask[..., None], tokens, 0.0).astype(np.float32)
    state = ppo.init_normalizer(f, n)
    # Two updates equal one over all the data (Welford).
    state = ppo.update_normalizer(state, jnp.asarray(tokens[:2]), jnp.asarray(mask[:2]))
    state = ppo.update_normalizer(state, jnp.asarray(tokens[2:]), jnp.asarray(mask[2:]))
    for slot in range(3):
        real = tokens[:, :, slot][mask[:, :, slot]]
        np.testing.assert_allclose(state.mean[slot], real.mean(0), rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(state.std[slot], real.std(0), rtol=1e-4)
    np.testing.assert_array_equal(state.mean[3], 0.0)
    np.testing.assert_array_equal(state.std[3], 1.0)
    obs = layout.Obs(tokens=jnp.asarray(tokens[0]), context=jnp.ones((b, n, 3)), node_mask=jnp.asarray(mask[0]),
                     act_mask=jnp.zeros((b, n, 7), bool), task_id=jnp.zeros(b, jnp.int32),
                     robot_id=jnp.zeros(b, jnp.int32))
    norm = ppo.normalize_obs(obs, state, clip=5.0)
    assert float(jnp.abs(jnp.where(mask[0][..., None], 0.0, norm.tokens)).max()) == 0.0
    np.testing.assert_allclose(norm.tokens[1, 1], (tokens[0, 1, 1] - state.mean[1]) / state.std[1], rtol=1e-5)
    np.testing.assert_array_equal(norm.context, obs.context)  # context is not normalised


# ----------------------------------------------------------------------------- rollout / iteration


def test_rollout_keeps_termination_truncation_and_final_obs():
    env = Reacher(groups=(("Sawyer", "lift", "jnt", 2), ("IIWA", "door", "osc", 1)), episode_length=3)
    nets = TinyNets()
    state = env.reset(jax.random.PRNGKey(0))
    params = nets.init(jax.random.PRNGKey(1), state.obs)

    def policy(obs, key):
        mean, log_std = nets.policy_apply(params, obs)
        return mean, jnp.zeros(mean.shape[0])

    episode = ppo.EpisodeStats.zeros(env.num_envs)
    _, episode, traj, metrics = jax.jit(
        lambda s, e, k: ppo.rollout(env, policy, s, e, k, 7)
    )(state, episode, jax.random.PRNGKey(2))
    trunc = np.asarray(traj.truncation)
    np.testing.assert_array_equal(trunc[:, 0], [0, 0, 1, 0, 0, 1, 0])
    np.testing.assert_array_equal(np.asarray(traj.termination), 0.0)
    tok, nxt = np.asarray(traj.obs.tokens), np.asarray(traj.next_obs.tokens)
    # Within an episode next_obs is the following obs; at a truncation it is the pre-reset obs.
    np.testing.assert_array_equal(nxt[0], tok[1])
    np.testing.assert_array_equal(nxt[3], tok[4])
    assert not np.allclose(nxt[2], tok[3])
    assert float(metrics["episodes"]) == 2 * env.num_envs
    np.testing.assert_allclose(
        float(metrics["return_sum"]), float(traj.reward[:6].sum()), rtol=1e-5
    )
    np.testing.assert_allclose(np.asarray(episode.ret), np.asarray(traj.reward[6]), rtol=1e-6)


def tiny_parts():
    env = Reacher(groups=(("Sawyer", "lift", "osc", 4), ("Jaco", "door", "jnt", 4)), episode_length=6)
    cfg = PPOConfig(num_envs=8, num_timesteps=8 * 4 * 3, unroll_length=4, num_minibatches=2,
                    num_epochs=2, learning_rate=1e-3)
    return env, cfg


@pytest.fixture(scope="module")
def tiny_setup():
    env, cfg = tiny_parts()
    fns = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1))
    return env, cfg, fns


def test_iteration_compiles_once_and_updates(tiny_setup):
    env, cfg, fns = tiny_setup
    state = fns.init(jax.random.PRNGKey(0))
    p0 = jax.tree.map(np.asarray, state.params)
    for _ in range(3):
        state, metrics = fns.iteration(state)
    jax.block_until_ready(state)
    assert fns.trace_count() == 1, "the iteration was retraced"
    if hasattr(fns.iteration, "_cache_size"):  # private jax API; the trace counter is the check
        assert fns.iteration._cache_size() == 1
    assert int(state.iteration) == 3
    assert all(np.isfinite(float(v)) for v in metrics.values())
    changed = jax.tree.map(lambda a, b: bool(np.any(a != np.asarray(b))), p0, state.params)
    assert all(jax.tree.leaves(changed))
    # Slot 1 is a real node in every world; slot 5 only in Jaco's (3 joints: base, 3 joints, hand 4, object 5).
    assert int(state.normalizer.count.lo[1]) == 3 * cfg.unroll_length * env.num_envs
    assert int(state.normalizer.count.lo[5]) == 3 * cfg.unroll_length * 4
    assert int(state.normalizer.count.lo[6]) == 0


def _assert_same_training(a, ma, b, mb):
    """Two runs' TrainStates (params, env state, episode stats, normaliser) and metrics agree."""
    assert sorted(ma) == sorted(mb)
    for k in ma:
        np.testing.assert_allclose(np.asarray(ma[k]), np.asarray(mb[k]), rtol=2e-5, atol=1e-6, err_msg=k)
    for x, y in zip(jax.tree.leaves((a.params, a.env_state, a.episode, a.normalizer)),
                    jax.tree.leaves((b.params, b.env_state, b.episode, b.normalizer))):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=2e-5, atol=1e-6)


def test_split_programs_match_one_program():
    """Per-group rollout programs + an update program (compiled at once, ahead of time) train
    exactly like the single fused program."""
    env, cfg = tiny_parts()
    assert len(env.parts()) == 2
    split = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1))
    assert not split.reset_pool  # the reacher resets inside its step
    fused = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1), split=False)
    assert split.compile() > 0 and fused.compile() > 0
    assert split.compile() == 0.0  # compiled once
    a = b = split.init(jax.random.PRNGKey(1))
    b = fused.init(jax.random.PRNGKey(1))
    for _ in range(2):
        a, ma = split.iteration(a)
        b, mb = fused.iteration(b)
    # timed_iteration (bench_train's phase times) runs the same programs, phase by phase.
    a, ma, sa = split.timed_iteration(a)
    b, mb, sb = fused.timed_iteration(b)
    assert set(sa) == {"rollout_s", "update_s"} and set(sb) == {"iteration_s"}
    assert all(v > 0 for v in (*sa.values(), *sb.values()))
    assert split.trace_count() == 1 and fused.trace_count() == 1
    _assert_same_training(a, ma, b, mb)


def test_update_compiles_with_the_network_options(monkeypatch):
    """The split update program (no physics in it) is jitted with
    xla_env.network_compiler_options: an option XLA does not know fails the programs' compile."""
    monkeypatch.setattr(ppo.xla_env, "network_compiler_options", lambda: {"xla_no_such_option": 0})
    env, cfg = tiny_parts()
    split = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1))
    with pytest.raises(Exception, match="No such compile option: 'xla_no_such_option'"):
        split.compile()


def test_microbatch_count():
    # multi_osc at 8196 worlds: 12 groups x 2732 samples a minibatch; 2 halves are 8 too many.
    assert ppo.microbatch_count(2732, 12, 16384) == 4
    assert ppo.microbatch_count(1024, 12, 16384) == 1  # the 3072-world default: one pass
    assert ppo.microbatch_count(2732, 12, 0) == 1  # 0: never split
    assert ppo.microbatch_count(12, 0, 5) == 3  # [M] minibatches (groups=0): 12 -> 3 x 4
    assert ppo.microbatch_count(12, 0, 6) == 2 and ppo.microbatch_count(12, 0, 6, multiple=4) == 3  # devices
    with pytest.raises(ValueError, match="ppo.max_microbatch=3"):
        ppo.microbatch_count(7, 1, 3, multiple=2)  # 7 samples never split into even slices


@pytest.mark.parametrize("share", [True, False])
def test_microbatched_update_trains_like_one_pass(share):
    """A minibatch's gradient from equal microbatches (ppo.max_microbatch) is the one-pass
    gradient: the same training, with the advantages standardised over the whole minibatch."""
    env, cfg = tiny_parts()
    cfg = dataclasses.replace(cfg, share_morphology=share)
    whole = ppo.make_train_fns(env, TinyNets(), dataclasses.replace(cfg, max_microbatch=0),
                               mesh=ppo.make_mesh(1), split=False)
    micro = ppo.make_train_fns(env, TinyNets(), dataclasses.replace(cfg, max_microbatch=4),
                               mesh=ppo.make_mesh(1), split=False)
    assert whole.microbatches == 1 and micro.microbatches == 4  # 16-sample minibatches -> 4 x 4
    a = whole.init(jax.random.PRNGKey(2))
    b = micro.init(jax.random.PRNGKey(2))
    for _ in range(2):
        a, ma = whole.iteration(a)
        b, mb = micro.iteration(b)
    _assert_same_training(a, ma, b, mb)


def test_bad_setup_is_one_line_error(tiny_setup):
    env, cfg, _ = tiny_setup
    import dataclasses

    with pytest.raises(ValueError, match="env has 8 worlds but ppo.num_envs=16"):
        ppo.make_train_fns(env, TinyNets(), dataclasses.replace(cfg, num_envs=16))
    with pytest.raises(ValueError, match="only 1 devices are visible"):
        ppo.make_mesh(len(jax.devices()) + 1)


MULTI_DEVICE_SCRIPT = textwrap.dedent(
    """
    import dataclasses, json, sys
    import jax, numpy as np
    jax.config.update("jax_platforms", "cpu")
    sys.path.insert(0, sys.argv[1])
    from test_ppo import TinyNets, tiny_parts
    from manimorph_jax import ppo
    env, cfg = tiny_parts()
    # The update's minibatch gradients also in microbatches ([2 groups, 2] samples a device each).
    micro = ppo.make_train_fns(env, TinyNets(), dataclasses.replace(cfg, max_microbatch=4),
                               mesh=ppo.make_mesh(2))
    mstate = micro.init(jax.random.PRNGKey(0))
    for _ in range(2):
        mstate, _ = micro.iteration(mstate)
    np.savez(sys.argv[3], *[np.asarray(x) for x in jax.tree.leaves(mstate.params)])
    fns = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(2))
    state = fns.init(jax.random.PRNGKey(0))
    for _ in range(2):
        state, metrics = fns.iteration(state)
    leaves = [np.asarray(x) for x in jax.tree.leaves(state.params)]
    np.savez(sys.argv[2], *leaves)
    # The reset pool sharded over the 2 devices (a one-group toy MJX env, 2 worlds a device)
    # trains as on one device.
    import remote_parts
    penv = remote_parts.toy_env(only_group=0, batch=4)
    pcfg = dataclasses.replace(remote_parts.ppo_config(), num_envs=4)
    pooled = {}
    for n in (1, 2):
        pfns = ppo.make_train_fns(penv, TinyNets(), pcfg, mesh=ppo.make_mesh(n))
        ps = pfns.init(jax.random.PRNGKey(0))
        for _ in range(2):
            ps, _ = pfns.iteration(ps)
        pooled[n] = (pfns.reset_pool, len(ps.env_state.obs.tokens.sharding.device_set),
                     [np.asarray(x) for x in jax.tree.leaves(ps.params)])
    print(json.dumps({
        "pool": [pooled[n][:2] for n in (1, 2)],
        "pool_diff": max(float(np.abs(a - b).max()) for a, b in zip(pooled[1][2], pooled[2][2])),
        "microbatches": micro.microbatches,
        "devices": len(jax.devices()),
        "env_devices": len(state.env_state.obs.tokens.sharding.device_set),
        "env_shard_rows": state.env_state.obs.tokens.addressable_shards[0].data.shape[0],
        "param_devices": len(jax.tree.leaves(state.params)[0].sharding.device_set),
        "traces": fns.trace_count(),
    }))
    """
)


def test_two_devices_match_one_device(tiny_setup, tmp_path):
    """The batch is sharded over 2 (forced host) devices; training matches the 1-device run,
    also with the update's gradients in microbatches (ppo.max_microbatch), and with the MJX
    envs' reset pool sharded like the worlds."""
    _, _, fns = tiny_setup
    state = fns.init(jax.random.PRNGKey(0))
    for _ in range(2):
        state, _ = fns.iteration(state)
    one = [np.asarray(x) for x in jax.tree.leaves(state.params)]
    env = dict(os.environ)
    env["XLA_FLAGS"] = env.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=2"
    env["JAX_PLATFORMS"] = "cpu"
    out_file = tmp_path / "params.npz"
    proc = subprocess.run(
        [sys.executable, "-c", MULTI_DEVICE_SCRIPT, str(ROOT / "tests"), str(out_file),
         str(tmp_path / "micro.npz")],
        capture_output=True, text=True, env=env, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["devices"] == 2 and out["traces"] == 1
    assert out["env_devices"] == 2 and out["env_shard_rows"] == 4  # 8 worlds split 4 + 4
    assert out["param_devices"] == 2  # replicated
    assert out["microbatches"] == 4
    assert out["pool"] == [[True, 1], [True, 2]] and out["pool_diff"] < 1e-6, out
    for name in (out_file, tmp_path / "micro.npz"):
        two = np.load(name)
        two = [two[f"arr_{i}"] for i in range(len(one))]
        # Same math on a different partitioning: equal up to float reassociation.
        diff = max(float(np.abs(a - b).max()) for a, b in zip(one, two))
        assert diff < 1e-4, (name, diff)


def test_reset_pool_keeps_the_reset_out_of_the_rollout(monkeypatch):
    """With ppo.reset_pool (the MJX envs' default) a part's rollout program traces no env reset
    (its pool comes from the part's reset program); without it every step traces one."""
    sys.path.insert(0, str(ROOT / "tests"))
    import remote_parts

    from manimorph_jax import env as env_lib

    calls = [0]
    real = env_lib.Env.reset

    def counted(self, key):
        calls[0] += 1
        return real(self, key)

    monkeypatch.setattr(env_lib.Env, "reset", counted)
    for pool in (True, False):
        env = remote_parts.toy_env()  # new Env objects: nothing cached from another trace
        cfg = dataclasses.replace(remote_parts.ppo_config(), reset_pool=pool)
        assert ppo.uses_pool(env, cfg) is pool
        sub = env.parts()[0][0]
        progs = ppo.part_programs(sub, TinyNets(), cfg, 0, 0)
        rollout, args = progs["rollout", 0]
        assert len(args) == (6 if pool else 5)  # the raw pool after the raw env state
        calls[0] = 0
        jax.eval_shape(rollout, *args)
        assert (calls[0] == 0) is pool, (pool, calls[0])


def test_compile_traces_each_groups_reset_once(monkeypatch):
    """TrainFns.compile with the reset pool: the TrainState's shapes, the pools' shapes and the
    reset programs come from one trace of each group's reset (three before session 26); the
    programs arrive at the compiler one by one, rollouts first. (Lowered only: the compile is
    replaced by a stand-in.)"""
    sys.path.insert(0, str(ROOT / "tests"))
    import remote_parts

    from manimorph_jax import env as env_lib

    calls = [0]
    real = env_lib.batch_reset

    def counted(*args, **kwargs):
        calls[0] += 1
        return real(*args, **kwargs)

    order: list[str] = []

    def lowered_only(items, threads=None):
        for name, low in items:
            order.append(name)
            assert hasattr(low, "compile")
        return {name: None for name in order}, {name: 0.0 for name in order}, 0.0, 0.0

    monkeypatch.setattr(env_lib, "batch_reset", counted)
    monkeypatch.setattr(ppo.xla_env, "compile_as_lowered", lowered_only)
    env, cfg = remote_parts.toy_env(), remote_parts.ppo_config()
    ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1)).compile()
    assert order == ["rollout0", "rollout1", "update", "reset0", "reset1"], order
    assert calls[0] == len(env.parts()) == 2, calls[0]


def test_worker_traced_parts_match_in_process():
    """TrainFns.compile(remote=...): each group's reset and rollout traced in its own worker
    process (compile_procs), compiled here, trains exactly like the one fused in-process program
    (toy MJX multi-env of two joint-velocity groups, no world NaN-reset), both with the reset pool
    (PPOConfig.reset_pool). (The in-process split programs equal the fused one in
    test_split_programs_match_one_program; the workers run the same part functions.)"""
    sys.path.insert(0, str(ROOT / "tests"))
    import remote_parts

    env, cfg = remote_parts.toy_env(), remote_parts.ppo_config()
    remote = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1))
    jobs = [{"part": i, "metric_names": list(env.multi.metric_names),
             "sizes": [env.f_obs, env.f_ctx]} for i in range(2)]
    assert remote.compile(remote=ppo.RemoteBuild(
        str(ROOT / "tests" / "remote_parts.py") + ":toy_parts", jobs, 2)) > 0
    fused = ppo.make_train_fns(env, TinyNets(), cfg, mesh=ppo.make_mesh(1), split=False)
    a, b = fused.init(jax.random.PRNGKey(1)), remote.init(jax.random.PRNGKey(1))
    # The workers' resets: two separately compiled programs of one computation agree to float32
    # rounding (bit for bit with XLA's default optimisations, not with the suite's -O0 codegen).
    for x, y in zip(jax.tree.leaves(a.env_state), jax.tree.leaves(b.env_state)):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=2e-5, atol=1e-6)
    assert ppo.uses_pool(env, cfg) and remote.reset_pool and fused.reset_pool
    for _ in range(2):
        a, ma = fused.iteration(a)
        b, mb = remote.iteration(b)
    _assert_same_training(a, ma, b, mb)
    nan = [k for k in ma if k.endswith("nan_reset")]
    assert nan and all(float(ma[k]) == 0 for k in nan), {k: float(ma[k]) for k in nan}
    assert remote.trace_count() == 1 and fused.trace_count() == 1
    penv, pcfg = tiny_parts()
    fused = ppo.make_train_fns(penv, TinyNets(), pcfg, mesh=ppo.make_mesh(1), split=False)
    with pytest.raises(ValueError, match="needs an env with parts"):
        fused.compile(remote=ppo.RemoteBuild("x:y", []))
