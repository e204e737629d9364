"""Experiments registry, CLI overrides, the train host loop, checkpoints and resume.

The smoke experiment is compiled once per session (train.build caches by config) and shared
by the learning test and the resume test.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil
import time
from pathlib import Path

import jax
import numpy as np
import pytest

from manimorph_jax import checkpoint, config, layout, train
from manimorph_jax.config import ConfigError

# The smoke run trains 30 iterations (and the resume tests more): with the suite's unoptimised
# codegen (tests/conftest.py) it would run 3x slower than it compiles faster.
pytestmark = pytest.mark.optimized


def _one_line(msg: str) -> bool:
    return "\n" not in str(msg).strip()


# ----------------------------------------------------------------------------- registry/config


def test_registry_has_every_named_experiment():
    names = config.experiment_names()
    expected = {"smoke", "multi_osc", "multi_jnt"}
    expected |= {f"{b}_{c}" for b in ("allnodes", "metamorph", "modumorph", "latefusion") for c in layout.CONTROLS}
    expected |= {f"{r.lower()}_{t}_{c}" for r in layout.ROBOTS for t in layout.TASKS for c in layout.CONTROLS}
    assert expected <= set(names)
    multi = config.get_experiment("multi_osc")
    assert len(multi.env.groups) == 12 and {g.control for g in multi.env.groups} == {"osc"}
    assert {(g.robot, g.task) for g in multi.env.groups} == {(r, t) for r in layout.ROBOTS for t in layout.TASKS}
    single = config.get_experiment("sawyer_lift_osc")
    assert [g.name for g in single.env.groups] == ["Sawyer_lift_osc"]
    assert type(config.get_experiment("metamorph_jnt").net).__name__ == "MetaMorphConfig"
    assert config.get_experiment("allnodes_osc").net.variant == "all_nodes"
    assert config.get_experiment("latefusion_jnt").net.late_fusion
    assert config.get_experiment("smoke").env.kind == "reacher"
    with pytest.raises(ConfigError) as e:
        config.get_experiment("nope")
    assert _one_line(e.value) and "unknown experiment 'nope'" in str(e.value) and "smoke" in str(e.value)


def test_mjx_experiment_on_cpu_says_what_to_expect_before_building(tmp_path, monkeypatch, capsys):
    """An MJX experiment started on the CPU prints one note (groups, the GPU, the smoke run) before
    the long env build; the reacher smoke run prints none."""
    from manimorph_jax import train

    class Stop(Exception):
        pass

    def stop(cfg):
        raise Stop

    monkeypatch.setattr(train, "build", stop)
    on_cpu = jax.default_backend() == "cpu"
    for exp, expect in (("multi_osc", on_cpu), ("smoke", False)):
        with pytest.raises(Stop):
            train.train(config.get_experiment(exp), tmp_path / exp)
        out = capsys.readouterr().out
        notes = [ln for ln in out.splitlines() if ln.startswith("note:")]
        if expect:
            assert len(notes) == 1 and "12 group(s)" in notes[0] and "GPU" in notes[0]
            assert "make train" in notes[0], notes
        else:
            assert notes == [], out


def test_solver_and_contact_caps_default_to_the_envs():
    from manimorph_jax import env

    cfg = config.get_experiment("multi_osc").env
    assert (cfg.solver_iterations, cfg.ls_iterations) == env.SOLVER_CAPS
    assert (env.EnvConfig().solver_iterations, env.EnvConfig().ls_iterations) == env.SOLVER_CAPS
    scene = config.apply_overrides(config.get_experiment("multi_osc"), ["--env.solver-iterations", "none"])
    assert scene.env.solver_iterations is None
    assert cfg.solver_tolerance == env.EnvConfig().solver_tolerance == env.SOLVER_TOLERANCE
    tol = config.apply_overrides(config.get_experiment("multi_osc"), ["--env.solver-tolerance", "1e-5"])
    assert tol.env.solver_tolerance == 1e-5
    tol = config.apply_overrides(config.get_experiment("multi_osc"), ["--env.solver-tolerance", "none"])
    assert tol.env.solver_tolerance is None
    with pytest.raises(config.ConfigError, match="env.solver_tolerance must be > 0"):
        config.apply_overrides(config.get_experiment("multi_osc"), ["--env.solver-tolerance", "0"])
    assert cfg.max_contact_points == env.EnvConfig().max_contact_points == env.CONTACT_CAP
    uncapped = config.apply_overrides(config.get_experiment("multi_osc"), ["--env.max-contact-points", "none"])
    assert uncapped.env.max_contact_points is None


def test_overrides_map_onto_dataclasses():
    base = config.get_experiment("multi_osc")
    cfg = config.apply_overrides(
        base,
        ["--ppo.num-envs", "24", "--seed", "3", "--run.name=abc", "--ppo.value-clip-eps", "none",
         "--ppo.normalize-observations", "false", "--net.d-model", "64",
         "--env.groups", "Sawyer:lift:osc,IIWA:door:jnt"],
    )
    assert cfg.ppo.num_envs == 24 and cfg.seed == 3 and cfg.run.name == "abc"
    assert cfg.ppo.value_clip_eps is None and cfg.ppo.normalize_observations is False
    assert cfg.net.d_model == 64 and type(cfg.net) is type(base.net)
    assert [g.name for g in cfg.env.groups] == ["Sawyer_lift_osc", "IIWA_door_jnt"]
    assert base.ppo.num_envs == 3072  # the registry entry is untouched
    assert cfg.envs_per_group == 12


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--ppo.num-env", "3"], "valid fields here: --ppo.num-envs"),
        (["--nope", "3"], "--ppo"),
        (["--ppo.num-envs", "many"], "expected int"),
        (["--env.kind", "gym"], "valid choices: mjx, reacher"),
        (["--env.groups", "Sawyer:lift:hover"], "valid choices: osc, jnt"),
        (["--ppo.num-envs", "3073"], "multiple of the 12 env groups"),
        (["--ppo.lr-schedule", "step"], "valid choices: constant, linear, cosine"),
        (["--ppo.max-microbatch", "-1"], "ppo.max_microbatch must be >= 0"),
        (["--ppo", "1"], "needs a sub-field"),
        (["stray"], "unexpected argument"),
    ],
)
def test_bad_override_is_one_line_error(args, needle):
    with pytest.raises(ConfigError) as e:
        config.apply_overrides(config.get_experiment("multi_osc"), args)
    assert _one_line(e.value), str(e.value)
    assert needle in str(e.value), str(e.value)


def test_unsplittable_minibatch_is_one_line_error():
    # 12 groups' samples cannot share microbatches of at most 5: the cap must hold a sample of each.
    cfg = config.apply_overrides(config.get_experiment("multi_osc"), [
        "--env.kind", "reacher", "--ppo.num-envs", "24", "--ppo.max-microbatch", "5",
        "--run.eval-episodes", "0"])
    with pytest.raises(ConfigError) as e:
        train.build(cfg)
    assert _one_line(e.value) and "ppo.max_microbatch=5" in str(e.value), str(e.value)


def test_config_json_round_trip(tmp_path):
    cfg = config.apply_overrides(config.get_experiment("modumorph_jnt"), ["--seed", "7", "--net.num-layers", "2"])
    config.save_json(cfg, tmp_path / "config.json")
    assert config.load_json(tmp_path / "config.json") == cfg


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert train.main(["--exp", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "known: smoke" in err
    assert train.main(["--resume", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "config.json does not exist" in err
    assert train.main(["--exp", "smoke", "--ppo.bogus", "1"]) == 2
    assert "valid fields here" in capsys.readouterr().err
    assert train.main(["--list"]) == 0
    assert "multi_osc" in capsys.readouterr().out


# ----------------------------------------------------------------------------- smoke / resume

SMOKE = config.get_experiment("smoke")


def _cfg(tmp: Path, name: str, **run) -> config.ExperimentConfig:
    return dataclasses.replace(
        SMOKE, run=dataclasses.replace(SMOKE.run, out_dir=str(tmp), name=name, tensorboard=False, log_every=1, **run)
    )


def _rows(run_dir: Path) -> list[dict]:
    with (run_dir / "metrics.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """The whole smoke experiment, as `make train` runs it (TensorBoard on)."""
    tmp = tmp_path_factory.mktemp("smoke")
    cfg = dataclasses.replace(
        SMOKE, run=dataclasses.replace(SMOKE.run, out_dir=str(tmp), name="full", log_every=1)
    )
    state, summary = train.train(cfg, quiet=True)
    return cfg, tmp / "smoke" / "full", state, summary


def test_smoke_learns_and_writes_outputs(smoke_run):
    cfg, run_dir, state, summary = smoke_run
    rows = _rows(run_dir)
    assert len(rows) == cfg.ppo.num_iterations
    ret = np.array([float(r["train/return"]) for r in rows if r.get("train/return")])
    first, last = ret[:3].mean(), ret[-3:].mean()
    # Random-policy return is ~7 (50 steps of 1 - tanh(2 d)); it must at least double.
    assert last > 2.0 * first and last > first + 8.0, ret
    # Success per robot x task (the smoke group is Sawyer / lift) beside the per-task figure.
    per_group = [float(r["train/success/Sawyer_lift"]) for r in rows if r.get("train/success/Sawyer_lift")]
    per_task = [float(r["train/success/lift"]) for r in rows if r.get("train/success/Sawyer_lift")]
    assert per_group and per_group == per_task
    ev = json.loads((run_dir / "eval_summary.json").read_text())
    assert ev["eval/episodes"] >= cfg.run.eval_episodes
    assert ev["eval/return"] > 2.0 * first and ev["eval/success"] >= 0.5, ev
    # Outputs: config, CSV, TensorBoard, the newest K checkpoints.
    assert config.load_json(run_dir / "config.json") == cfg
    assert any((run_dir / "tb").iterdir())
    steps = sorted(int(p.name) for p in (run_dir / "checkpoints").iterdir() if p.name.isdigit())
    n = cfg.ppo.num_iterations
    assert steps == [n - cfg.run.checkpoint_every * i for i in reversed(range(cfg.run.keep_checkpoints))]
    assert int(state.iteration) == n
    # The policy-only file holds the final params and normaliser.
    params, norm, it = checkpoint.load_policy(run_dir, jax.device_get(state.normalizer))
    assert it == n
    for a, b in zip(jax.tree.leaves(params), jax.tree.leaves(jax.device_get(state.params))):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(norm.mean, np.asarray(state.normalizer.mean))
    (run_dir / "bad").write_bytes(b"not msgpack")
    with pytest.raises(checkpoint.CheckpointError) as e:
        checkpoint.load_policy(run_dir / "bad", state.normalizer)
    assert _one_line(str(e.value))
    with pytest.raises(checkpoint.CheckpointError, match="no policy file"):
        checkpoint.load_policy(run_dir / "nothing", state.normalizer)


def test_progress_line_gives_the_episode_count_behind_the_success_rate():
    from manimorph_jax.logging_utils import Progress, summarize

    # 2 episodes ended in the window (worlds reset together end in waves): the rate says so.
    acc = {"episodes": 2.0, "return_sum": 3.0, "success_sum": 1.0, "length_sum": 84.0,
           "episodes/lift": 2.0, "success_sum/lift": 1.0}
    line = Progress(100, 64).line(5, summarize(acc, 5))
    assert "return 1.500" in line and "success 0.50 of 2 eps (lift 0.50)" in line, line
    assert "success" not in Progress(100, 64).line(5, summarize({"episodes": 0.0}, 5))


def test_resume_is_bit_identical(tmp_path, smoke_run):
    del smoke_run  # Only to share its compiled program (same learning config).
    state_a, _ = train.train(_cfg(tmp_path, "straight", stop_after=4, checkpoint_every=2), quiet=True)
    train.train(_cfg(tmp_path, "cut", stop_after=2, checkpoint_every=2), quiet=True)
    run_b = tmp_path / "smoke" / "cut"
    assert checkpoint.latest_step(run_b / "checkpoints") == 2
    # Resume through the CLI path: the saved config plus a run.* override.
    cfg_b, run_dir, resume, _ = train.resolve(["--resume", str(run_b), "--run.stop-after", "2"])
    assert resume and run_dir == run_b and cfg_b.run.stop_after == 2
    state_b, _ = train.train(cfg_b, run_dir, resume=True, quiet=True)
    leaves_a = jax.tree_util.tree_flatten_with_path(jax.device_get(state_a))[0]
    leaves_b = jax.tree.leaves(jax.device_get(state_b))
    assert int(state_b.iteration) == 4
    for (path, a), b in zip(leaves_a, leaves_b):
        assert np.array_equal(np.asarray(a), np.asarray(b)), jax.tree_util.keystr(path)
    # The CSV reads as one run: resumed rows equal the uninterrupted ones.
    assert _rows(run_b) == _rows(tmp_path / "smoke" / "straight")
    # A different learning config cannot be resumed into.
    with pytest.raises(ConfigError, match="only --run"):
        train.resolve(["--resume", str(run_b), "--ppo.num-envs", "32"])


def test_time_limit_checkpoints_and_evaluates(tmp_path, smoke_run, capsys, monkeypatch):
    """A spent wall-clock budget ends the run after the current iteration, with a checkpoint,
    the policy file and the final evaluation (a GPU command's limit is not a lost run); the
    time kept for that evaluation counts against the budget."""
    del smoke_run  # shares its compiled iteration and evaluation
    seen = []
    monkeypatch.setattr(train, "_eval_reserve_s", lambda *a: seen.append(a) or 1e9)
    cfg = _cfg(tmp_path, "kept", time_limit_s=1e5)  # ample, but not with a day kept
    state, _ = train.train(cfg)
    assert int(state.iteration) == 1 < cfg.ppo.num_iterations
    assert "1000000000 s kept for the final evaluation); stopping after iteration 1" in capsys.readouterr().out
    assert len(seen) == 1 and seen[0][4:] == (cfg.env.episode_length, cfg.ppo.unroll_length)
    monkeypatch.undo()
    cfg = _cfg(tmp_path, "limited", time_limit_s=1e-6)
    state, summary = train.train(cfg)
    run = tmp_path / "smoke" / "limited"
    assert int(state.iteration) == 1 < cfg.ppo.num_iterations
    assert checkpoint.latest_step(run / "checkpoints") == 1
    assert checkpoint.load_policy(run, jax.device_get(state.normalizer))[2] == 1
    ev = json.loads((run / "eval_summary.json").read_text())
    assert ev["iteration"] == 1 and "eval/success" in ev and "eval/success" in summary
    assert "time limit 1e-06 s reached after iteration 1" in capsys.readouterr().out
    # The evaluation was compiled in the background thread and that program was used.
    key = train._eval_inputs(train.build(cfg), cfg, state)[0]
    assert train._EVAL_COMPILED[key].done() and train._EVAL_COMPILED[key].exception() is None
    with pytest.raises(ConfigError, match="time_limit_s must be positive"):
        config.apply_overrides(SMOKE, ["--run.time-limit-s", "0"])


def test_time_limit_stops_before_an_iteration_that_would_pass_it():
    """The limit is a bound: another iteration as long as the last one must still fit (a GPU
    command's limit, where the final checkpoint and evaluation come after the last iteration)."""
    t_start = time.monotonic() - 100.0  # 100 s spent
    assert not train._out_of_time(None, t_start, next_s=1e9)
    assert not train._out_of_time(150.0, t_start, next_s=40.0)
    assert train._out_of_time(150.0, t_start, next_s=60.0)
    assert train._out_of_time(90.0, t_start)
    # The final evaluation's time is kept too: the rest of its compile while it runs (guessed
    # as long as the setup), then its episode at the last iteration's time per step.
    assert train._eval_reserve_s(True, 200.0, 150.0, 40.0, 50, 32) == 50.0 + 40.0 * 50 / 32
    assert train._eval_reserve_s(True, 200.0, 250.0, 40.0, 64, 32) == 80.0  # over the guess: 0
    assert train._eval_reserve_s(False, 200.0, 10.0, 40.0, 16, 32) == 20.0  # compiled


def test_missing_or_corrupt_checkpoint_is_one_line_error(tmp_path, smoke_run, capsys):
    cfg, run_dir, _, _ = smoke_run
    run = tmp_path / "run"
    shutil.copytree(run_dir, run)
    # No checkpoints at all.
    shutil.rmtree(run / "checkpoints")
    (run / "checkpoints").mkdir()
    assert train.main(["--resume", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no checkpoint in" in err
    # A corrupt checkpoint: every array file truncated.
    shutil.rmtree(run / "checkpoints")
    shutil.copytree(run_dir / "checkpoints", run / "checkpoints")
    latest = run / "checkpoints" / str(checkpoint.latest_step(run / "checkpoints"))
    for f in latest.rglob("*"):
        if f.is_file() and "metadata" not in f.name:
            f.write_bytes(b"\0garbage")
    assert train.main(["--resume", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot restore checkpoint" in err, err


def test_checkpoint_round_trips_any_pytree_and_typed_keys(tmp_path):
    state = {
        "typed": jax.random.split(jax.random.key(0), 3),
        "raw": jax.random.PRNGKey(1),
        "x": np.arange(6, dtype=np.float32).reshape(2, 3),
        "n": np.int32(7),
        "empty": np.zeros((4, 0), np.float32),  # like mjx.Data.act of a model without activations
    }
    mngr = checkpoint.manager(tmp_path / "ck", keep=2)
    for step in (1, 2, 3):
        checkpoint.save(mngr, step, state)
    mngr.close()
    assert checkpoint.latest_step(tmp_path / "ck") == 3
    assert sorted(int(p.name) for p in (tmp_path / "ck").iterdir() if p.name.isdigit()) == [2, 3]
    restored, step = checkpoint.restore(tmp_path / "ck", jax.eval_shape(lambda: state))
    assert step == 3 and restored["typed"].dtype == state["typed"].dtype
    np.testing.assert_array_equal(jax.random.key_data(restored["typed"]), jax.random.key_data(state["typed"]))
    np.testing.assert_array_equal(restored["x"], state["x"])
    assert restored["empty"].shape == (4, 0) and restored["empty"].dtype == np.float32
    # A template of another structure is refused in one line.
    with pytest.raises(checkpoint.CheckpointError) as e:
        checkpoint.restore(tmp_path / "ck", jax.eval_shape(lambda: {**state, "y": np.zeros(2)}))
    assert _one_line(e.value)


def _bench_module(name: str):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_physics_ratio_against_hand_computed_bound(tmp_path, capsys):
    ratio = _bench_module("physics_ratio")
    # 2 groups x 100 worlds; physics 50k and 200k steps/s at 100 worlds, 25 substeps:
    # 100 * 25 / 50e3 + 100 * 25 / 200e3 = 0.0625 s per env step of 200 worlds -> 3,200 env steps/s.
    train = {"meta": {"groups": ["Sawyer_lift_osc", "IIWA_door_osc"]},
             "rows": [{"num_envs": 200, "train_steps_per_s": 1600.0}]}
    phys = {"meta": {"device": "test"}, "rows": [
        {"scene": "Sawyer_Lift", "mjx": {"100": {"steps_per_s": 50e3}}},
        {"scene": "IIWA_Door", "mjx": {"99": {"steps_per_s": 200e3}, "4096": {"steps_per_s": 1e6}}}]}
    (row,) = ratio.ratios(train, phys)
    assert row["physics_env_steps_per_s"] == pytest.approx(3200.0)
    assert row["ratio_to_physics"] == pytest.approx(0.5)
    assert [g["physics_batch"] for g in row["groups"]] == [100, 99]  # 99 lies within 1 %
    (tmp_path / "t.json").write_text(json.dumps(train))
    (tmp_path / "p.json").write_text(json.dumps({**phys, "rows": phys["rows"][:1]}))
    assert ratio.main(["--train", str(tmp_path / "t.json"), "--physics", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert _one_line(err) and "no scene IIWA_Door" in err, err
    phys["rows"][0]["mjx"] = {"4096": {"steps_per_s": 1e6}}
    with pytest.raises(ratio.RatioError, match="no Sawyer_Lift at 100 worlds .*has 4096"):
        ratio.ratios(train, phys)


def test_physics_ratio_from_bench_env_needs_the_trainers_split():
    ratio = _bench_module("physics_ratio")
    train = {"meta": {"groups": ["Sawyer_lift_osc", "IIWA_door_osc"]},
             "rows": [{"num_envs": 200, "train_steps_per_s": 1600.0}]}
    env = {"batch": 200, "substeps": 25, "physics": {"physics_steps_per_s": 4000.0},
           "groups": [{"robot": "IIWA", "task": "door", "batch": 100},
                      {"robot": "Sawyer", "task": "lift", "batch": 100}]}
    (row,) = ratio.ratios(train, env)
    assert row["physics_env_steps_per_s"] == 4000.0 and row["ratio_to_physics"] == pytest.approx(0.4)
    assert row["source"] == "bench_env physics rollout" and row["same_machine"] is None
    host = {"machine": "gpu-7 boot 1a2b3c4d"}
    assert ratio.ratios({**train, "meta": {**train["meta"], **host}}, {**env, **host})[0]["same_machine"]
    assert not ratio.ratios({**train, "meta": {**train["meta"], **host}},
                            {**env, "machine": "gpu-7 boot 99"})[0]["same_machine"]
    assert ratio.ratios(train, {**env, "physics_only": True})[0]["source"].endswith("(--physics-only)")
    with pytest.raises(ratio.RatioError, match="ran 25 substeps per env step, the trainer 2"):
        ratio.ratios(train, env, substeps=2)
    env["groups"][0]["batch"], env["groups"][1]["batch"] = 101, 99  # bench_env's own 200 split
    with pytest.raises(ratio.RatioError, match="needs 2 groups at 100: run bench_env.py --batch 200"):
        ratio.ratios(train, env)
    # A bound from another card is refused (bench_train's and bench_env's device strings).
    env["groups"][0]["batch"], env["groups"][1]["batch"] = 100, 100
    train["meta"]["device"], env["device"] = "gpu NVIDIA H100 80GB HBM3 x1", "gpu:NVIDIA H100 80GB HBM3"
    assert ratio.ratios(train, env)[0]["ratio_to_physics"] == pytest.approx(0.4)
    env["device"] = "gpu:NVIDIA H200"
    with pytest.raises(ratio.RatioError, match="training ran on NVIDIA H100 80GB HBM3, the physics on NVIDIA H200"):
        ratio.ratios(train, env)


def test_bench_train_refuses_a_world_count_the_groups_do_not_split(capsys):
    bench = _bench_module("bench_train")
    assert bench.main(["--exp", "multi_osc", "--num-envs", "8196,8192", "--iterations", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert _one_line(err) and "multiple of the 12 env groups" in err, err
    assert bench.main(["--exp", "multi_osc", "--iterations", "-1"]) == 2  # 0 means compile only
    err = capsys.readouterr().err.strip()
    assert _one_line(err) and "--iterations must be >= 0, got -1" in err, err


def test_trace_summary_counts_gpu_stream_kernels_and_idle_time(tmp_path):
    """trace_summary (bench_substep --profile) on a hand-made trace: only the GPU's stream lines
    count, overlapping kernels are busy once, and the idle share is the span's uncovered part."""
    import gzip
    import json

    ts = _bench_module("trace_summary")
    meta = [
        {"ph": "M", "name": "process_name", "pid": 1, "args": {"name": "/host:CPU"}},
        {"ph": "M", "name": "process_name", "pid": 2, "args": {"name": "/device:GPU:0"}},
        {"ph": "M", "name": "thread_name", "pid": 2, "tid": 7, "args": {"name": "Stream #7(Compute)"}},
        {"ph": "M", "name": "thread_name", "pid": 2, "tid": 9, "args": {"name": "XLA Ops"}},
    ]
    x = [  # kernels at 0-10 us, 5-15 us (overlap: busy 0-15), 30-40 us: busy 25 of a 40 us span
        {"ph": "X", "pid": 2, "tid": 7, "ts": 0.0, "dur": 10.0, "name": "fusion_1"},
        {"ph": "X", "pid": 2, "tid": 7, "ts": 5.0, "dur": 10.0, "name": "solver_kernel"},
        {"ph": "X", "pid": 2, "tid": 7, "ts": 30.0, "dur": 10.0, "name": "fusion_1"},
        {"ph": "X", "pid": 2, "tid": 9, "ts": 0.0, "dur": 99.0, "name": "an op line, not a kernel"},
        {"ph": "X", "pid": 1, "tid": 3, "ts": 0.0, "dur": 500.0, "name": "host work"},
    ]
    path = tmp_path / "plugins" / "profile" / "run" / "perfetto_trace.json.gz"
    path.parent.mkdir(parents=True)
    with gzip.open(path, "wt") as f:
        json.dump({"traceEvents": meta + x}, f)
    s = ts.summarize(ts.load_events(tmp_path), per=2)
    assert s["events"] == 1.5 and s["distinct"] == 2
    assert abs(s["busy_ms"] - 0.0125) < 1e-12 and abs(s["span_ms"] - 0.02) < 1e-12
    assert abs(s["idle_share"] - 0.375) < 1e-12
    assert s["top"][0] == ("fusion_1", 0.01, 1.0)
    assert ts.summarize(meta[:1] + x[-1:]) is None  # a CPU-only trace
    with pytest.raises(FileNotFoundError, match="no perfetto_trace"):
        ts.find_trace(tmp_path / "plugins" / "profile" / "missing")
