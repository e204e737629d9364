"""Torch export (issue 7): Flax <-> Torch parity per family, the baked artefact, a fresh
torch-only process, and the CLI on checkpoints.

Parity: 1000 random padded inputs per family (real-node counts 0..N_MAX, garbage incl. NaN/inf
in padded slots, all three task ids), random non-trivial parameters, float32 on CPU, bar 1e-5
absolute on action mean, log-std and value. The sawyer_lift_osc artefact (tiny sizes, params
from nets.init plus noise so that hypernetworks and FiLM are not at their identity init) is
built once per session (`sawyer_export`) and shared with tests/test_robosuite_adapter.py.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import torch

from manimorph_jax import checkpoint, config, layout, ppo
from manimorph_jax.export import convert, torch_nets
from manimorph_jax.export import __main__ as export_cli
from manimorph_jax.networks import ManiMorphConfig, MetaMorphConfig, ModuMorphConfig, make_networks

# One intra-op thread: on the shared 2-core machine two threads made torch forwards up to 50x
# slower (spinning against the other processes).
torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parents[1]
RS_PY = os.environ.get("MANIMORPH_ROBOSUITE_PYTHON", str(ROOT / ".venv-robosuite" / "bin" / "python"))
TOL = 1e-5
N_PARITY = 1000
F_OBS, F_CTX, NUM_TASKS = 10, 12, 3  # small widths for the per-family parity (speed)


def tiny(cls, **kw):
    base = dict(d_model=16, num_layers=1, num_heads=2, ff_dim=32)
    if cls in (ManiMorphConfig, ModuMorphConfig):
        base.update(context_dim=16)
    if cls is ManiMorphConfig:
        base.update(task_embed_dim=8, film_hidden=(16,))
    base.update(kw)
    return cls(**base)


FAMILIES = {
    "manimorph": tiny(ManiMorphConfig),
    "all_nodes": tiny(ManiMorphConfig, variant="all_nodes"),
    "metamorph": tiny(MetaMorphConfig),
    "modumorph": tiny(ModuMorphConfig),
    # ablations through the same code paths: late fusion + a hidden decoder layer, plain attention
    "manimorph_late_fusion": tiny(ManiMorphConfig, late_fusion=True, decoder_hidden=(8,),
                                  context_attention=False),
}


def noisy(tree, seed: int, scale: float = 0.3):
    """Every leaf plus noise (kernels ~ scale / sqrt(fan_in)): hypernetwork generators, FiLM and
    biases leave their zero init, so every path of the network shapes the outputs."""
    rng = np.random.default_rng(seed)

    def one(x):
        x = np.asarray(x, np.float32)
        s = scale / np.sqrt(x.shape[0]) if x.ndim == 2 else scale / 3
        return (x + rng.normal(size=x.shape) * s).astype(np.float32)

    return jax.tree.map(one, tree)


def random_inputs(n: int, n_slots: int, seed: int, f_obs=F_OBS, f_ctx=F_CTX):
    """Padded observations: real-node counts 0..n_slots (base, joints, hand, object types),
    garbage (NaN, inf, 1e3) in padded slots, task ids 0..2."""
    rng = np.random.default_rng(seed)
    tokens = rng.normal(size=(n, n_slots, f_obs)).astype(np.float32) * 1e3
    context = rng.normal(size=(n, n_slots, f_ctx)).astype(np.float32) * 1e3
    tokens[..., 0] = np.inf
    context[..., 1] = np.nan
    context[..., 3] = 1.0  # padded slots even claim to be objects
    mask = np.zeros((n, n_slots), bool)
    real = rng.integers(3, n_slots + 1, size=n)
    special = np.array([0, 1, n_slots])  # empty world, base only, full
    real[: min(n, 3)] = special[: min(n, 3)]
    for i, r in enumerate(real):
        tokens[i, :r] = rng.normal(size=(r, f_obs))
        context[i, :r] = 0.0
        context[i, :r, 4:] = rng.normal(size=(r, f_ctx - 4))
        if r:
            context[i, 0, 0] = 1.0
        if r >= 3:
            context[i, 1:r - 2, 1] = 1.0
            context[i, r - 2, 2] = 1.0
            context[i, r - 1, 3] = 1.0
        mask[i, :r] = True
    return tokens, context, mask, rng.integers(0, NUM_TASKS, size=n).astype(np.int32)


def _obs(tokens, context, mask, task_id):
    n = tokens.shape[0]
    return layout.Obs(tokens=jnp.asarray(tokens), context=jnp.asarray(context),
                      node_mask=jnp.asarray(mask),
                      act_mask=jnp.ones(mask.shape + (layout.A_SLOT,), bool),
                      task_id=jnp.asarray(task_id), robot_id=jnp.zeros((n,), jnp.int32))


def _flax_forward(nets):
    return jax.jit(lambda p, o: nets.policy_apply(p, o) + (nets.value_apply(p, o),))


def _max_diff(a, b) -> float:
    return float(max(np.max(np.abs(np.asarray(x, np.float64) - np.asarray(y, np.float64)))
                     for x, y in zip(a, b)))


def _one_line(e) -> bool:
    return "\n" not in str(e).strip()


# ----------------------------------------------------------------------------- parity per family


@pytest.mark.parametrize("family", list(FAMILIES))
def test_torch_matches_flax_on_1000_padded_inputs(family):
    cfg = FAMILIES[family]
    nets = make_networks(cfg, f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
    batches = [random_inputs(N_PARITY, layout.N_MAX, seed=1)]
    if family == "manimorph_late_fusion":
        # fewer slots than max_nodes: the networks pad inside (one family: it is shared code)
        batches.append(random_inputs(100, 9, seed=2))
    abstract = jax.eval_shape(nets.init, jax.random.PRNGKey(0), _obs(*[x[:1] for x in batches[0]]))
    params = noisy(abstract_zeros(abstract), seed=3)
    spec = convert.network_spec(cfg, f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
    net = convert.actor_critic(params, spec)
    fwd = _flax_forward(nets)
    worst, scale = 0.0, 0.0
    for tokens, context, mask, task_id in batches:
        ref = fwd(params, _obs(tokens, context, mask, task_id))
        with torch.no_grad():
            out = net(*(torch.from_numpy(x) for x in (tokens, context, mask, task_id)))
        out = [o.numpy() for o in out]
        assert all(np.isfinite(o).all() for o in out)
        worst = max(worst, _max_diff(out, ref))
        scale = max(scale, float(np.abs(ref[0]).max()), float(np.abs(ref[2]).max()))
        # outputs must depend on the input (a constant network would pass trivially)
        assert np.std(np.asarray(ref[0])[mask]) > 0.05 and np.std(np.asarray(ref[2])) > 0.01
        assert np.all(out[0][~mask] == 0.0)
    assert worst < TOL, f"{family}: max |torch - flax| = {worst:.3g} (outputs up to {scale:.3g})"


def abstract_zeros(tree):
    return jax.tree.map(lambda s: np.zeros(s.shape, s.dtype), tree)


def test_layer_norm_is_flaxs():
    """Flax's epsilon (1e-6, not torch's 1e-5) matters where the variance is small."""
    import flax.linen as nn

    rng = np.random.default_rng(12)
    x = (rng.normal(size=(64, 16)) * np.logspace(-4, 1, 64)[:, None]).astype(np.float32)
    scale, bias = rng.normal(size=16).astype(np.float32), rng.normal(size=16).astype(np.float32)
    ref = nn.LayerNorm().apply({"params": {"scale": scale, "bias": bias}}, x)
    ln = torch_nets.LayerNorm(16)
    with torch.no_grad():
        ln.weight.copy_(torch.from_numpy(scale))
        ln.bias.copy_(torch.from_numpy(bias))
        out = ln(torch.from_numpy(x)).numpy()
        torch_default = torch.nn.functional.layer_norm(torch.from_numpy(x), (16,), ln.weight, ln.bias).numpy()
    assert np.abs(out - np.asarray(ref)).max() < 1e-5
    assert np.abs(torch_default - np.asarray(ref)).max() > 0.1  # torch's own (eps 1e-5) is not


def test_params_of_another_family_are_rejected():
    meta_nets = make_networks(FAMILIES["metamorph"], f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
    obs = _obs(*[x[:1] for x in random_inputs(1, layout.N_MAX, seed=0)])
    params = abstract_zeros(jax.eval_shape(meta_nets.init, jax.random.PRNGKey(0), obs))
    spec = convert.network_spec(FAMILIES["manimorph"], f_obs=F_OBS, f_ctx=F_CTX, num_tasks=NUM_TASKS)
    with pytest.raises(convert.ExportError) as e:
        convert.actor_critic(params, spec)
    assert _one_line(e.value) and "missing" in str(e.value)


# ----------------------------------------------------------------------------- the artefact

SAWYER_OVERRIDES = ["--net.d-model", "16", "--net.num-layers", "2", "--net.ff-dim", "32",
                    "--net.context-dim", "16", "--net.task-embed-dim", "8", "--ppo.num-envs", "2"]
_EXPORTS: dict = {}


def sawyer_cfg():
    return config.apply_overrides(config.get_experiment("sawyer_lift_osc"), SAWYER_OVERRIDES)


def sawyer_export(out_dir: Path) -> dict:
    """The sawyer_lift_osc network (tiny sizes) freshly initialised by nets.init, plus noise,
    with a random normaliser, exported once per session into out_dir/sawyer.pt."""
    if "sawyer" not in _EXPORTS:
        from manimorph_jax import env as env_lib
        from manimorph_jax import graph as graph_lib

        cfg = sawyer_cfg()
        env = env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(control="osc"))
        morph = convert.morphology_from_env(env)
        nets = make_networks(cfg.net, f_obs=graph_lib.F_OBS, f_ctx=graph_lib.F_CTX,
                             num_tasks=len(layout.TASKS))
        obs = layout.Obs(
            tokens=jnp.zeros((1, layout.N_MAX, nets.f_obs)), context=jnp.asarray(morph.context)[None],
            node_mask=jnp.asarray(morph.node_mask)[None], act_mask=jnp.asarray(morph.act_mask)[None],
            task_id=jnp.zeros((1,), jnp.int32), robot_id=jnp.zeros((1,), jnp.int32))
        params = jax.jit(nets.init)(jax.random.key(0, impl="unsafe_rbg"), obs)
        # small noise: the raw context holds values up to ~80 (torque limits), which the
        # hypernetworks turn into large generated weights
        params = noisy(jax.device_get(params), seed=4, scale=0.03)
        rng = np.random.default_rng(5)
        norm = dict(normalize=True, obs_clip=cfg.ppo.obs_clip,
                    obs_mean=rng.normal(size=(layout.N_MAX, nets.f_obs)).astype(np.float32) * 0.1,
                    obs_std=rng.uniform(0.3, 3.0, size=(layout.N_MAX, nets.f_obs)).astype(np.float32))
        paths, meta = convert.export_policy(Path(out_dir) / "sawyer.pt", nets=nets, params=params,
                                            morph=morph, **norm)
        _EXPORTS["sawyer"] = dict(paths=paths, meta=meta, nets=nets, params=params, morph=morph,
                                  norm=norm, env=env, cfg=cfg)
    return _EXPORTS["sawyer"]


@pytest.fixture(scope="module")
def sawyer(tmp_path_factory):
    return sawyer_export(tmp_path_factory.mktemp("export"))


def _scene_like_inputs(morph, n: int, seed: int):
    """Raw N(0, 2) tokens (normalised, some beyond obs_clip) and perturbed object rows."""
    rng = np.random.default_rng(seed)
    tokens = 2.0 * rng.normal(size=(n,) + morph.context.shape[:1] + (50,)).astype(np.float32)
    tokens = np.where(morph.node_mask[None, :, None], tokens, 0.0).astype(np.float32)
    obj = np.repeat(morph.context[morph.object_node][None], n, 0)
    c0 = 24
    obj[:, c0 + 5:c0 + 8] *= rng.uniform(0.9, 1.1, size=(n, 3))  # cube half sizes
    obj[:, c0 + 8] *= rng.uniform(0.7, 1.3, size=n)  # mass
    return tokens, obj.astype(np.float32)


@pytest.fixture(scope="module")
def sawyer_parity(sawyer):
    """1000 inputs, the Flax outputs for them and the saved program's (loaded from its file)."""
    module, meta = torch_nets.load_policy(str(sawyer["paths"]["program"]))
    tokens, obj = _scene_like_inputs(sawyer["morph"], N_PARITY, seed=6)
    ref = convert.flax_reference(sawyer["nets"], sawyer["params"], sawyer["morph"], tokens, obj,
                                 **sawyer["norm"])
    with torch.no_grad():
        out = [o.numpy() for o in module(torch.from_numpy(tokens), torch.from_numpy(obj))]
    return dict(module=module, meta=meta, tokens=tokens, obj=obj, ref=ref, out=out)


