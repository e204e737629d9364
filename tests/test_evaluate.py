"""Batch evaluation, checkpoint loading, generalisation grid, learning curves and the report.

The evaluator is tested against known policies, not trusted:
  - MJX Sawyer Lift (OSC), one compiled rollout shared by every MJX test: the scripted
    pick-and-lift (manimorph_jax.scripted) lifts the cube, the zero policy never does; the
    recorded states render a frame with the cube lifted where it is projected.
  - The pure-JAX reacher (the smoke experiment's env, compiles in seconds): the zero policy's
    return is hand-computed from the reset state, and the network policy's per-world results
    equal those of a plain Python loop over env.step (deterministic and stochastic).
  - The CLI on a freshly initialised smoke checkpoint, and its one-line errors.
Statistics, tables, the generalisation model variation, plots and the report use
hand-computed values.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import shutil

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from manimorph_jax import checkpoint, config, evaluate, generalize, plots, report, scripted, train
from manimorph_jax.networks import distributions

# ----------------------------------------------------------------------------- MJX Lift oracle

LIFT_WORLDS = 6  # worlds 0-3 scripted (gain 1), 4-5 zero policy (gain 0): one run, one compile
LIFT_STEPS = 45  # the scripted lift succeeds after 27-37 steps (measured, 4 worlds, seed 0)
GAIN = jnp.asarray([1.0, 1.0, 1.0, 1.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def lift_rollout():
    """(env, EpisodeResults [6], trace) of the scripted/zero policies on MJX Sawyer Lift."""
    from manimorph_jax import render

    cfg = evaluate.eval_config(config.get_experiment("sawyer_lift_osc"), LIFT_STEPS)
    env = train.make_env(cfg, LIFT_WORLDS)
    fn = evaluate.make_rollout_fn(env, evaluate.scripted_policy(scripted.lift_policy), LIFT_STEPS,
                                  record=render.group_recorder(0, LIFT_WORLDS))
    res, trace = fn(scripted.LiftParams(gain=GAIN), jax.random.PRNGKey(0))
    return env, jax.device_get(res), jax.device_get(trace)


@pytest.mark.slow
def test_scripted_lift_succeeds_and_zero_policy_fails(lift_rollout):
    env, res, _ = lift_rollout
    slices = [evaluate.GroupSlice("Sawyer", "lift", "osc", 0, 4, "scripted"),
              evaluate.GroupSlice("Sawyer", "lift", "osc", 4, 2, "zero")]
    rows = {r["variant"]: r for r in evaluate.summarize_groups(res, slices)}
    # Measured 4/4 (first success at steps 27-37); the zero policy never lifts anything.
    assert rows["scripted"]["successes"] >= 3, rows
    assert rows["zero"]["successes"] == 0, rows
    assert np.all(res.length == LIFT_STEPS)  # Lift never terminates; no truncation before T
    won = res.first_success[:4][res.success[:4] > 0]
    assert np.all((won >= 10) & (won <= LIFT_STEPS)), res.first_success
    # Lifted cubes pay robosuite's 2.25 (scaled to 1) per step: far more than reaching alone.
    assert rows["scripted"]["return_mean"] > 10 * rows["zero"]["return_mean"], rows
    assert rows["scripted"]["success_lo"] > 0.0 and rows["zero"]["success_hi"] < 1.0


@pytest.mark.slow
def test_recorded_states_render_the_lifted_cube(lift_rollout):
    from manimorph_jax import render

    env, res, trace = lift_rollout
    e = env.multi.groups[0].env
    adr = e.task.idx.obj_qpos
    qpos = trace["qpos"]  # [T + 1, 6, nq]; index t = state after step t
    w = int(np.argmax(res.success[:4]))
    alive = trace["alive"][:, w] > 0  # the last entry is already the next episode's reset
    t = int(np.argmax(np.where(alive, qpos[:, w, adr + 2], -np.inf)))
    z0, z1, top = qpos[0, w, adr + 2], qpos[t, w, adr + 2], e.task.idx.table_top_z
    assert z0 < top + 0.04 < z1, (z0, z1, top)  # robosuite's success: 4 cm above the table top
    assert t >= res.first_success[w]
    # The zero-policy worlds' cubes stay on the table.
    np.testing.assert_allclose(qpos[-2, 4:, adr + 2], qpos[0, 4:, adr + 2], atol=0.02)
    assert np.all(qpos[:-1, 4:, adr + 2] < top + 0.04)
    with render.FrameRenderer(e.scene.mj_model, 160, 120, camera="frontview") as fr:
        img0 = fr.render(qpos[0, w])
        p0 = fr.project(qpos[0, w, adr:adr + 3][None])[0]
        img1 = fr.render(qpos[t, w])
        p1 = fr.project(qpos[t, w, adr:adr + 3][None])[0]
    for img, (c, r) in ((img0, p0), (img1, p1)):
        patch = img[int(r) - 1:int(r) + 2, int(c) - 1:int(c) + 2].reshape(-1, 3).astype(int)
        # The cube is red (rgba .5 0 0 lit): red dominates at its projected centre and around
        # it (the fingers, dark blue, may cover part of the 3 x 3 patch of a grasped cube).
        red = (patch[:, 0] > 60) & (patch[:, 0] > 3 * patch[:, 1:].max(1))
        assert red[4] and red.sum() >= 5, patch
    assert p1[1] < p0[1] - 1.0  # lifted: higher in the image
    # The rendered arm moved with the state: the frames differ around the gripper.
    assert np.abs(img1.astype(int) - img0.astype(int)).sum() > 0
    assert np.all(trace["alive"][:-1] == 1.0) and np.all(trace["alive"][-1] == 0.0)


# ----------------------------------------------------------------------------- reacher oracles

SMOKE = config.get_experiment("smoke")
REACHER_STEPS = 12
REACHER_WORLDS = 8


def _evaluator():
    """The smoke experiment's evaluator (cached in evaluate: the CLI test reuses its compile)."""
    return evaluate.build_evaluator(SMOKE, REACHER_WORLDS, REACHER_STEPS)


