"""The training CLI and its host loop (the one impure part of training).

    python -m manimorph_jax.train --exp NAME [--name RUN] [--resume RUN_DIR] [overrides]
    python -m manimorph_jax.train --list

Overrides map onto the ExperimentConfig dataclasses: `--ppo.num-envs 4096 --seed 3
--run.checkpoint-every 20 --env.groups Sawyer:lift:osc,IIWA:door:osc`. A run writes to
runs/<exp>/<name or UTC timestamp>/: config.json, metrics.csv, tb/ (TensorBoard),
checkpoints/ (orbax, every run.checkpoint_every iterations, the newest run.keep_checkpoints
kept) and eval_summary.json. `--resume RUN_DIR` continues from the newest checkpoint with the
saved config (overrides may still change run.* settings); on CPU the result is bit-identical
to an uninterrupted run. See docs/TRAINING.md.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import functools
import json
import logging
import sys
import threading
import time
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from manimorph_jax import checkpoint, config, layout, logging_utils, ppo, xla_env
from manimorph_jax.config import ConfigError, ExperimentConfig


class Trainer(NamedTuple):
    """The compiled pieces of one experiment (shared by runs with the same config)."""

    env: Any
    nets: Any
    fns: ppo.TrainFns
    evaluate: Any


def make_env(cfg: ExperimentConfig, envs_per_group: int, *, only_group: int | None = None,
             metric_names: tuple[str, ...] | None = None, sizes: tuple[int, int] | None = None):
    """Builds the batched env of `cfg.env` with `envs_per_group` worlds in each group.

    only_group, metric_names, sizes: group `only_group` alone, with the whole env's metric
    names and (f_obs, f_ctx) (MJX only; a worker tracing one group's programs).
    """
    groups = tuple((g.robot, g.task, g.control, envs_per_group) for g in cfg.env.groups)
    if only_group is not None:
        groups = groups[only_group:only_group + 1]
    if cfg.env.kind == "reacher":
        from manimorph_jax.reacher import Reacher

        return Reacher(groups=groups, episode_length=cfg.env.episode_length)
    from manimorph_jax import env as env_lib
    from manimorph_jax import multi_env

    specs = [multi_env.GroupSpec(robot=r, task=t, control=c, batch=n) for r, t, c, n in groups]
    multi = multi_env.make_multi_env(specs, cfg=env_lib.EnvConfig(
        horizon=cfg.env.episode_length, solver_iterations=cfg.env.solver_iterations,
        ls_iterations=cfg.env.ls_iterations, solver_tolerance=cfg.env.solver_tolerance,
        ls_loop=cfg.env.ls_loop, newton_loop=cfg.env.newton_loop,
        stage_barriers=cfg.env.stage_barriers,
        max_contact_points=cfg.env.max_contact_points, impl=cfg.env.impl,
        warp_graph_mode=cfg.env.warp_graph_mode, warp_substep=cfg.env.warp_substep),
        metric_names=metric_names)
    return MjxEnv(multi, reach_reward=cfg.env.reward == "reach",
                  _sizes=tuple(sizes) if sizes else None)


def part_programs(experiment: dict, part: int, metric_names: list[str], sizes: list[int]) -> dict:
    """compile_procs builder (runs in a worker): ppo.part_programs of one group of an
    experiment config (config.to_dict), with the whole env's metric names and sizes."""
    cfg = config.from_dict(experiment)
    env = make_env(cfg, cfg.envs_per_group, only_group=part, metric_names=tuple(metric_names),
                   sizes=tuple(sizes))
    nets = make_networks(cfg, env)
    return ppo.part_programs(env, nets, cfg.ppo, part, part * cfg.envs_per_group)


def part_eval_programs(experiment: dict, part: int, metric_names: list[str], sizes: list[int],
                       per_group: int) -> dict:
    """compile_procs builder (runs in a worker): ppo.part_eval_programs of one group of an
    experiment config, with `per_group` evaluation worlds (the trainer's end-of-run eval)."""
    cfg = config.from_dict(experiment)
    env = make_env(cfg, per_group, only_group=part, metric_names=tuple(metric_names),
                   sizes=tuple(sizes))
    nets = make_networks(cfg, env)
    return ppo.part_eval_programs(env, nets, cfg.ppo, part, len(cfg.env.groups),
                                  cfg.env.episode_length)


def remote_build(cfg: ExperimentConfig, env, workers: int | None = None,
                 builder: str = "manimorph_jax.train:part_programs", **extra) -> ppo.RemoteBuild:
    """A RemoteBuild of one worker job per group of `cfg` (default: its training programs):
    the config, the group, the whole env's metric names and sizes, and `extra` arguments."""
    data = config.to_dict(cfg)
    jobs = [{"experiment": data, "part": i, "metric_names": list(env.multi.metric_names),
             "sizes": [env.f_obs, env.f_ctx], **extra} for i in range(len(env.multi.groups))]
    return ppo.RemoteBuild(builder, jobs, workers)


class MjxEnv:
    """The MJX multi-env (manimorph_jax.multi_env.MultiEnv) with the sizes PPO needs.

    Attributes:
      multi: the MultiEnv (one vmapped env.Env per group, concatenated along [B]).
      num_envs: worlds B.
      f_obs, f_ctx: token and context features per node.
      reach_reward: replace the task reward by its "reward/reach" term (smoke-style runs).
      groups_share_context: True: each group is one scene, whose observations share context,
        node_mask and task_id in every world except the object node's context row (env.Env
        .observe), which ppo.morphology_groups relies on.
    """

    groups_share_context = True
    resets_from_pool = True  # step(state, action, fresh): ppo draws the resets of a rollout

    def __init__(self, multi, *, reach_reward: bool = False, _sizes: tuple[int, int] | None = None):
        self.multi = multi
        self.num_envs = multi.batch
        self.reach_reward = reach_reward
        if _sizes is None:
            # Every group emits the same padded layout: one group's shapes are enough (tracing
            # an MJX reset takes seconds per group).
            obs = jax.eval_shape(multi.groups[0].env.reset, jax.random.PRNGKey(0)).obs
            _sizes = (obs.tokens.shape[-1], obs.context.shape[-1])
        self.f_obs, self.f_ctx = _sizes
        if reach_reward and "reward/reach" not in multi.metric_names:
            raise ConfigError("env.reward=reach needs a task with a reach term; metrics are: "
                              + ", ".join(multi.metric_names))

    def reset(self, key: jax.Array):
        return self.multi.reset(key)

    def step(self, state, action: jax.Array, fresh=None):
        return self._reward(self.multi.step(state, action, fresh))

    def _reward(self, state):
        return state.replace(reward=state.metrics["reward/reach"]) if self.reach_reward else state

    def with_batch(self, per_group: int) -> "MjxEnv":
        """The same groups (the same env.Env objects) with `per_group` worlds each: programs
        of both share the one-world step's trace (env.batch_step), e.g. training and eval."""
        from manimorph_jax import multi_env

        groups = [multi_env.Group(g.env, per_group) for g in self.multi.groups]
        return MjxEnv(multi_env.MultiEnv(groups, self.multi.metric_names),
                      reach_reward=self.reach_reward, _sizes=(self.f_obs, self.f_ctx))

    def parts(self) -> list[tuple["MjxEnv", int, int]]:
        """(sub-env, offset, size) per group: ppo runs each group's rollout as its own program,
        compiled at the same time as the others (ppo.make_train_fns, split)."""
        return [(MjxEnv(self.multi.group_env(i), reach_reward=self.reach_reward,
                        _sizes=(self.f_obs, self.f_ctx)), self.multi.offsets[i], g.batch)
                for i, g in enumerate(self.multi.groups)]

    def part_state(self, state, i: int):
        return self._reward(self.multi.part_state(state, i))

    def join(self, states):
        return self._reward(self.multi.join(states))

    # Worker-traced parts (ppo.part_programs, TrainFns.compile(remote=...)):
    def reset_group(self, i: int, key: jax.Array):
        """Group i's raw env state after reset (see MultiEnv.reset_group)."""
        return self.multi.reset_group(i, key)

    def from_groups(self, raws):
        """`reset`'s state from the groups' raw reset states."""
        return self.multi.from_groups(raws)

    def part_raw(self, state, i: int):
        """Group i's raw env state (no computation)."""
        return state.groups[i]

    def part_from_raw(self, raw):
        """This one-group env's state (as `part_state` of a whole env gives it) from its raw
        group state."""
        return self.part_state(self.multi.from_groups([raw]), 0)


def make_networks(cfg: ExperimentConfig, env):
    from manimorph_jax.networks import make_networks as _make

    return _make(cfg.net, f_obs=env.f_obs, f_ctx=env.f_ctx, num_tasks=len(layout.TASKS))


def _learning_key(cfg: ExperimentConfig):
    """The parts of a config that decide the compiled programs (not run.* or seed)."""
    return (cfg.env, cfg.ppo, cfg.net, cfg.run.num_devices, cfg.run.eval_episodes)


@functools.lru_cache(maxsize=4)
def _build(key) -> Trainer:
    env_cfg, ppo_cfg, net_cfg, num_devices, eval_episodes = key
    cfg = ExperimentConfig(name="_", env=env_cfg, ppo=ppo_cfg, net=net_cfg)
    try:
        mesh = ppo.make_mesh(num_devices)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    n_dev = mesh.devices.size
    if env_cfg.impl == "warp" and n_dev > 1:
        # Warp's contact arrays are shared by a group's worlds, not split along them.
        raise ConfigError(f"env.impl warp runs on one device ({n_dev} visible): set "
                          "--run.num-devices 1")
    if cfg.envs_per_group % n_dev:
        raise ConfigError(
            f"{cfg.envs_per_group} worlds per group do not split over {n_dev} devices; make "
            f"ppo.num_envs a multiple of {len(env_cfg.groups) * n_dev}"
        )
    env = make_env(cfg, cfg.envs_per_group)
    nets = make_networks(cfg, env)
    try:
        fns = ppo.make_train_fns(env, nets, ppo_cfg, mesh=mesh, donate=True)
    except ValueError as e:  # e.g. a minibatch that splits into no microbatches of the cap
        raise ConfigError(str(e)) from None
    evaluate = None
    if eval_episodes > 0:
        n_groups = len(env_cfg.groups)
        per_group = -(-eval_episodes // n_groups)
        eval_env = env.with_batch(per_group) if hasattr(env, "with_batch") else make_env(cfg, per_group)
        evaluate = ppo.make_eval_fn(eval_env, nets, ppo_cfg, episode_length=env_cfg.episode_length)
    return Trainer(env=env, nets=nets, fns=fns, evaluate=evaluate)


def build(cfg: ExperimentConfig) -> Trainer:
    """Env, networks, jitted iteration and eval of `cfg`; cached so that repeated runs of one
    config in a process (tests, resume) reuse the compiled programs."""
    return _build(_learning_key(cfg))


def _eval_key(cfg: ExperimentConfig) -> jax.Array:
    return jax.random.fold_in(jax.random.PRNGKey(cfg.seed), 0xE7A1)


_EVAL_COMPILED: dict[tuple, concurrent.futures.Future] = {}


def _in_background(fn) -> concurrent.futures.Future:
    """fn() on a daemon thread (an interrupted run does not wait at exit for a compile)."""
    fut: concurrent.futures.Future = concurrent.futures.Future()

    def work():
        try:
            fut.set_result(fn())
        except BaseException as e:  # noqa: BLE001  handed to whoever waits for the result
            fut.set_exception(e)

    threading.Thread(target=work, name="eval-compile", daemon=True).start()
    return fut


def _eval_inputs(trainer: Trainer, cfg: ExperimentConfig, state: ppo.TrainState):
    """(cache key, abstract inputs) of the evaluation for this trainer and state layout."""
    specs = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=x.sharding),
                         (state.params, state.normalizer, _eval_key(cfg)))
    key = (id(trainer.evaluate), str(jax.tree.structure(specs)),
           tuple((x.shape, str(x.dtype), str(x.sharding)) for x in jax.tree.leaves(specs)))
    return key, specs