def test_exported_program_matches_flax(sawyer, sawyer_parity):
    p, norm = sawyer_parity, sawyer["norm"]
    out, ref = p["out"], p["ref"]
    assert [o.shape for o in out] == [(N_PARITY, 12, 7), (N_PARITY, 12, 7), (N_PARITY,)]
    worst = _max_diff(out, ref)
    assert worst < TOL, f"max |torch - flax| = {worst:.3g}"
    assert np.std(ref[0][:, sawyer["morph"].node_mask]) > 0.05 and np.std(ref[2]) > 0.05
    assert max(np.abs(r).max() for r in ref) < 20.0  # outputs of the scale a policy has
    normalised = (p["tokens"] - norm["obs_mean"]) / norm["obs_std"]
    assert (np.abs(normalised) > norm["obs_clip"]).any()  # the clip is exercised
    # the object row is an input: changing it changes the outputs
    with torch.no_grad():
        moved = p["module"](torch.from_numpy(p["tokens"][:8]), torch.from_numpy(p["obj"][:8] * 1.5))
    assert np.abs(moved[0].numpy() - out[0][:8]).max() > 1e-4
    assert p["meta"]["self_check"]["max_abs_diff_exported"] < TOL


def test_export_files_and_metadata(sawyer, sawyer_parity):
    paths, meta = sawyer["paths"], sawyer["meta"]
    assert json.loads(paths["json"].read_text()) == meta == sawyer_parity["meta"]
    assert meta["network"]["family"] == "manimorph" and meta["group"]["robot"] == "Sawyer"
    assert meta["morphology"]["object_node"] == 9 and meta["morphology"]["task"] == "lift"
    rs = meta["robosuite"]
    assert rs["joint_nodes"] == list(range(1, 8)) and rs["hand_node"] == 8
    assert rs["eef_site"] == "gripper0_right_grip_site" and rs["object"]["body"] == "cube_main"
    assert meta["forward"].startswith("forward(tokens")
    # the state_dict file + the torch_nets source stored in the program file rebuild the module
    ns: dict = {}
    exec(compile(torch_nets.load_torch_nets(str(paths["program"])), "torch_nets.py", "exec"), ns)
    state = torch.load(paths["state_dict"], weights_only=True)
    rebuilt = ns["exported_policy_from_state"](meta, state)
    np.testing.assert_array_equal(state["buffers"]["obs_std"].numpy(), sawyer["norm"]["obs_std"])
    with torch.no_grad():
        out = rebuilt(torch.from_numpy(sawyer_parity["tokens"]), torch.from_numpy(sawyer_parity["obj"]))
    assert _max_diff([o.numpy() for o in out], sawyer_parity["ref"]) < TOL