def test_zero_policy_return_is_hand_computed_on_reacher():
    from manimorph_jax import reacher

    env = _evaluator().env
    fn = evaluate.make_rollout_fn(env, evaluate.scripted_policy(scripted.zero_policy), REACHER_STEPS)
    key = jax.random.PRNGKey(3)
    res, trace = fn(None, key)
    assert trace is None
    # Zero action: the arm never moves, so every step's reward is 1 - tanh(2 d0).
    state0 = jax.jit(env.reset)(jax.random.split(key)[0])
    d0 = np.asarray(state0.metrics["env/distance"])
    # atol: float32's 1 - tanh near 1 keeps only a few digits (world 5 returns 0.034, 12 steps of
    # 0.0028); a missed or extra step moves a return by >= 0.0028.
    np.testing.assert_allclose(res.ret, REACHER_STEPS * (1 - np.tanh(reacher.REACH_SCALE * d0)),
                               rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(res.success, (d0 < reacher.SUCCESS_DIST).astype(np.float32))
    np.testing.assert_array_equal(res.length, np.full(REACHER_WORLDS, REACHER_STEPS))


@functools.lru_cache(maxsize=None)
def _oracle_fns():
    """Jitted single steps for the host-loop oracle (no scan, numpy bookkeeping)."""
    from manimorph_jax import ppo

    ev = _evaluator()
    clip = SMOKE.ppo.obs_clip

    def act(params, norm, obs, key, noise):
        mean, log_std = ev.nets.policy_apply(params, ppo.normalize_obs(obs, norm, clip))
        return mean + noise * (distributions.sample(key, mean, log_std) - mean)

    return jax.jit(ev.env.reset), jax.jit(ev.env.step), jax.jit(act)


def _host_loop(params, norm, key, noise):
    reset, step, act = _oracle_fns()
    k_reset, k_act = jax.random.split(key)
    state = reset(k_reset)
    keys = jax.random.split(k_act, REACHER_STEPS)
    b = REACHER_WORLDS
    alive, ret, succ, length = np.ones(b), np.zeros(b), np.zeros(b), np.zeros(b)
    for t in range(REACHER_STEPS):
        state = step(state, act(params, norm, state.obs, keys[t], noise))
        r, s = np.asarray(state.reward), np.asarray(state.metrics["env/success"])
        ret += alive * r
        length += alive
        succ = np.maximum(succ, alive * s)
        alive = alive * (1 - np.maximum(np.asarray(state.done), np.asarray(state.truncation)))
    return ret, succ, length


@functools.lru_cache(maxsize=None)
def _smoke_state():
    """A smoke TrainState with random network weights and a non-trivial normaliser.

    Built from the experiment's abstract state (no network-init compile: that alone takes
    ~20 s on the 2-core CPU); the evaluator treats it like any trained checkpoint.
    """
    from manimorph_jax import ppo

    abstract = train.build(SMOKE).fns.abstract_state()
    leaves, treedef = jax.tree_util.tree_flatten(abstract)
    state = jax.tree_util.tree_unflatten(treedef, [jnp.zeros(x.shape, x.dtype) for x in leaves])
    p_leaves, p_def = jax.tree_util.tree_flatten(state.params)
    keys = jax.random.split(jax.random.PRNGKey(11), len(p_leaves))
    params = jax.tree_util.tree_unflatten(p_def, [0.3 * jax.random.normal(k, x.shape, x.dtype)
                                                  for k, x in zip(keys, p_leaves)])
    state0 = _oracle_fns()[0](jax.random.PRNGKey(2))
    norm = ppo.update_normalizer(ppo.init_normalizer(state0.obs.tokens.shape[-1]),
                                 state0.obs.tokens, state0.obs.node_mask)
    return state.replace(params=params, normalizer=norm)


def _params(key):
    del key
    st = _smoke_state()
    return st.params, st.normalizer


@pytest.mark.parametrize("noise", [0.0, 1.0], ids=["deterministic", "stochastic"])
def test_network_eval_matches_host_loop(noise):
    key = jax.random.PRNGKey(5)
    params, norm = _params(key)
    res, _ = _evaluator().rollout((params, norm, jnp.asarray(noise, jnp.float32)), key)
    ret, succ, length = _host_loop(params, norm, key, jnp.asarray(noise, jnp.float32))
    np.testing.assert_allclose(res.ret, ret, rtol=1e-4, atol=1e-4)
    np.testing.assert_array_equal(res.success, succ)
    np.testing.assert_array_equal(res.length, length)


def test_network_policy_runs_the_networks_once_per_morphology_group():
    """The network policy binds to the env it rolls out: once per group of one morphology
    (the host-loop oracle above applies the networks per world on the smoke env's one
    group); a two-group reacher rolled out whole (as videos are) equals the per-world run."""
    import remote_parts

    from manimorph_jax.reacher import Reacher

    ev = _evaluator()
    policy = evaluate.network_policy(ev.nets, SMOKE.ppo)
    per_world = evaluate.network_policy(
        ev.nets, dataclasses.replace(SMOKE.ppo, share_morphology=False))
    assert policy.for_env(ev.env).groups == 1
    env = Reacher(groups=remote_parts.REACHER_GROUPS, episode_length=REACHER_STEPS)
    assert policy.for_env(env).groups == len(env.parts()) == 2
    assert all(policy.for_env(sub).groups == 1 for sub, _, _ in env.parts())
    assert per_world.for_env(env).groups == 0
    key = jax.random.PRNGKey(4)
    params, norm = _params(key)
    params = (params, norm, jnp.float32(1.0))
    run = lambda pol: jax.jit(lambda p, k: evaluate.rollout_episodes(
        env, pol, p, k, REACHER_STEPS, record=lambda s: {"reward": s.reward}))(params, key)
    (a, ta), (b, tb) = run(policy), run(per_world)
    np.testing.assert_allclose(ta["reward"], tb["reward"], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(a.ret, b.ret, rtol=1e-4, atol=1e-4)
    np.testing.assert_array_equal(a.length, b.length)
    assert float(np.abs(np.asarray(a.ret)).sum()) > 0


def test_stochastic_differs_from_deterministic_and_both_reuse_one_compile():
    key = jax.random.PRNGKey(5)
    params, norm = _params(key)
    fn = _evaluator().rollout
    det, _ = fn((params, norm, jnp.float32(0.0)), key)
    det2, _ = fn((params, norm, jnp.float32(0.0)), jax.random.fold_in(key, 1))
    sto, _ = fn((params, norm, jnp.float32(1.0)), key)
    assert not np.allclose(det.ret, sto.ret)
    assert not np.allclose(det.ret, det2.ret)  # other resets
    assert fn.cache_size() == 1


# ----------------------------------------------------------------------------- CLI on a checkpoint


@pytest.fixture(scope="module")
def smoke_ckpt(tmp_path_factory):
    """A smoke run directory holding `_smoke_state()` as checkpoint 0."""
    tmp = tmp_path_factory.mktemp("evalrun")
    cfg = dataclasses.replace(SMOKE, run=dataclasses.replace(SMOKE.run, out_dir=str(tmp), name="init",
                                                              tensorboard=False))
    run = train.new_run_dir(cfg)
    run.mkdir(parents=True)
    state = _smoke_state()
    config.save_json(cfg, run / "config.json")
    mngr = checkpoint.manager(run / "checkpoints", 2)
    checkpoint.save(mngr, 0, state)
    mngr.close()
    checkpoint.save_policy(run / checkpoint.POLICY_FILE, state)
    return run, state


def test_cli_writes_json_csv_and_table(smoke_ckpt, tmp_path, capsys):
    run, state = smoke_ckpt
    args = ["--episodes", "10", "--max-worlds-per-group", str(REACHER_WORLDS),
            "--episode-length", str(REACHER_STEPS)]
    # A step directory restores the orbax checkpoint; the run directory reads policy.msgpack.
    for src, out in ((run / "checkpoints" / "0", tmp_path / "ev"), (run, tmp_path / "ev2")):
        rc = evaluate.main([str(src), *args, "--out", str(out)])
        assert rc == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "ev" / "eval.json").read_text())
    data2 = json.loads((tmp_path / "ev2" / "eval.json").read_text())
    assert data["source"].endswith("checkpoints/0") and data2["source"].endswith(checkpoint.POLICY_FILE)
    assert data2["results"] == data["results"]
    assert data["step"] == 0 and data["episodes"] == 10 and data["episode_length"] == REACHER_STEPS
    assert set(data["results"]) == set(evaluate.MODES)
    rows = data["results"]["deterministic"]
    assert [r["group"] for r in rows] == ["Sawyer_lift_osc"] and rows[0]["episodes"] == 10
    with (tmp_path / "ev" / "eval.csv").open() as f:
        assert len(list(csv.DictReader(f))) == 2  # modes x groups
    md = (tmp_path / "ev" / "eval.md").read_text()
    assert "| Method | OSC Lift | OSC Door | OSC Wipe | JNT Lift | JNT Door | JNT Wipe |" in md
    # The rounds (2 x 8 worlds, 10 kept) equal evaluating the saved state directly, and the
    # CLI reused the tests' compiled evaluator (same experiment, worlds and length).
    key = jax.random.fold_in(jax.random.PRNGKey(SMOKE.seed), 0xE7A1)
    direct = evaluate.evaluate_state(_evaluator(), state, key, 10, ("deterministic",))["deterministic"][0]
    assert direct["return_mean"] == pytest.approx(rows[0]["return_mean"], rel=1e-6)
    assert _evaluator().rollout.cache_size() == 1


