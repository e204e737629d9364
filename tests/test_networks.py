"""Tests of the policy networks (issue 4): padding exactness, masking, FiLM, permutations.

Tiny configs keep compiles small; `build(name)` makes each family's params and jitted
forward once and shares them across tests.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from manimorph_jax.layout import A_SLOT, Obs
from manimorph_jax.networks import (
    ManiMorphConfig,
    MetaMorphConfig,
    ModuMorphConfig,
    make_networks,
)
from manimorph_jax.networks import common, distributions
from manimorph_jax.networks.manimorph import TaskFiLM

F_OBS, F_CTX, NUM_TASKS = 6, 9, 3
N_SMALL, N_LARGE = 12, 16
REAL_NODES = (10, 7, 12, 9)  # per world: base, joints, hand, object (last)


def tiny(cls, **kw):
    base = dict(d_model=16, num_layers=1, num_heads=2, ff_dim=16, max_nodes=N_LARGE)
    if cls in (ManiMorphConfig, ModuMorphConfig):
        base.update(context_dim=16)
    if cls is ManiMorphConfig:
        base.update(task_embed_dim=8, film_hidden=(16,))
    base.update(kw)
    return cls(**base)


FAMILIES = {
    "manimorph": tiny(ManiMorphConfig),
    "all_nodes": tiny(ManiMorphConfig, variant="all_nodes"),
    "manimorph_late": tiny(ManiMorphConfig, late_fusion=True),
    "modumorph": tiny(ModuMorphConfig),
    "metamorph": tiny(MetaMorphConfig),
}


def make_obs(seed: int, n_slots: int = N_SMALL, real=REAL_NODES, task_id=None) -> Obs:
    """Random observation in the padded layout; padded slots hold zeros."""
    rng = np.random.default_rng(seed)
    b = len(real)
    tokens = np.zeros((b, n_slots, F_OBS), np.float32)
    context = np.zeros((b, n_slots, F_CTX), np.float32)
    node_mask = np.zeros((b, n_slots), bool)
    act_mask = np.zeros((b, n_slots, A_SLOT), bool)
    for i, r in enumerate(real):
        tokens[i, :r] = rng.normal(size=(r, F_OBS))
        context[i, :r, 4:] = rng.normal(size=(r, F_CTX - 4))
        context[i, 0, 0] = 1.0  # base
        context[i, 1 : r - 2, 1] = 1.0  # joints
        context[i, r - 2, 2] = 1.0  # hand
        context[i, r - 1, 3] = 1.0  # object
        node_mask[i, :r] = True
        act_mask[i, 1 : r - 2, 0] = True  # JNT: joint slot 0
        act_mask[i, r - 2, 6] = True  # + gripper
    if task_id is None:
        task_id = np.arange(b) % NUM_TASKS
    return Obs(
        tokens=jnp.asarray(tokens),
        context=jnp.asarray(context),
        node_mask=jnp.asarray(node_mask),
        act_mask=jnp.asarray(act_mask),
        task_id=jnp.asarray(task_id, jnp.int32),
        robot_id=jnp.zeros((b,), jnp.int32),
    )


def pad_with_garbage(obs: Obs, n_slots: int, seed: int) -> Obs:
    """Adds padded slots up to n_slots and fills every padded slot with garbage (inf, NaN, big)."""
    rng = np.random.default_rng(seed)
    b, n = obs.node_mask.shape
    extra = n_slots - n

    def pad(x, fill=0):
        x = np.asarray(x)
        widths = [(0, 0), (0, extra)] + [(0, 0)] * (x.ndim - 2)
        return np.pad(x, widths, constant_values=fill)

    mask = pad(obs.node_mask, False)
    tokens = pad(obs.tokens).copy()
    context = pad(obs.context).copy()
    junk_t = rng.normal(size=tokens.shape).astype(np.float32) * 1e3
    junk_c = rng.normal(size=context.shape).astype(np.float32) * 1e3
    junk_t[..., 0] = np.inf
    junk_c[..., 1] = np.nan
    junk_c[..., 3] = 1.0  # padded slots even claim to be objects
    tokens = np.where(mask[..., None], tokens, junk_t)
    context = np.where(mask[..., None], context, junk_c)
    return Obs(
        tokens=jnp.asarray(tokens),
        context=jnp.asarray(context),
        node_mask=jnp.asarray(mask),
        act_mask=jnp.asarray(pad(obs.act_mask, False)),
        task_id=obs.task_id,
        robot_id=obs.robot_id,
    )


_BUILT: dict = {}


def build(name: str) -> "Family":
    """Networks, params and one jitted forward per family, built once per test session."""
    if name not in _BUILT:
        nets = make_networks(FAMILIES[name], f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
        # unsafe_rbg: an RNG that compiles about twice as fast as threefry (init is jitted).
        params = jax.jit(nets.init)(jax.random.key(1, impl="unsafe_rbg"), make_obs(0))
        both = jax.jit(lambda p, o: (*nets.policy_apply(p, o), nets.value_apply(p, o)))
        _BUILT[name] = Family(name, nets, params, both)
    return _BUILT[name]


@pytest.fixture(params=list(FAMILIES))
def family(request):
    return build(request.param)


@dataclasses.dataclass(frozen=True)
class Family:
    name: str
    nets: object
    params: dict
    both: object  # jitted (params, obs) -> (mean, log_std, value)

    def policy(self, params, obs):
        return self.both(params, obs)[:2]

    def value(self, params, obs):
        return self.both(params, obs)[2]


def test_shapes_and_padded_outputs(family):
    params, policy, value = family.params, family.policy, family.value
    obs = make_obs(2)
    mean, log_std = policy(params, obs)
    v = value(params, obs)
    assert mean.shape == log_std.shape == (len(REAL_NODES), N_SMALL, A_SLOT)
    assert v.shape == (len(REAL_NODES),)
    assert mean.dtype == log_std.dtype == v.dtype == jnp.float32
    assert np.all(np.isfinite(mean)) and np.all(np.isfinite(v))
    # Padded slots carry exactly zero means; log_std is one learnable vector, broadcast.
    assert np.all(np.asarray(mean)[~np.asarray(obs.node_mask)] == 0.0)
    np.testing.assert_array_equal(log_std, np.broadcast_to(params["policy"]["log_std"], log_std.shape))
    # Not a constant function of the inputs.
    mean2, _ = policy(params, make_obs(3))
    assert not np.allclose(mean, mean2)


def test_padding_invariance_exact(family):
    """More padded slots, and garbage (inf/NaN/1e3) in every padded slot, change no real output."""
    params, policy, value = family.params, family.policy, family.value
    obs = make_obs(4)
    obs_big = pad_with_garbage(obs, N_LARGE, seed=5)
    obs_same_n = pad_with_garbage(obs, N_SMALL, seed=6)
    mask = np.asarray(obs.node_mask)
    mean, log_std = policy(params, obs)
    v = value(params, obs)
    for other in (obs_big, obs_same_n):
        mean_o, log_std_o = policy(params, other)
        v_o = value(params, other)
        np.testing.assert_array_equal(np.asarray(mean_o)[:, :N_SMALL][mask], np.asarray(mean)[mask])
        np.testing.assert_array_equal(np.asarray(log_std_o)[:, :N_SMALL], np.asarray(log_std))
        np.testing.assert_array_equal(v_o, v)
        assert np.all(np.asarray(mean_o)[~np.asarray(other.node_mask)] == 0.0)


def test_gradients_finite_with_garbage_padding():
    """A PPO-like loss on garbage-padded obs has finite gradients, bitwise equal to the clean ones.

    One family and the policy only (the family uses every building block: late fusion,
    FiLM, hypernetworks, context attention) to keep the backward compile within budget.
    """
    family = build("manimorph_late")
    nets, params = family.nets, family.params
    obs = make_obs(7)
    act = jnp.asarray(np.random.default_rng(8).normal(size=obs.act_mask.shape), jnp.float32)

    def loss(p, o):  # the policy half of a PPO loss (the value trunk is the same code)
        mean, log_std = nets.policy_apply(p, o)
        lp = distributions.log_prob(mean, log_std, act, o.act_mask)
        return -jnp.mean(lp) - 0.01 * jnp.mean(distributions.entropy(log_std, o.act_mask))

    grad = jax.jit(jax.grad(loss))
    g_clean = grad(params, obs)
    g_junk = grad(params, pad_with_garbage(obs, N_SMALL, seed=9))
    for a, b in zip(jax.tree_util.tree_leaves(g_clean), jax.tree_util.tree_leaves(g_junk)):
        assert np.all(np.isfinite(b))
        np.testing.assert_array_equal(a, b)
    assert any(np.abs(np.asarray(g)).max() > 0 for g in jax.tree_util.tree_leaves(g_clean))


def test_morphology_cache_matches_direct_call():
    """policy_apply/value_apply with a cache made from other tokens of the same worlds equal
    the direct call: the cache holds only context-dependent tensors (HN weights, FiLM)."""
    family = build("manimorph_late")  # every cached part: HN weights, FiLM, attention context
    nets = family.nets
    params = _perturb_film(family.params, 26)
    obs = make_obs(27)
    obs_other_step = obs.replace(tokens=make_obs(28).tokens)

    @jax.jit
    def cached(p, o, o_cache):  # the policy (the value network shares the trunk code)
        pc = nets.policy_cache(p, o_cache)
        return nets.policy_apply(p, o, pc), pc

    (mean_c, log_std_c), pc = cached(params, obs, obs_other_step)
    mean, log_std, _ = family.both(params, obs)
    np.testing.assert_allclose(mean_c, mean, rtol=1e-6, atol=1e-8)
    np.testing.assert_array_equal(log_std_c, log_std)
    value_cache = jax.eval_shape(nets.value_cache, params, obs)
    assert jax.tree_util.tree_structure(value_cache) == jax.tree_util.tree_structure(pc)
    assert pc["embed"][0].shape == (len(REAL_NODES), N_LARGE, F_OBS, family.nets.config.d_model)
    assert pc["film"][0].shape == (len(REAL_NODES), family.nets.config.d_model)


def _grouped_obs(seed: int, m: int = 3) -> Obs:
    """[2 groups, m worlds] of make_obs' first two worlds (10 and 7 real nodes): the worlds of a
    group share context, masks and task, except the object node's context row and the tokens."""
    rng = np.random.default_rng(seed)
    base = make_obs(seed, real=REAL_NODES[:2], task_id=np.array([0, 2]))
    obs = jax.tree_util.tree_map(lambda x: np.repeat(np.asarray(x)[:, None], m, axis=1), base)
    tokens = rng.normal(size=obs.tokens.shape).astype(np.float32) * obs.node_mask[..., None]
    context = obs.context.copy()
    for g, r in enumerate(REAL_NODES[:2]):
        context[g, :, r - 1, 4:] = rng.normal(size=(m, F_CTX - 4))  # per-world object row
    return jax.tree_util.tree_map(jnp.asarray, obs.replace(tokens=tokens, context=context))