FRESH = r"""
import importlib.util, json, sys
import numpy as np, torch
torch.set_num_threads(1)
assert importlib.util.find_spec("jax") is None, "jax is importable"
assert importlib.util.find_spec("manimorph_jax") is None, "manimorph_jax is importable"
program, data = sys.argv[1], np.load(sys.argv[2])
extra = {"config.json": "", "torch_nets.py": ""}
with open(program, "rb") as f:
    ep = torch.export.load(f, extra_files=extra)
meta = json.loads(extra["config.json"])
with torch.no_grad():
    out = ep.module()(torch.from_numpy(data["tokens"]), torch.from_numpy(data["object_context"]))
ns = {}
exec(compile(extra["torch_nets.py"], "torch_nets.py", "exec"), ns)
state = torch.load(program.rsplit(".", 1)[0] + ".state_dict.pt", weights_only=True)
with torch.no_grad():
    out2 = ns["exported_policy_from_state"](meta, state)(torch.from_numpy(data["tokens"]),
                                                        torch.from_numpy(data["object_context"]))
def diff(o, key):
    return max(float(np.abs(x.numpy().astype(np.float64) - data[k + key]).max())
               for x, k in zip(o, ("mean", "log_std", "value")))
print(json.dumps({"program_vs_flax": diff(out, "_flax"), "program_vs_torch": diff(out, "_torch"),
                  "state_dict_vs_flax": diff(out2, "_flax"), "family": meta["network"]["family"],
                  "modules": sorted(m for m in sys.modules if m.split(".")[0] in ("jax", "manimorph_jax"))}))
"""