def test_cli_errors_are_one_line(smoke_ckpt, tmp_path, capsys):
    run, _ = smoke_ckpt
    assert evaluate.main([str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such run" in err
    (tmp_path / "notarun").mkdir()
    assert evaluate.main([str(tmp_path / "notarun")]) == 2
    assert "neither a run directory" in capsys.readouterr().err
    assert evaluate.main([str(run), "--modes", "greedy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "valid: deterministic, stochastic" in err
    bad = tmp_path / "corrupt"
    shutil.copytree(run, bad)
    for f in (bad / "checkpoints" / "0").rglob("*"):
        if f.is_file() and "metadata" not in f.name:
            f.write_bytes(b"\0garbage")
    assert evaluate.main([str(bad / "checkpoints" / "0")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot restore checkpoint" in err, err
    (bad / checkpoint.POLICY_FILE).write_bytes(b"\x93garbage")
    assert evaluate.main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot read policy file" in err, err


# ----------------------------------------------------------------------------- statistics, tables


def test_wilson_interval_known_values():
    # Published 95 % Wilson intervals (Newcombe 1998, table I style values).
    lo, hi = evaluate.wilson_interval(5, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)
    assert evaluate.wilson_interval(0, 10) == (0.0, pytest.approx(0.2775, abs=1e-4))
    assert evaluate.wilson_interval(10, 10) == (pytest.approx(0.7225, abs=1e-4), 1.0)
    lo, hi = evaluate.wilson_interval(81, 263)
    assert (round(lo, 3), round(hi, 3)) == (0.255, 0.366)
    assert evaluate.wilson_interval(0, 0) == (0.0, 1.0)


def test_rounds_are_joined_per_group_and_summarized():
    mk = lambda s, r: evaluate.EpisodeResults(success=np.asarray(s, np.float32), ret=np.asarray(r, np.float32),
                                              length=np.full(len(s), 5.0, np.float32),
                                              first_success=np.asarray(s, np.float32) * 3)
    slices = evaluate.group_slices([("Jaco", "lift", "osc"), ("IIWA", "door", "osc")], 2)
    r1, r2 = mk([1, 0, 0, 0], [1, 2, 3, 4]), mk([1, 1, 1, 0], [5, 6, 7, 8])
    joined, out = evaluate.concat_rounds([r1, r2], slices, episodes=3)
    np.testing.assert_array_equal(joined.ret, [1, 2, 5, 3, 4, 7])
    assert [(s.offset, s.size) for s in out] == [(0, 3), (3, 3)]
    rows = evaluate.summarize_groups(joined, out)
    assert [r["group"] for r in rows] == ["Jaco_lift_osc", "IIWA_door_osc"]
    assert rows[0]["successes"] == 2 and rows[0]["success"] == pytest.approx(2 / 3)
    assert rows[1]["return_mean"] == pytest.approx(14 / 3) and rows[1]["return_std"] == pytest.approx(np.std([3, 4, 7]))
    assert rows[0]["first_success_mean"] == 3.0 and rows[1]["length_mean"] == 5.0


def test_table_one_layout_and_cells():
    rows = [{"robot": r, "task": "lift", "control": "osc", "variant": "", "success": s}
            for r, s in (("Jaco", 0.2), ("IIWA", 0.6))]
    rows.append({"robot": "Jaco", "task": "wipe", "control": "jnt", "variant": "", "success": 1.0})
    rows.append({"robot": "Jaco", "task": "lift", "control": "osc", "variant": "ball", "success": 0.0})
    cells = evaluate.table_cells(rows)
    assert cells == {("osc", "lift"): [0.2, 0.6], ("jnt", "wipe"): [1.0]}
    md = evaluate.table_one({"ManiMorph": cells}).splitlines()
    assert md[2] == "| Method | OSC Lift | OSC Door | OSC Wipe | JNT Lift | JNT Door | JNT Wipe |"
    assert md[4] == "| ManiMorph | 40.0±20.0 | - | - | - | - | 100.0±0.0 |"


def test_report_mean_and_std_over_seeds(tmp_path, capsys):
    def write(name, method, lift, door):
        rows = [{"group": f"{r}_lift_osc", "robot": r, "task": "lift", "control": "osc", "variant": "",
                 "success": s} for r, s in zip(("Jaco", "IIWA"), lift)]
        rows += [{"group": f"{r}_door_osc", "robot": r, "task": "door", "control": "osc", "variant": "",
                  "success": s} for r, s in zip(("Jaco", "IIWA"), door)]
        d = tmp_path / name / "eval"
        d.mkdir(parents=True)
        (d / "eval.json").write_text(json.dumps({"method": method, "results": {"deterministic": rows}}))
        return str(tmp_path / name)

    runs = [write("a0", "ManiMorph", (0.2, 0.4), (1.0, 1.0)), write("a1", "ManiMorph", (0.6, 0.8), (0.5, 0.5)),
            write("b0", "ModuMorph", (0.0, 0.0), (0.0, 1.0))]
    out = tmp_path / "report.md"
    assert report.main(runs + ["--out", str(out)]) == 0
    text = out.read_text().splitlines()
    # ManiMorph lift: seeds 0.3 and 0.7 -> 50.0 ± 20.0; door 1.0 and 0.5 -> 75.0 ± 25.0.
    row = next(line for line in text if line.startswith("| ManiMorph"))
    assert row.startswith("| ManiMorph | 50.0±20.0 (n=2) | 75.0±25.0 (n=2) | - |"), row
    row = next(line for line in text if line.startswith("| ModuMorph"))
    assert row.startswith("| ModuMorph | 0.0±0.0 (n=1) | 50.0±0.0 (n=1) |"), row
    assert any(line.startswith("| Jaco_lift_osc | 40.0±20.0 (n=2) | 0.0±0.0 (n=1) |") for line in text)
    assert json.loads(out.with_suffix(".json").read_text())["methods"]["ManiMorph"]["cells"]["osc_lift"] == [
        pytest.approx(0.3), pytest.approx(0.7)]
    assert report.main([str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "make eval" in err


# ----------------------------------------------------------------------------- plots


def _fake_run(root, name, net, groups, steps, success):
    run = root / name
    run.mkdir(parents=True)
    cfg = {"name": name, "net": {"__class__": net},
           "env": {"groups": [{"robot": r, "task": t, "control": "osc"} for r, t in groups]}}
    (run / "config.json").write_text(json.dumps(cfg))
    cols = ["iteration", "env_steps", "train/return", "train/success"] + [
        f"train/success/{r}_{t}" for r, t in groups] + [f"train/return/{r}_{t}" for r, t in groups]
    with (run / "metrics.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for i, (x, s) in enumerate(zip(steps, success)):
            w.writerow([i + 1, x, 10 * s, s] + [s] * len(groups) + [10 * s] * len(groups))
    return run


def test_learning_curves_one_line_per_method(tmp_path):
    groups = [("Sawyer", "lift"), ("IIWA", "door")]
    steps = [1000, 2000, 3000, 4000]
    runs = [_fake_run(tmp_path, "m0", "ManiMorphConfig", groups, steps, [0, 0.2, 0.5, 0.8]),
            _fake_run(tmp_path, "m1", "ManiMorphConfig", groups, steps, [0, 0.1, 0.4, 0.6]),
            _fake_run(tmp_path, "mm", "MetaMorphConfig", groups, steps, [0, 0, 0, 0])]
    paths = plots.learning_curves(runs, tmp_path / "plots")
    assert [p.name for p in paths] == ["learning_success.png", "learning_return.png"]
    from PIL import Image

    img = np.asarray(Image.open(paths[0]).convert("RGB"))
    # 2 robots x 2 tasks panels at 80 dpi; matplotlib's C0 (blue) and C1 (orange) lines drawn.
    assert img.shape[0] > 250 and img.shape[1] > 400
    blue = np.all(np.abs(img.astype(int) - [31, 119, 180]) < 30, axis=-1).sum()
    orange = np.all(np.abs(img.astype(int) - [255, 127, 14]) < 30, axis=-1).sum()
    assert blue > 50 and orange > 50, (blue, orange)
    # The series helper: per-group column first, per-task fallback labelled for multi-robot runs.
    m = plots.read_metrics(runs[0])
    y, note = plots.series(m, [(r, t, "osc") for r, t in groups], "Sawyer", "lift", "success")
    np.testing.assert_allclose(y, [0, 0.2, 0.5, 0.8])
    assert note == ""
    assert plots.series(m, [(r, t, "osc") for r, t in groups], "Jaco", "lift", "success") is None
    m.pop("train/success/Sawyer_lift")
    m["train/success/lift"] = np.array([0.1, 0.2, 0.3, 0.4])
    assert plots.series(m, [(r, t, "osc") for r, t in groups], "Sawyer", "lift", "success")[1] == " (all robots)"
    with pytest.raises(plots.PlotError, match="no metrics.csv"):
        plots.read_metrics(tmp_path)


# ----------------------------------------------------------------------------- generalisation grid


def test_generalisation_conditions():
    names = [c.name for c in generalize.conditions(("density", "scale"), (0.5, 1.0, 2.0))]
    assert names == ["nominal", "density=0.5", "density=2", "scale=0.5", "scale=2"]
    full = generalize.conditions(("friction", "scale"), (0.5, 2.0), grid="full")
    assert len(full) == 3 * 3 and full[0].name == "nominal" and "friction=0.5,scale=2" in [c.name for c in full]
    with pytest.raises(ValueError, match="valid: density, friction, scale"):
        generalize.conditions(("mass",))
    rows = generalize.annotate([{"variant": "ball:scale=2"}, {"variant": "cube:nominal"}])
    assert (rows[0]["object"], rows[0]["property"], rows[0]["factor"]) == ("ball", "scale", 2.0)
    assert (rows[1]["object"], rows[1]["property"], rows[1]["factor"]) == ("cube", "nominal", 1.0)


def test_vary_object_matches_host_scaling_and_batches_only_object_fields():
    from manimorph_jax import scenes, tasks
    from mujoco import mjx

    sc = scenes.load_scene("Sawyer", "lift", "cylinder")
    task = tasks.make_task("lift", sc)
    idx, mx = task.idx, sc.mjx_model
    g, b = int(idx.obj_geoms[0]), idx.obj_body
    # Oracle: the host-side scale of the C model (mesh vertices included), through put_model.
    ref = mjx.put_model(tasks.scale_object_host(sc.mj_model, idx, 2.0))
    got = generalize.vary_object(mx, idx, 1.0, 1.0, 2.0)
    np.testing.assert_allclose(np.asarray(got.geom_aabb[g]), np.asarray(ref.geom_aabb[g]), rtol=1e-6)
    np.testing.assert_allclose(float(got.body_mass[b]), float(ref.body_mass[b]), rtol=1e-5)
    np.testing.assert_allclose(np.asarray(got._impl.mesh_convex[0].vert),
                               np.asarray(ref._impl.mesh_convex[0].vert), rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(np.asarray(got._impl.mesh_convex[0].face),
                               np.asarray(ref._impl.mesh_convex[0].face), rtol=1e-5, atol=1e-7)
    # Density and friction multiply mass/inertia and sliding friction only.
    m3 = generalize.vary_object(mx, idx, 0.5, 2.0, 1.0)
    np.testing.assert_allclose(float(m3.body_mass[b]), 0.5 * float(mx.body_mass[b]), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(m3.body_inertia[b]), 0.5 * np.asarray(mx.body_inertia[b]), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(m3.geom_friction[g]), np.asarray(mx.geom_friction[g]) * [2, 1, 1], rtol=1e-6)
    # The policy sees the varied object: its context's mass / friction follow the model.
    ctx = np.asarray(task.object_context(sc, m3))
    np.testing.assert_allclose(ctx[8:10], [0.5 * float(mx.body_mass[b]), 2 * float(mx.geom_friction[g, 0])], rtol=1e-5)
    conds = generalize.conditions(("scale",), (0.5, 2.0))
    models, axes = generalize.batch_models(mx, idx, conds, repeat=2)
    batched = {jax.tree_util.keystr(p) for p, a in jax.tree_util.tree_flatten_with_path(
        axes, is_leaf=lambda x: x is None)[0] if a == 0}
    assert batched and all(any(f in k for f in generalize.VARIED_FIELDS) for k in batched)
    assert ".body_mass" in batched and ".geom_friction" in batched and not any("jnt" in k for k in batched)
    np.testing.assert_allclose(np.asarray(models.geom_aabb[:, g, 5]),
                               float(mx.geom_aabb[g, 5]) * np.array([1, 1, 0.5, 0.5, 2, 2]), rtol=1e-6)


def test_generalisation_table_and_heatmap(tmp_path):
    rows = generalize.annotate([
        {"robot": "Sawyer", "variant": f"{o}:{c}", "success": s}
        for o, c, s in (("cube", "nominal", 1.0), ("cube", "scale=2", 0.5), ("ball", "nominal", 0.25))])
    md = generalize.markdown_table(rows).splitlines()
    assert md[0] == "| robot | object | nominal | scale=2 |"
    assert md[2] == "| Sawyer | cube | 100 | 50 |" and md[3] == "| Sawyer | ball | 25 | - |"
    path = generalize.heatmap(rows, tmp_path / "h.png")
    from PIL import Image

    assert Image.open(path).size[0] > 100


def test_generalisation_success_is_relative_to_the_objects_rest_height():
    from manimorph_jax import env as env_lib
    from manimorph_jax.graph import F_CTX, F_OBS
    from manimorph_jax.layout import A_SLOT, N_MAX, Obs

    e = env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(randomize_model=False))
    nominal = e.mjx_model
    h0 = float(generalize.rest_height(e, nominal))
    np.testing.assert_allclose(h0, float(nominal.geom_size[e.task.idx.obj_geoms[0], 2]), rtol=1e-6)
    big = generalize.vary_object(nominal, e.task.idx, 1.0, 1.0, 2.0)

    def success(model, height):
        tokens = np.zeros((N_MAX, F_OBS), np.float32)
        tokens[e.graph.object_node, generalize._HEIGHT_COL] = height
        obs = Obs(tokens=jnp.asarray(tokens), context=jnp.zeros((N_MAX, F_CTX)),
                  node_mask=jnp.ones(N_MAX, bool), act_mask=jnp.zeros((N_MAX, A_SLOT), bool),
                  task_id=jnp.int32(0), robot_id=jnp.int32(3))
        st = env_lib.State(data=None, obs=obs, reward=jnp.float32(0), done=jnp.bool_(False),
                           truncation=jnp.bool_(False), metrics={"env/success": jnp.float32(1.0)},
                           info={"final_obs": obs})
        out = generalize._with_relative_success(st, e, model)
        assert float(out.metrics["env/success_abs"]) == 1.0
        return float(out.metrics["env/success"])

    # Nominal: robosuite's check, centre above table top + 4 cm.
    assert success(nominal, 0.039) == 0.0 and success(nominal, 0.041) == 1.0
    # 200 % cube: resting centre at 2 h0 (robosuite's check would already pass); it must rise
    # 4 cm - h0 above its rest like the nominal cube.
    assert success(big, 2 * h0) == 0.0 and success(big, 2 * h0 + 0.04 - h0 - 0.002) == 0.0
    assert success(big, 2 * h0 + 0.04 - h0 + 0.002) == 1.0


def test_worker_traced_evaluation_matches_in_process():
    """RolloutFn(remote=...): each group's episodes traced in a worker process (compile_procs),
    compiled here, give the same results as the in-process per-group programs (a two-group
    planar reacher, TinyNets, a stochastic policy; the MJX env's worker programs are checked
    in tests/test_ppo.py)."""
    import sys
    from pathlib import Path

    tests = Path(__file__).resolve().parent
    sys.path.insert(0, str(tests))
    import remote_parts
    from test_ppo import TinyNets

    from manimorph_jax import ppo
    from manimorph_jax.reacher import Reacher

    env = Reacher(groups=remote_parts.REACHER_GROUPS, episode_length=remote_parts.EPISODE_LENGTH)
    nets = TinyNets()
    policy = evaluate.network_policy(nets, remote_parts.ppo_config())
    local = evaluate.make_rollout_fn(env, policy, remote_parts.EPISODE_LENGTH)
    remote = evaluate.make_rollout_fn(env, policy, remote_parts.EPISODE_LENGTH, remote=ppo.RemoteBuild(
        str(tests / "remote_parts.py") + ":reacher_eval_parts", [{"part": 0}, {"part": 1}], 2))
    key = jax.random.PRNGKey(3)
    obs = jax.tree.map(lambda x: x[:1], jax.jit(env.reset)(key).obs)
    params = (nets.init(key, obs), ppo.init_normalizer(obs.tokens.shape[-1], obs.tokens.shape[-2]),
              jnp.float32(1.0))
    a, _ = local(params, key)
    lines: list[str] = []
    assert remote.compile(params, key, log=lines.append) > 0
    assert sum("traced after" in m for m in lines) == 2, lines  # progress per worker job
    assert remote.compile(params, key) == 0.0  # compiled once; the call below reuses it
    b, _ = remote(params, key)
    from manimorph_jax import compile_procs

    (progs,) = remote._compiled.values()  # the workers' programs, not a fallback compiled here
    assert len(progs) == 2 and all(isinstance(p, compile_procs.Program) for p in progs)
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-5, atol=1e-6)
    assert float(jnp.abs(a.ret).sum()) > 0  # real episodes, not zeros


def test_evaluator_worker_jobs_rebuild_its_config(monkeypatch):
    """build_evaluator where trace workers are on (>= 4 CPUs; forced here): each worker job's
    config, sent as JSON, rebuilds as evaluate.part_programs rebuilds it (config.from_dict)
    into the evaluator's own config. Session 18's H100 run of bench_eval failed there: the
    evaluator named its config "_", which the registry does not hold."""
    from manimorph_jax import compile_procs

    monkeypatch.setattr(compile_procs, "default_workers", lambda n: min(n, 2))
    base = config.get_experiment("multi_osc")
    cfg = dataclasses.replace(base, env=dataclasses.replace(base.env, groups=base.env.groups[:2]),
                              ppo=dataclasses.replace(base.ppo, num_envs=2))
    ev = evaluate.build_evaluator(cfg, 1, 5)
    remote = ev.rollout._remote
    assert remote is not None and remote.builder == "manimorph_jax.evaluate:part_programs"
    assert [job["part"] for job in remote.jobs] == [0, 1]
    want = evaluate.eval_config(cfg, 5)
    for job in remote.jobs:
        got = config.from_dict(json.loads(json.dumps(job["experiment"])))
        assert (got.name, got.env, got.ppo, got.net) == (want.name, want.env, want.ppo, want.net)
        assert job["worlds_per_group"] == 1


def test_trainer_worker_traced_evaluation_matches_in_process():
    """The end-of-run evaluation with trace workers (train.compile_remote_evaluate: each group's
    episodes traced in its own worker process, summarised here) equals the in-process
    ppo.make_eval_fn on the same params, normaliser and key (toy two-group MJX env; compiled
    without XLA's optimisations, as the rest of this file)."""
    import sys
    from pathlib import Path

    from manimorph_jax import ppo

    TESTS = Path(__file__).resolve().parent
    sys.path.insert(0, str(TESTS))
    import remote_parts
    from test_ppo import TinyNets

    per_group = 2
    env = remote_parts.toy_env(batch=per_group)
    nets, ppo_cfg = TinyNets(), remote_parts.ppo_config()
    obs = jax.eval_shape(env.reset, jax.random.PRNGKey(0)).obs
    params = nets.init(jax.random.PRNGKey(1), jax.tree.map(lambda s: jnp.zeros(s.shape, s.dtype), obs))
    tokens = jax.random.normal(jax.random.PRNGKey(3), obs.tokens.shape)  # a non-trivial normaliser
    normalizer = ppo.update_normalizer(ppo.init_normalizer(obs.tokens.shape[-1], obs.tokens.shape[-2]),
                                       tokens, jnp.ones(obs.node_mask.shape, bool))
    key = jax.random.PRNGKey(2)
    local = ppo.make_eval_fn(env, nets, ppo_cfg, episode_length=remote_parts.EVAL_LENGTH)
    cfg = config.get_experiment("multi_osc")  # two groups of it, only for the job layout
    cfg = dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, groups=cfg.env.groups[:2]),
                              run=dataclasses.replace(cfg.run, eval_episodes=2 * per_group))
    trainer = train.Trainer(env=env, nets=nets, fns=None, evaluate=local)
    specs = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype), (params, normalizer, key))
    remote = train.compile_remote_evaluate(
        trainer, cfg, specs, 2, builder=str(TESTS / "remote_parts.py") + ":toy_eval_parts")
    want, got = jax.device_get(local(params, normalizer, key)), jax.device_get(remote(params, normalizer, key))
    assert set(want) == set(got) and want["eval/episodes"] == 2 * per_group
    for k in want:
        np.testing.assert_allclose(got[k], want[k], rtol=1e-5, atol=1e-6, err_msg=k)
    assert want["eval/episodes/lift"] == per_group and want["eval/episodes/wipe"] == per_group
    assert want["eval/episode_length"] < remote_parts.EVAL_LENGTH  # episodes ended inside
    # The reset key reaches the workers' programs: another key gives other episodes.
    other = jax.device_get(remote(params, normalizer, jax.random.PRNGKey(5)))
    assert abs(other["eval/return"] - want["eval/return"]) > 1e-4 * abs(want["eval/return"])