def precompile_evaluate(trainer: Trainer, cfg: ExperimentConfig, state: ppo.TrainState,
                        workers: int = 0) -> None:
    """Starts compiling the evaluation in a background thread (once per trainer and layout).

    The evaluation is its own program (another batch, a whole-episode scan); compiled at the end
    of training it takes minutes on a GPU, which a run under --run.time-limit-s may not have.
    Compiled while the first iterations train, that time is hidden; `evaluate` then uses it.
    With `workers` (trace_workers), each group's episodes are traced in a worker process
    (compile_remote_evaluate) instead of the whole evaluation here.
    """
    if trainer.evaluate is None:
        return
    key, specs = _eval_inputs(trainer, cfg, state)
    if key not in _EVAL_COMPILED:
        if workers:
            _EVAL_COMPILED[key] = _in_background(
                lambda: compile_remote_evaluate(trainer, cfg, specs, workers))
        else:
            _EVAL_COMPILED[key] = _in_background(lambda: trainer.evaluate.lower(*specs).compile())


def compile_remote_evaluate(trainer: Trainer, cfg: ExperimentConfig, specs, workers: int,
                            builder: str = "manimorph_jax.train:part_eval_programs"):
    """(params, normalizer, key) -> eval metrics equal to trainer.evaluate's, its groups'
    episodes traced in `workers` processes (`builder`, default part_eval_programs) and compiled
    here; the summary over their concatenated worlds is ppo.eval_summary, as in-process."""
    from manimorph_jax import compile_procs

    n_groups = len(cfg.env.groups)
    per_group = -(-cfg.run.eval_episodes // n_groups)
    build = remote_build(cfg, trainer.env, workers, builder, per_group=per_group)
    progs, _ = compile_procs.compile_in_processes(build.builder, build.jobs, build.workers)
    parts = [progs["eval", i] for i in range(n_groups)]
    want = [(tuple(x.shape), jnp.dtype(x.dtype)) for x in jax.tree.leaves(specs)]
    for p in parts:
        got = [(tuple(a.shape), jnp.dtype(a.dtype)) for a in p.exported.in_avals]
        if p.in_tree != jax.tree.structure(tuple(specs)) or got != want:
            raise ValueError("the worker-traced evaluation takes other inputs than the train state")
    summary = jax.jit(ppo.eval_summary)

    def run(params, normalizer, key):
        outs = [p(params, normalizer, key) for p in parts]
        return summary(*(jnp.concatenate(xs) for xs in zip(*outs)))

    return run


def evaluate(trainer: Trainer, cfg: ExperimentConfig, state: ppo.TrainState) -> dict[str, float]:
    """Deterministic evaluation (mean actions) over run.eval_episodes episodes."""
    fn = trainer.evaluate
    pending = _EVAL_COMPILED.get(_eval_inputs(trainer, cfg, state)[0])
    if pending is not None:
        try:
            fn = pending.result()
        except Exception as e:  # noqa: BLE001  any compile failure: the jitted path reports it
            logging.getLogger(__name__).warning(
                "background compile of the evaluation failed (%s); compiling now", type(e).__name__)
    out = fn(state.params, state.normalizer, _eval_key(cfg))
    out = {k: float(v) for k, v in jax.device_get(out).items()}
    return {k: v for k, v in out.items() if not (k.startswith("eval/") and "/" in k[5:]
            and out.get("eval/episodes/" + k.rsplit("/", 1)[1], 1.0) == 0.0)}


def trace_workers(cfg: ExperimentConfig, trainer: Trainer) -> int:
    """Worker processes for tracing the training programs (run.trace_workers; 0: none)."""
    n_groups = len(cfg.env.groups)
    if cfg.run.trace_workers is not None:
        n = min(cfg.run.trace_workers, n_groups)
    else:
        from manimorph_jax import compile_procs

        n = compile_procs.default_workers(n_groups)
    if n and (cfg.env.kind != "mjx" or trainer.fns.mesh.devices.size != 1
              or jax.process_count() != 1 or cfg.env.impl != "jax"):
        if cfg.run.trace_workers:
            # impl warp: jax.export does not carry Warp's FFI calls to another process.
            raise ConfigError("run.trace_workers needs env.kind=mjx, env.impl=jax, one device "
                              "and one process")
        return 0
    return n


def new_run_dir(cfg: ExperimentConfig) -> Path:
    name = cfg.run.name or time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    return Path(cfg.run.out_dir) / cfg.name / name


def train(
    cfg: ExperimentConfig,
    run_dir: str | Path | None = None,
    *,
    resume: bool = False,
    quiet: bool = False,
) -> tuple[ppo.TrainState, dict[str, float]]:
    """Runs (or resumes) training: the one impure host loop.

    Args:
      cfg: the experiment (on resume: the saved config with any run.* overrides).
      run_dir: output directory (default runs/<exp>/<name or timestamp>/).
      resume: continue from the newest checkpoint in run_dir/checkpoints.
      quiet: no progress lines.

    Returns:
      (final TrainState, summary dict with the last logged metrics and the evaluation).

    Raises:
      ConfigError, checkpoint.CheckpointError: one-line problems with the inputs.
    """
    run_dir = Path(run_dir) if run_dir is not None else new_run_dir(cfg)
    # Multi-host (jax.distributed): every process runs this loop over its own devices' share of
    # the worlds; process 0 alone writes the config, metrics and summaries, while checkpoints are
    # written by Orbax's own multi-process protocol (each host its shards, once).
    primary = jax.process_index() == 0
    quiet = quiet or not primary
    backend = jax.default_backend()
    if not quiet and cfg.env.kind == "mjx" and backend == "cpu":
        print(cpu_note(cfg), flush=True)
    trainer = build(cfg)
    fns = trainer.fns
    ckpt_dir = run_dir / "checkpoints"
    t_start = time.monotonic()
    workers = trace_workers(cfg, trainer)
    if workers:  # the groups' programs traced in worker processes, before init needs them
        fns.compile(log=None if quiet else (lambda msg: print(msg, flush=True)),
                    remote=remote_build(cfg, trainer.env, workers))
    if resume:
        state, step = checkpoint.restore(ckpt_dir, fns.abstract_state())
        if int(state.iteration) != step:
            raise checkpoint.CheckpointError(
                f"checkpoint {ckpt_dir}/{step} holds iteration {int(state.iteration)}"
            )
    else:
        if ckpt_dir.exists() and checkpoint.latest_step(ckpt_dir) is not None:
            raise ConfigError(f"{run_dir} already holds checkpoints; use --resume {run_dir} or a new --name")
        run_dir.mkdir(parents=True, exist_ok=True)
        state = fns.init(jax.random.PRNGKey(cfg.seed))
    if primary:
        config.save_json(cfg, run_dir / "config.json")

    start = int(state.iteration)
    total = cfg.ppo.num_iterations
    stop = total if cfg.run.stop_after is None else min(total, start + cfg.run.stop_after)
    steps = cfg.ppo.steps_per_iteration
    logger = (logging_utils.MetricsLogger(
        run_dir, tensorboard=cfg.run.tensorboard, start_iteration=start, start_step=start * steps
    ) if primary else logging_utils.NullLogger())
    progress = logging_utils.Progress(total, steps, start_iteration=start)
    mngr = checkpoint.manager(ckpt_dir, cfg.run.keep_checkpoints)
    summary: dict[str, float] = {}
    acc, n_acc = None, 0
    if not quiet:
        print(f"run {run_dir}: {cfg.name}, {cfg.ppo.num_envs} worlds on {fns.mesh.devices.size} "
              f"device(s) ({backend}), iterations {start} -> {stop} of {total}"
              + (f"; each minibatch's gradient in {fns.microbatches} microbatches (ppo.max_microbatch "
                 f"{cfg.ppo.max_microbatch})" if fns.microbatches > 1 else "")
              + ("; each rollout's resets drawn before it (ppo.reset_pool)" if fns.reset_pool else ""),
              flush=True)
    timed_out = False
    if start < stop:  # the iteration's programs, compiled at once (a no-op once compiled)
        fns.compile(log=None if quiet else (lambda msg: print(msg, flush=True)))
    if (stop == total or cfg.run.time_limit_s is not None or cfg.run.eval_every) and jax.process_count() == 1:
        # After the training programs: the evaluation's tracing then reuses their traced env
        # steps, and its compile overlaps the first iterations.
        precompile_evaluate(trainer, cfg, state, workers)
    # Under a time limit the final evaluation must fit too: its compile (in the background,
    # guessed to take as long as the setup so far took) and its episodes.
    eval_compile = (_EVAL_COMPILED.get(_eval_inputs(trainer, cfg, state)[0])
                    if trainer.evaluate is not None else None)
    t_eval0 = time.monotonic()
    setup_s = t_eval0 - t_start
    try:
        it = start
        t_iter = time.monotonic()
        while it < stop:
            state, metrics = fns.iteration(state)
            it += 1
            if cfg.run.time_limit_s is not None:
                # The clock must see the device's work, not the host running ahead of it.
                jax.block_until_ready(state.iteration)
                now = time.monotonic()
                last_s, t_iter = now - t_iter, now
                keep = 0.0 if trainer.evaluate is None else _eval_reserve_s(
                    eval_compile is not None and not eval_compile.done(), setup_s, now - t_eval0,
                    last_s, cfg.env.episode_length, cfg.ppo.unroll_length)
                if _out_of_time(cfg.run.time_limit_s, t_start, next_s=last_s + keep):
                    if not quiet:
                        spent = now - t_start
                        why = (f"reached after iteration {it}" if spent > cfg.run.time_limit_s else
                               f"would pass in the next iteration ({last_s:.0f} s, at {spent:.0f} s "
                               f"now" + (f", {keep:.0f} s kept for the final evaluation" if keep else "")
                               + f"); stopping after iteration {it}")
                        print(f"time limit {cfg.run.time_limit_s:g} s {why}; checkpointing and "
                              f"evaluating", flush=True)
                    stop, timed_out = it, True
            if fns.trace_count() > 1 and not quiet and it == start + 2:
                print(f"warning: the iteration was traced {fns.trace_count()} times (recompiled)",
                      file=sys.stderr, flush=True)
            # Accumulate on device (async); sync only when logging.
            acc = metrics if acc is None else jax.tree.map(jnp.add, acc, metrics)
            n_acc += 1
            if it % cfg.run.log_every == 0 or it == stop:
                summary = logging_utils.summarize(jax.device_get(acc), n_acc)
                acc, n_acc = None, 0
                logger.write(it, it * steps, summary)
                if not quiet:
                    progress.print(it, summary)
            if it % cfg.run.checkpoint_every == 0 or it == stop:
                checkpoint.save(mngr, it, state)
                if primary:
                    checkpoint.save_policy(run_dir / checkpoint.POLICY_FILE, state)
            if trainer.evaluate is not None and cfg.run.eval_every and it % cfg.run.eval_every == 0 and it != total:
                ev = evaluate(trainer, cfg, state)
                logger.write_scalars(it * steps, ev)
        if trainer.evaluate is not None and (it == total or timed_out):
            ev = evaluate(trainer, cfg, state)
            logger.write_scalars(it * steps, ev)
            summary = {**summary, **ev}
            if primary:
                (run_dir / "eval_summary.json").write_text(
                    json.dumps({"iteration": it, "env_steps": it * steps, **ev}, indent=2) + "\n"
                )
            if not quiet:
                print("eval: " + ", ".join(f"{k} {v:.3f}" for k, v in ev.items()
                                          if k in ("eval/return", "eval/success")
                                          or k.startswith("eval/success/")), flush=True)
    finally:
        logger.close()
        mngr.close()
    return state, summary


def cpu_note(cfg: ExperimentConfig) -> str:
    """The one-line note for an MJX experiment started on a CPU (what to expect, what to try)."""
    return (f"note: {cfg.name} runs MJX physics on the CPU, where its {len(cfg.env.groups)} "
            f"group(s) take minutes each to trace and compile (2 groups: about 3 min on a 2-core "
            f"CPU, BENCHMARKS.md); it is meant for a GPU. A quick CPU run: make train (EXP=smoke), "
            f"or smaller --ppo.num-envs / --ppo.unroll-length with --run.time-limit-s.")


def _eval_reserve_s(compiling: bool, compile_guess_s: float, compile_elapsed_s: float,
                    iteration_s: float, eval_steps: int, iteration_steps: int) -> float:
    """Seconds a time-limited run keeps for its final evaluation: what is left of the
    evaluation's compile while it still runs (guessed as `compile_guess_s`, the setup's time: the
    evaluation's programs are the same groups' env steps; at least 0) plus its `eval_steps`
    steps at the last iteration's time per step (`iteration_s` for `iteration_steps`; an upper
    guess, as the evaluation steps fewer worlds and does no update)."""
    left = max(0.0, compile_guess_s - compile_elapsed_s) if compiling else 0.0
    return left + iteration_s * eval_steps / max(iteration_steps, 1)


def _out_of_time(limit_s: float | None, t_start: float, next_s: float = 0.0) -> bool:
    """Whether another `next_s` seconds (the last iteration's time) would end past this
    invocation's wall-clock budget (process 0 decides for all)."""
    if limit_s is None:
        return False
    over = time.monotonic() - t_start + next_s > limit_s
    if jax.process_count() > 1:  # every process must stop after the same iteration
        from jax.experimental import multihost_utils

        over = bool(multihost_utils.broadcast_one_to_all(jnp.asarray(over)))
    return over


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m manimorph_jax.train",
        description="Train a registered experiment; other --a.b value flags override its config.",
    )
    p.add_argument("--exp", default="smoke", help="experiment name (see --list)")
    p.add_argument("--name", default=None, help="run directory name (default: UTC timestamp)")
    p.add_argument("--resume", default=None, help="run directory to continue from its last checkpoint")
    p.add_argument("--list", action="store_true", help="list the experiments and exit")
    p.add_argument("--print-config", action="store_true", help="print the resolved config and exit")
    g = p.add_argument_group("multi-host (jax.distributed; see docs/TRAINING.md)")
    g.add_argument("--coordinator", default=None,
                   help="host:port of process 0's coordinator; starts jax.distributed")
    g.add_argument("--num-processes", type=int, default=None, help="processes (hosts) in the job")
    g.add_argument("--process-id", type=int, default=None, help="this process's index, 0..N-1")
    return p