def test_fresh_torch_only_process_reproduces_outputs(sawyer, sawyer_parity, tmp_path):
    if not Path(RS_PY).exists():
        pytest.fail(f"robosuite venv python {RS_PY} is missing; run `make venv-robosuite`")
    p = sawyer_parity
    data = tmp_path / "expected.npz"
    n = 256  # of the 1000
    np.savez(data, tokens=p["tokens"][:n], object_context=p["obj"][:n],
             **{f"{k}_flax": v[:n] for k, v in zip(("mean", "log_std", "value"), p["ref"])},
             **{f"{k}_torch": v[:n] for k, v in zip(("mean", "log_std", "value"), p["out"])})
    # -I: isolated (no PYTHONPATH, no user site); the robosuite venv has torch but no jax.
    proc = subprocess.run([RS_PY, "-I", "-c", FRESH, str(sawyer["paths"]["program"]), str(data)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    if proc.returncode and "No module named 'torch'" in proc.stderr:
        pytest.fail("torch is not installed in the robosuite venv (tools/requirements-robosuite.txt)")
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["modules"] == [] and res["family"] == "manimorph"
    assert res["program_vs_flax"] < TOL and res["state_dict_vs_flax"] < TOL
    assert res["program_vs_torch"] < 1e-6


# ----------------------------------------------------------------------------- checkpoints and CLI


def test_read_checkpoint_matches_checkpoint_restore(tmp_path):
    """A whole training state (the smoke experiment's reacher env, optimiser, normaliser): the
    partial reader returns what checkpoint.restore does."""
    from manimorph_jax.reacher import Reacher

    cfg = config.apply_overrides(config.get_experiment("smoke"), ["--ppo.num-envs", "4"])
    env = Reacher(groups=tuple((g.robot, g.task, g.control, cfg.envs_per_group) for g in cfg.env.groups))
    env_state = jax.jit(env.reset)(jax.random.PRNGKey(0))
    nets = make_networks(cfg.net, f_obs=env.f_obs, f_ctx=env.f_ctx, num_tasks=env.num_tasks)
    params = jax.jit(nets.init)(jax.random.key(1, impl="unsafe_rbg"), jax.tree.map(lambda x: x[:1], env_state.obs))
    params = noisy(jax.device_get(params), seed=11)
    rng = np.random.default_rng(0)
    norm = ppo.init_normalizer(env.f_obs)
    norm = norm.replace(mean=jnp.asarray(rng.normal(size=norm.mean.shape), jnp.float32),
                        std=jnp.asarray(rng.uniform(0.5, 2.0, size=norm.std.shape), jnp.float32))
    state = ppo.TrainState(params=params, opt_state=jax.jit(ppo.make_optimizer(cfg.ppo)[0].init)(params),
                           normalizer=norm, env_state=env_state, episode=ppo.EpisodeStats.zeros(4),
                           key=jax.random.PRNGKey(2), iteration=jnp.asarray(3, jnp.int32))
    run = tmp_path / "smoke" / "run"
    run.mkdir(parents=True)
    config.save_json(cfg, run / "config.json")
    mngr = checkpoint.manager(run / "checkpoints", 2)
    checkpoint.save(mngr, 3, state)
    mngr.close()
    data = convert.read_checkpoint(run)
    restored, step = checkpoint.restore(run / "checkpoints", state)
    assert data.step == step == 3
    assert jax.tree.structure(data.params) == jax.tree.structure(jax.device_get(restored.params))
    for a, b in zip(jax.tree.leaves(data.params), jax.tree.leaves(restored.params)):
        np.testing.assert_array_equal(a, np.asarray(b))
    np.testing.assert_array_equal(data.obs_mean, np.asarray(restored.normalizer.mean))
    np.testing.assert_array_equal(data.obs_std, np.asarray(restored.normalizer.std))
    np.testing.assert_array_equal(data.obs["context"], np.asarray(restored.env_state.obs.context))
    assert convert.read_checkpoint(run / "checkpoints" / "3").step == 3
    with pytest.raises(checkpoint.CheckpointError) as e:
        convert.read_checkpoint(run, step=5)
    assert _one_line(e.value) and "steps: [3]" in str(e.value)

    # The run's policy file of the same iteration is preferred; a named step still reads Orbax.
    other = state.replace(params=noisy(params, seed=12))
    checkpoint.save_policy(run / checkpoint.POLICY_FILE, other)
    data = convert.read_checkpoint(run)
    assert data.source == run / checkpoint.POLICY_FILE
    for a, b in zip(jax.tree.leaves(data.params), jax.tree.leaves(other.params)):
        np.testing.assert_array_equal(a, np.asarray(b))
    np.testing.assert_array_equal(data.obs_std, np.asarray(norm.std))
    named = convert.read_checkpoint(run / "checkpoints" / "3")
    assert named.source != data.source
    np.testing.assert_array_equal(jax.tree.leaves(named.params)[0], np.asarray(jax.tree.leaves(params)[0]))
    # A policy file of another iteration (a run stopped between the two writes) is not used.
    checkpoint.save_policy(run / checkpoint.POLICY_FILE, other.replace(iteration=jnp.asarray(2, jnp.int32)))
    assert convert.read_checkpoint(run).source == run / "checkpoints" / "3"


def _minimal_mjx_checkpoint(run: Path, sawyer: dict, tamper: bool = False, policy_only: bool = False) -> None:
    """A TrainState with the sawyer_lift_osc config's params, normaliser and observation (the
    leaves an export reads; optimiser and env state are left out to skip the MJX trainer).
    policy_only: config.json and the policy file alone, as a GPU job sends a run back."""
    cfg, morph = sawyer["cfg"], sawyer["morph"]
    b = cfg.ppo.num_envs
    context = np.repeat(morph.context[None], b, 0)
    context[:, morph.object_node, 24 + 5:24 + 8] *= 1.02  # a sampled cube size
    if tamper:
        context[:, 3, 9] += 0.5  # a joint's damping: not what the scene says
    obs = layout.Obs(
        tokens=jnp.asarray(np.random.default_rng(9).normal(size=(b, 12, 50)), jnp.float32),
        context=jnp.asarray(context), node_mask=jnp.asarray(np.repeat(morph.node_mask[None], b, 0)),
        act_mask=jnp.asarray(np.repeat(morph.act_mask[None], b, 0)),
        task_id=jnp.full((b,), morph.task_id, jnp.int32), robot_id=jnp.full((b,), 3, jnp.int32))
    norm = ppo.init_normalizer(50)
    norm = norm.replace(mean=jnp.asarray(sawyer["norm"]["obs_mean"]), std=jnp.asarray(sawyer["norm"]["obs_std"]))
    state = ppo.TrainState(params=sawyer["params"], opt_state={}, normalizer=norm, env_state={"obs": obs},
                           episode=ppo.EpisodeStats.zeros(b), key=jax.random.PRNGKey(0),
                           iteration=jnp.asarray(7, jnp.int32))
    run.mkdir(parents=True)
    config.save_json(cfg, run / "config.json")
    (run / "eval_summary.json").write_text(json.dumps({"eval/success": 0.25, "eval/episodes": 32.0}))
    if policy_only:
        checkpoint.save_policy(run / checkpoint.POLICY_FILE, state)
        return
    mngr = checkpoint.manager(run / "checkpoints", 1)
    checkpoint.save(mngr, 7, state)
    mngr.close()


def test_cli_exports_an_mjx_checkpoint(sawyer, tmp_path, capsys):
    run = tmp_path / "sawyer_lift_osc" / "run"
    _minimal_mjx_checkpoint(run, sawyer)
    out = tmp_path / "cli.pt"
    assert export_cli.main(["--ckpt", str(run), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "sawyer_lift_osc step 7" in printed and "self-check" in printed
    module, meta = torch_nets.load_policy(str(out))
    assert meta["source"]["step"] == 7 and meta["mjx_eval"]["eval/success"] == 0.25
    assert meta["robosuite"]["robot"] == "Sawyer" and meta["normalizer"]["enabled"]
    state = torch.load(out.with_suffix(".state_dict.pt"), weights_only=True)
    np.testing.assert_array_equal(state["buffers"]["obs_mean"].numpy(), sawyer["norm"]["obs_mean"])
    # the nominal scene context is baked; the checkpoint's sampled object columns are not
    np.testing.assert_allclose(state["buffers"]["context"].numpy(), sawyer["morph"].context)
    assert meta["self_check"]["max_abs_diff_exported"] < TOL
    # same params, normaliser and morphology as the library export: same outputs
    tokens, obj = _scene_like_inputs(sawyer["morph"], 8, seed=10)
    with torch.no_grad():
        a = module(torch.from_numpy(tokens), torch.from_numpy(obj))
        b = torch_nets.load_policy(str(sawyer["paths"]["program"]))[0](torch.from_numpy(tokens),
                                                                       torch.from_numpy(obj))
    assert _max_diff([x.numpy() for x in a], [y.numpy() for y in b]) < 1e-6

    # A run sent back without checkpoints/: params from its policy file, self-check on env resets.
    lean = tmp_path / "sawyer_lift_osc" / "lean"
    _minimal_mjx_checkpoint(lean, sawyer, policy_only=True)
    assert export_cli.main(["--ckpt", str(lean), "--out", str(tmp_path / "lean.pt")]) == 0
    assert "sawyer_lift_osc step 7" in capsys.readouterr().out
    lean_module, lean_meta = torch_nets.load_policy(str(tmp_path / "lean.pt"))
    assert lean_meta["source"]["check_inputs"] == "env reset" and meta["source"]["check_inputs"] == "checkpoint"
    assert lean_meta["self_check"]["max_abs_diff_exported"] < TOL
    with torch.no_grad():
        c = lean_module(torch.from_numpy(tokens), torch.from_numpy(obj))
    assert _max_diff([x.numpy() for x in a], [z.numpy() for z in c]) < 1e-6

    bad = tmp_path / "sawyer_lift_osc" / "tampered"
    _minimal_mjx_checkpoint(bad, sawyer, tamper=True)
    assert export_cli.main(["--ckpt", str(bad), "--out", str(tmp_path / "bad.pt")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "differs from the scene's" in err


def test_bad_cli_inputs_are_one_line_errors(tmp_path, capsys):
    assert export_cli.main(["--ckpt", str(tmp_path / "nope"), "--out", str(tmp_path / "p.pt")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "neither a run directory" in err
    with pytest.raises(convert.ExportError) as e:
        convert.paths_for(tmp_path / "policy.onnx")
    assert _one_line(e.value) and ".pt" in str(e.value)
    groups = config.get_experiment("multi_osc").env.groups
    with pytest.raises(convert.ExportError) as e:
        convert.parse_group(None, groups)
    assert _one_line(e.value) and "Sawyer:lift:osc" in str(e.value)
    with pytest.raises(convert.ExportError) as e:
        convert.parse_group("Sawyer:lift:jnt", groups)
    assert _one_line(e.value) and "valid choices" in str(e.value)
    assert convert.parse_group("iiwa:DOOR:osc", groups) == [
        f"{g.robot}:{g.task}:{g.control}" for g in groups].index("IIWA:door:osc")