def test_shared_morphology_matches_per_world(family):
    """policy_apply/value_apply with shared=True (hypernetworks once per group, the object node
    once per world) give the per-world outputs and gradients, object rows differing; a group
    whose worlds differ elsewhere breaks the precondition, and the outputs then differ."""
    nets = family.nets
    keys = iter(jax.random.split(jax.random.key(40), 400))
    params = jax.tree_util.tree_map(  # every weight non-zero: the HN generators start at 0
        lambda x: x + 0.1 * jax.random.normal(next(keys), x.shape), family.params)
    obs = _grouped_obs(41)

    @functools.partial(jax.jit, static_argnums=2)
    def run(p, o, shared):
        def f(p):
            mean, _ = nets.policy_apply(p, o, shared=shared)
            value = nets.value_apply(p, o, shared=shared)
            return jnp.sum(jnp.sin(mean)) + jnp.sum(jnp.square(value)), (mean, value)
        return jax.value_and_grad(f, has_aux=True)(p)

    (_, (mean, value)), grads = run(params, obs, False)
    (_, (mean_s, value_s)), grads_s = run(params, obs, True)
    assert mean.shape == mean_s.shape == (2, 3, N_SMALL, A_SLOT) and value_s.shape == (2, 3)
    np.testing.assert_allclose(mean_s, mean, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(value_s, value, rtol=1e-5, atol=1e-5)
    for g, g_s in zip(jax.tree_util.tree_leaves(grads), jax.tree_util.tree_leaves(grads_s)):
        np.testing.assert_allclose(g_s, g, rtol=1e-4, atol=1e-4 * (1.0 + float(jnp.max(jnp.abs(g)))))
    if family.name != "metamorph":  # no hypernetwork: nothing is shared
        broken = obs.replace(context=obs.context.at[0, 1, 2, 5].add(1.0))  # a joint row
        (_, (mean_b, _)), _ = run(params, broken, False)
        (_, (mean_bs, _)), _ = run(params, broken, True)
        assert float(jnp.max(jnp.abs(mean_bs[0, 1] - mean_b[0, 1]))) > 1e-4


def _permute_real_nodes(obs: Obs, perms) -> Obs:
    idx = np.tile(np.arange(obs.node_mask.shape[1]), (len(perms), 1))
    for i, p in enumerate(perms):
        idx[i, : len(p)] = p
    take = lambda x: jnp.asarray(np.take_along_axis(np.asarray(x), idx.reshape(idx.shape + (1,) * (np.ndim(x) - 2)), 1))
    return obs.replace(
        tokens=take(obs.tokens), context=take(obs.context),
        node_mask=take(obs.node_mask), act_mask=take(obs.act_mask),
    )


EQUIVARIANT = {"manimorph": True, "manimorph_late": True, "modumorph": True, "all_nodes": False, "metamorph": False}


def test_node_permutation(family):
    """Without position embeddings, permuting real nodes (with context) permutes outputs.

    ManiMorph (mean), its late-fusion ablation and ModuMorph are permutation-equivariant;
    MetaMorph's learned position embedding and All Nodes' concatenation are not (the
    negative controls show the comparison can fail).
    """
    params = family.params
    if family.name.startswith("manimorph") or family.name == "all_nodes":
        params = _perturb_film(params, 12)  # make FiLM non-trivial so its input matters
    obs = make_obs(10)
    rng = np.random.default_rng(13)
    perms = [rng.permutation(r - 1).tolist() + [r - 1] if family.name == "manimorph_late" else rng.permutation(r) for r in REAL_NODES]
    obs_p = _permute_real_nodes(obs, perms)
    mean, _, v = family.both(params, obs)
    mean_p, _, v_p = family.both(params, obs_p)
    expected = np.asarray(_permute_real_nodes(obs.replace(tokens=mean), perms).tokens)
    close = np.allclose(mean_p, expected, rtol=1e-4, atol=1e-6) and np.allclose(v_p, v, rtol=1e-4, atol=1e-6)
    assert close == EQUIVARIANT[family.name]


def _perturb_film(params, seed):
    """Randomises the FiLM generator's last layer (zero at init) in both networks."""
    key = jax.random.key(seed)
    out = jax.tree_util.tree_map(lambda x: x, params)
    for net in ("policy", "value"):
        film = out[net]["trunk"]["film"]["mlp"]
        last = sorted(film)[-1]
        key, k1, k2 = jax.random.split(key, 3)
        film[last] = {
            "kernel": 0.3 * jax.random.normal(k1, film[last]["kernel"].shape),
            "bias": 0.3 * jax.random.normal(k2, film[last]["bias"].shape),
        }
    return out


@pytest.mark.parametrize("name", ["manimorph", "all_nodes"])
def test_film_identity_at_init_and_task_switch(name):
    family = build(name)
    cfg, nets, params = family.nets.config, family.nets, family.params
    nets_off = make_networks(dataclasses.replace(cfg, film=False), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
    stripped = {k: {**v, "trunk": {m: s for m, s in v["trunk"].items() if m != "film"}} for k, v in params.items()}
    obs = make_obs(14)
    assert jax.tree_util.tree_structure(stripped) == jax.tree_util.tree_structure(
        jax.eval_shape(nets_off.init, jax.random.key(0), obs)
    )
    obs_t0 = obs.replace(task_id=jnp.zeros_like(obs.task_id))
    obs_t1 = obs.replace(task_id=jnp.ones_like(obs.task_id))
    off0 = jax.jit(lambda p, o: nets_off.policy_apply(p, o)[0])(stripped, obs_t0)
    on0, on1 = family.both(params, obs_t0), family.both(params, obs_t1)
    # At init FiLM is exactly the identity: gamma == 1, beta == 0 for every world and task ...
    film = TaskFiLM(cfg, cfg.d_model, NUM_TASKS)
    c = jnp.asarray(np.random.default_rng(25).normal(size=(4, cfg.max_nodes, cfg.context_dim)), jnp.float32)
    for net in ("policy", "value"):
        gamma, beta = film.apply({"params": params[net]["trunk"]["film"]}, c, jnp.ones((4, cfg.max_nodes), bool), jnp.arange(4) % 3)
        assert np.all(np.asarray(gamma) == 1.0) and np.all(np.asarray(beta) == 0.0)
    # ... so the policy matches the network without FiLM (a different XLA program, hence
    # allclose at float32 rounding) and the task id changes nothing (the same program: exact).
    np.testing.assert_allclose(on0[0], off0, rtol=1e-6, atol=1e-8)
    for a, b in zip(on0, on1):
        np.testing.assert_array_equal(a, b)
    # Once the FiLM parameters are non-zero, switching the task changes policy and value.
    perturbed = _perturb_film(params, 16)
    p0, p1 = family.both(perturbed, obs_t0), family.both(perturbed, obs_t1)
    assert np.abs(np.asarray(p0[0]) - np.asarray(p1[0])).max() > 1e-4
    assert np.abs(np.asarray(p0[2]) - np.asarray(p1[2])).min() > 1e-6


def test_film_context_mean_excludes_padded_nodes():
    """HN_task's morphology input is the mean over real nodes only."""
    cfg = FAMILIES["manimorph"]
    film = TaskFiLM(cfg, cfg.d_model, NUM_TASKS)
    rng = np.random.default_rng(17)
    c = np.asarray(rng.normal(size=(2, 5, cfg.context_dim)), np.float32)
    # World 0: 3 real nodes a, b, c and 2 padded slots. World 1: the same 3 nodes plus two
    # real copies of their mean, so its mean over 5 real nodes equals world 0's over 3.
    c[1, :3] = c[0, :3]
    c[1, 3:] = c[0, :3].mean(0)
    mask = jnp.asarray([[True, True, True, False, False], [True] * 5])
    task = jnp.asarray([2, 2])
    init = jax.jit(film.init)(jax.random.key(18, impl="unsafe_rbg"), jnp.asarray(c), mask, task)
    # Move every parameter off its init (the last FiLM layer starts at zero).
    params = jax.tree_util.tree_map(
        lambda x: x + 0.1 * np.cos(np.arange(x.size, dtype=np.float32)).reshape(x.shape), init
    )
    apply = jax.jit(film.apply)
    gamma, beta = apply(params, jnp.asarray(c), mask, task)
    assert not np.allclose(gamma, 1.0)  # the perturbed FiLM is not the identity
    np.testing.assert_allclose(gamma[0], gamma[1], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(beta[0], beta[1], rtol=1e-6, atol=1e-6)
    c_junk = c.copy()
    c_junk[0, 3:] = 1e4
    gamma_j, beta_j = apply(params, jnp.asarray(c_junk), mask, task)
    np.testing.assert_array_equal(gamma, gamma_j)
    np.testing.assert_array_equal(beta, beta_j)
    # The padded values matter if they are (wrongly) unmasked: the test can fail.
    gamma_u, _ = apply(params, jnp.asarray(c_junk), jnp.ones_like(mask), task)
    assert not np.allclose(gamma_u[0], gamma[0])


def test_masked_mean():
    x = jnp.asarray([[1.0, 2.0, 1e30, -1e30], [3.0, 5.0, 7.0, 9.0]])[..., None]
    m = jnp.asarray([[True, True, False, False], [True, True, True, True]])
    np.testing.assert_array_equal(common.masked_mean(x, m)[..., 0], [1.5, 6.0])


# ---------------------------------------------------------------------------- distributions


def test_log_prob_hand_computed_two_nodes():
    """2 nodes x A_SLOT: joint node uses slot 0, hand uses slots 0..5 (OSC) and 6 (gripper)."""
    mean = np.zeros((1, 2, A_SLOT), np.float32)
    log_std = np.zeros((1, 2, A_SLOT), np.float32)
    action = np.full((1, 2, A_SLOT), np.nan, np.float32)  # masked slots hold NaN
    act_mask = np.zeros((1, 2, A_SLOT), bool)
    mean[0, 0, 0], log_std[0, 0, 0], action[0, 0, 0] = 0.5, math.log(0.5), 1.0
    act_mask[0, 0, 0] = True
    mean[0, 1, 6], log_std[0, 1, 6], action[0, 1, 6] = -0.2, 0.0, 0.3
    act_mask[0, 1, 6] = True
    mean[0, 1, 2], log_std[0, 1, 2], action[0, 1, 2] = 0.1, math.log(2.0), -0.3
    act_mask[0, 1, 2] = True
    # N(1.0; 0.5, 0.5):   z = 1,    log p = -0.5 - log 0.5 - 0.5 log 2pi
    # N(0.3; -0.2, 1):    z = 0.5,  log p = -0.125 - 0 - 0.5 log 2pi
    # N(-0.3; 0.1, 2):    z = -0.2, log p = -0.02 - log 2 - 0.5 log 2pi
    half_log_2pi = 0.5 * math.log(2 * math.pi)
    expected = (-0.5 - math.log(0.5)) + (-0.125) + (-0.02 - math.log(2.0)) - 3 * half_log_2pi
    lp = distributions.log_prob(jnp.asarray(mean), jnp.asarray(log_std), jnp.asarray(action), jnp.asarray(act_mask))
    np.testing.assert_allclose(lp, [expected], rtol=1e-6)
    ent = distributions.entropy(jnp.asarray(log_std), jnp.asarray(act_mask))
    np.testing.assert_allclose(ent, [3 * (0.5 + half_log_2pi) + math.log(0.5) + math.log(2.0)], rtol=1e-6)


def test_masked_slots_contribute_exactly_zero():
    rng = np.random.default_rng(19)
    shape = (5, 12, A_SLOT)
    mean = rng.normal(size=shape).astype(np.float32)
    log_std = rng.normal(size=shape).astype(np.float32) * 0.3
    action = rng.normal(size=shape).astype(np.float32)
    act_mask = rng.random(shape) < 0.3
    act_mask[0] = False  # a world with no active slot

    @jax.jit
    def run(m, ls, a):
        grad = jax.grad(lambda m_: distributions.log_prob(m_, ls, a, act_mask).sum())(m)
        return distributions.log_prob(m, ls, a, act_mask), distributions.entropy(ls, act_mask), grad

    lp, ent, _ = run(mean, log_std, action)
    # Garbage in the masked slots of every input changes nothing.
    junk = lambda x: np.where(act_mask, x, np.float32(np.nan))
    lp_j, ent_j, g = run(junk(mean), junk(log_std), junk(action))
    np.testing.assert_array_equal(lp, lp_j)
    np.testing.assert_array_equal(ent, ent_j)
    assert lp[0] == 0.0 and ent[0] == 0.0
    # Reference: scipy-free per-slot Gaussian log density, summed over active slots only.
    ref = -0.5 * ((action - mean) / np.exp(log_std)) ** 2 - log_std - 0.5 * np.log(2 * np.pi)
    np.testing.assert_allclose(lp, np.where(act_mask, ref, 0).sum((1, 2)), rtol=1e-5, atol=1e-5)
    # Gradients through masked NaN slots stay finite, and are zero there.
    assert np.all(np.isfinite(g)) and np.all(np.asarray(g)[~act_mask] == 0.0)
    # Broadcast [A_SLOT] log_std (as stored in the params) gives the same entropy.
    ent_b = distributions.entropy(jnp.full((A_SLOT,), 0.2), act_mask)
    np.testing.assert_allclose(ent_b, act_mask.sum((1, 2)) * (0.5 + 0.5 * np.log(2 * np.pi) + 0.2), rtol=1e-6)
    kl_same = distributions.kl(mean, log_std, junk(mean), junk(log_std), act_mask)
    np.testing.assert_allclose(kl_same, 0.0, atol=1e-6)
    # KL(N(0, 1) || N(1, e^2)) per slot = 1 - 0 + (1 + 1) / (2 e^2) - 1/2.
    z = np.zeros(shape, np.float32)
    kl_01 = distributions.kl(z, z, z + 1.0, z + 1.0, act_mask)
    np.testing.assert_allclose(kl_01, act_mask.sum((1, 2)) * (0.5 + 1.0 / np.e**2), rtol=1e-5)


def test_sample_log_prob_consistency():
    """Samples have the requested moments, and mode is the mean."""
    mean = jnp.asarray([[[0.3, -0.5]]])
    log_std = jnp.log(jnp.asarray([[[0.2, 1.5]]]))
    keys = jax.random.split(jax.random.key(20), 4000)
    s = jax.vmap(lambda k: distributions.sample(k, mean, log_std))(keys)
    np.testing.assert_allclose(s.mean(0), mean, atol=0.06)
    np.testing.assert_allclose(s.std(0), jnp.exp(log_std), rtol=0.06)
    np.testing.assert_array_equal(distributions.mode(mean, log_std), mean)


# ---------------------------------------------------------------------------- configs


def test_param_counts(family):
    counts = family.nets.param_counts(family.params)
    leaves = lambda t: sum(x.size for x in jax.tree_util.tree_leaves(t))
    assert counts["total"] == counts["policy"] + counts["value"] == leaves(family.params)
    assert counts["policy"] == sum(v for k, v in counts.items() if k.startswith("policy/")) + A_SLOT
    if family.name != "metamorph":
        return
    cfg = family.nets.config
    d = cfg.d_model
    assert counts["policy/embed"] == (F_OBS + F_CTX + NUM_TASKS + 1) * d
    assert counts["policy/pos_embedding"] == cfg.max_nodes * d
    assert counts["policy/decoder"] == (d + 1) * A_SLOT and counts["value/decoder"] == d + 1
    assert counts["policy"] - counts["value"] == A_SLOT + (d + 1) * (A_SLOT - 1)  # log_std, wider decoder


def test_bad_inputs():
    cfg = FAMILIES["metamorph"]
    obs = make_obs(21)
    with pytest.raises(ValueError, match="valid choices: mean, all_nodes"):
        make_networks(ManiMorphConfig(variant="avg"), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=3)
    with pytest.raises(ValueError, match="valid choices: float32, bfloat16"):
        make_networks(MetaMorphConfig(dtype="fp16"), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=3)
    with pytest.raises(ValueError, match="num_heads=3 must divide d_model=16"):
        make_networks(tiny(MetaMorphConfig, num_heads=3), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=3)
    with pytest.raises(ValueError, match="valid choices: ManiMorphConfig, MetaMorphConfig, ModuMorphConfig"):
        make_networks(object(), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=3)
    with pytest.raises(ValueError, match="node-type one-hot"):
        make_networks(cfg, f_obs=F_OBS, f_ctx=3, num_tasks=3)
    with pytest.raises(ValueError, match=r"obs.tokens must be \[..., N, 7\]"):
        jax.eval_shape(make_networks(cfg, f_obs=7, f_ctx=F_CTX, num_tasks=3).init, jax.random.key(0), obs)
    with pytest.raises(ValueError, match="max_nodes"):
        jax.eval_shape(make_networks(dataclasses.replace(cfg, max_nodes=8), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=3).init, jax.random.key(0), obs)


def test_bfloat16_close_to_float32():
    family = build("manimorph")
    cfg = family.nets.config
    obs = make_obs(23)
    nets16 = make_networks(dataclasses.replace(cfg, dtype="bfloat16"), f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
    m32 = family.both(family.params, obs)[0]
    m16, ls16 = jax.jit(nets16.policy_apply)(family.params, obs)
    assert m16.dtype == jnp.float32 and ls16.dtype == jnp.float32
    scale = float(np.abs(m32).max())
    assert float(np.abs(m16 - m32).max()) < 0.05 * scale
    assert not np.array_equal(m16, m32)  # bf16 really ran


def test_bench_networks_cpu_smoke(tmp_path):
    """benchmarks/bench_networks.py runs on CPU with a tiny batch and writes JSON + markdown."""
    import importlib.util
    import json
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "bench_networks.py"
    spec = importlib.util.spec_from_file_location("bench_networks", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "bench"
    bench.main(["--tiny", "--batch", "4", "--groups", "2", "--iters", "1", "--warmup", "0", "--families", "metamorph", "--out", str(out)])
    result = json.loads((out / "bench_networks.json").read_text())
    (row,) = result["results"]
    assert row["family"] == "metamorph" and row["grad_finite"]
    assert row["params_total"] == row["params_policy"] + row["params_value"] > 0
    assert row["forward_worlds_per_s"] > 0 and row["grad_worlds_per_s"] > 0
    assert "| metamorph |" in (out / "bench_networks.md").read_text()
    with pytest.raises(SystemExit):
        bench.main(["--families", "nope", "--out", str(out)])