def init_distributed(coordinator: str | None, num_processes: int | None,
                     process_id: int | None) -> None:
    """Starts JAX's distributed runtime when a multi-host job is described; a no-op otherwise.

    Either all three values are given, or none (then the MANIMORPH_COORDINATOR,
    MANIMORPH_NUM_PROCESSES and MANIMORPH_PROCESS_ID environment variables are read, also
    unset = single process). Must run before any JAX computation.
    """
    import os

    if coordinator is None and num_processes is None and process_id is None:
        coordinator = os.environ.get("MANIMORPH_COORDINATOR")
        num_processes = os.environ.get("MANIMORPH_NUM_PROCESSES")
        process_id = os.environ.get("MANIMORPH_PROCESS_ID")
    given = [v is not None for v in (coordinator, num_processes, process_id)]
    if not any(given):
        return
    if not all(given):
        raise ConfigError("multi-host needs all of --coordinator HOST:PORT, --num-processes N and "
                          "--process-id I (or MANIMORPH_COORDINATOR/_NUM_PROCESSES/_PROCESS_ID)")
    try:
        n, i = int(num_processes), int(process_id)
    except ValueError:
        raise ConfigError(f"--num-processes and --process-id must be integers, got "
                          f"{num_processes!r} and {process_id!r}") from None
    if n < 1 or not 0 <= i < n or ":" not in str(coordinator):
        raise ConfigError(f"bad multi-host setup: coordinator {coordinator!r} (HOST:PORT), "
                          f"process {i} of {n} (0 <= id < N)")
    # Cross-process collectives of CPU devices (tests, CPU clusters) go through gloo; GPUs use
    # NCCL regardless. (Asking for the backend here would start it before the runtime.)
    jax.config.update("jax_cpu_collectives_implementation", "gloo")
    jax.distributed.initialize(coordinator_address=str(coordinator), num_processes=n, process_id=i)


def resolve(argv: list[str]) -> tuple[ExperimentConfig, Path | None, bool, argparse.Namespace]:
    """Parses the CLI into (config, run_dir, resume, namespace) without running anything."""
    args, rest = _parser().parse_known_args(argv)
    if args.resume:
        run_dir = Path(args.resume)
        cfg_path = run_dir / "config.json"
        if not cfg_path.exists():
            raise checkpoint.CheckpointError(f"cannot resume: {cfg_path} does not exist")
        cfg = config.load_json(cfg_path)
        if args.exp != cfg.name and any(a == "--exp" or a.startswith("--exp=") for a in argv):
            # `make train RESUME=...` always passes --exp (default smoke): the run decides.
            print(f"note: resuming {cfg.name} from {run_dir}; --exp {args.exp} is ignored", file=sys.stderr)
        new = config.apply_overrides(cfg, rest)
        changed = [f.name for f in dataclasses.fields(cfg) if f.name != "run" and getattr(cfg, f.name) != getattr(new, f.name)]
        if changed:
            raise ConfigError(f"--resume keeps the saved config; only --run.* overrides are allowed (changed: {', '.join(changed)})")
        return new, run_dir, True, args
    cfg = config.apply_overrides(config.get_experiment(args.exp), rest)
    if args.name:
        cfg = dataclasses.replace(cfg, run=dataclasses.replace(cfg.run, name=args.name))
    return cfg, None, False, args


def main(argv: list[str] | None = None) -> int:
    xla_env.configure()  # no effect once a backend has started (tests set it in conftest)
    argv = sys.argv[1:] if argv is None else argv
    logging.getLogger("absl").setLevel(logging.WARNING)
    try:
        cfg, run_dir, resume, args = resolve(argv)
        if args.list:
            for name in config.experiment_names():
                print(name)
            return 0
        if args.print_config:
            print(json.dumps(config.to_dict(cfg), indent=2))
            return 0
        init_distributed(args.coordinator, args.num_processes, args.process_id)
        train(cfg, run_dir, resume=resume)
    except (ConfigError, checkpoint.CheckpointError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
