"""Batch evaluation of a policy over every world at once, broken down per robot x task x control.

    python -m manimorph_jax.evaluate CKPT [--episodes N] [--modes deterministic,stochastic]
                                     [--out DIR] [--max-worlds-per-group W] [--episode-length T]

CKPT is a run directory (runs/<exp>/<name>: config.json + policy.msgpack, else the newest
orbax checkpoint) or one checkpoint step directory (runs/<exp>/<name>/checkpoints/<step>,
restored with orbax). Every group of the
run's `env.groups` gets N episodes (one per world; more than W worlds per group run in rounds
with fresh keys), all groups stepped in one jitted `lax.scan` over the episode:

  deterministic  the policy's mean action (networks.distributions.mode)
  stochastic     a sample of the policy's Gaussian each step (networks.distributions.sample)

Both modes share one compiled program: the action is mean + noise * std * eps with noise 0 or
1 (a traced scalar). Per group: success rate (an episode succeeds if the env's success flag is
set at any step before its first termination/truncation) with a Wilson score interval, mean
and std of the return, mean episode length. Written to <out>/eval.json, eval.csv and eval.md
(the paper's Table I layout plus a per-robot breakdown). <out> defaults to <run dir>/eval/.

Library use: `rollout_episodes` (pure), `make_rollout_fn` (jitted, any policy
`(params, obs, key) -> action`), `evaluate_policy` (rounds + per-group summary) and
`load_checkpoint`. The host-side parts (files, printing) are at the bottom and say so.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import functools
import json
import logging
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np

from manimorph_jax import layout

MODES = ("deterministic", "stochastic")
"""Evaluation modes: mean action, or a sample of the policy distribution at every step."""

Policy = Callable[[Any, layout.Obs, jax.Array], jax.Array]
"""(params, obs [B], key) -> action [B, N_MAX, A_SLOT]."""


# ----------------------------------------------------------------------------- pure rollout


@flax.struct.dataclass
class EpisodeResults:
    """One episode per world (leading [B]).

    Attributes:
      success: [B] 1.0 if the success flag was set at a step of the episode.
      ret: [B] undiscounted return up to the first termination or truncation.
      length: [B] steps up to and including the first termination or truncation.
      first_success: [B] step index (1-based) of the first success, 0 if none.
    """

    success: jax.Array
    ret: jax.Array
    length: jax.Array
    first_success: jax.Array


def rollout_episodes(env: Any, policy: Policy, params: Any, key: jax.Array,
                     episode_length: int, record: Callable[[Any], Any] | None = None
                     ) -> tuple[EpisodeResults, Any]:
    """Runs one episode in every world of a batched env (pure; jit it).

    Every world starts from `env.reset`; `episode_length` steps are taken and each world's
    statistics freeze at its first termination or truncation (the env auto-resets after it,
    and what follows belongs to another episode: for an env that takes its resets from outside
    the step, `resets_from_pool`, that episode starts from the world's first reset again, so
    the program holds one copy of the reset rather than a second inside the step).

    Args:
      env: batched env (reset(key) -> State [B], step(state, action [B, N_MAX, A_SLOT])).
      policy: (params, obs, key) -> action; one with `for_env(env)` (NetworkPolicy) is
        bound to env first.
      params: the policy's parameters (traced).
      key: PRNG key (resets and the policy's noise).
      episode_length: steps to run (the env's horizon for full episodes).
      record: optional state -> pytree, recorded at the reset and after every step (videos).

    Returns:
      (EpisodeResults [B], trace) where trace is None without `record`, else the recorded
      pytree with a leading [episode_length + 1] plus "alive" [episode_length + 1, B] (1.0
      while the world is still in its first episode; 0 from the step it ended, whose state is
      already the next episode's reset).
    """
    if hasattr(policy, "for_env"):  # NetworkPolicy: shared per morphology group
        policy = policy.for_env(env)
    k_reset, k_act = jax.random.split(key)
    state = env.reset(k_reset)
    b = state.reward.shape[0]
    fresh = (state,) if getattr(env, "resets_from_pool", False) else ()

    def step(carry, xs):
        state, alive, ret, success, length, first = carry
        t, k = xs
        state = env.step(state, policy(params, state.obs, k), *fresh)
        ret = ret + alive * state.reward
        length = length + alive
        s = _success(state.metrics, state.reward) * alive
        first = jnp.where((first == 0) & (s > 0), t + 1.0, first)
        success = jnp.maximum(success, s)
        end = jnp.maximum(jnp.asarray(state.done, jnp.float32),
                          jnp.asarray(state.truncation, jnp.float32))
        alive = alive * (1.0 - end)
        out = None if record is None else {**record(state), "alive": alive}
        return (state, alive, ret, success, length, first), out

    z = jnp.zeros((b,), jnp.float32)
    xs = (jnp.arange(episode_length, dtype=jnp.float32), jax.random.split(k_act, episode_length))
    (_, _, ret, success, length, first), steps = jax.lax.scan(
        step, (state, z + 1.0, z, z, z, z), xs)
    trace = None
    if record is not None:
        first_rec = {**record(state), "alive": z + 1.0}
        trace = jax.tree.map(lambda a, s: jnp.concatenate([a[None], s]), first_rec, steps)
    return EpisodeResults(success=success, ret=ret, length=length, first_success=first), trace


def _success(metrics: dict[str, jax.Array], like: jax.Array) -> jax.Array:
    for name in ("env/success", "success"):
        if name in metrics:
            return jnp.asarray(metrics[name], jnp.float32)
    return jnp.zeros_like(like, jnp.float32)


class RolloutFn:
    """A jitted `rollout_episodes` over (params, key) -> (EpisodeResults, trace).

    Inputs are brought to one canonical form first (strongly typed, committed to the default
    device), so that params from a checkpoint, from an init or from Python floats all reuse
    one compile; `cache_size()` counts the compiles (a recompile guard for tests).

    An env with several parts (the multi-env's groups) and no recorder runs each part's
    episodes as its own program, with key fold_in(key, part); the first call compiles them
    at once in threads (XLA releases the GIL), instead of one program holding every group.
    """

    def __init__(self, env: Any, policy: Policy, episode_length: int,
                 record: Callable[[Any], Any] | None = None, remote: Any = None):
        """remote: a ppo.RemoteBuild whose builder returns `{("eval", i): (jitted, args)}`
        for part i (`part_programs`): the parts are then traced in worker processes."""
        parts = list(env.parts()) if record is None and hasattr(env, "parts") else []
        self._remote = remote if len(parts) > 1 else None
        if len(parts) > 1:
            self._parts = [part_episodes(sub, policy, episode_length, i)
                           for i, (sub, _, _) in enumerate(parts)]
        else:
            self._parts = None
            self._jitted = jax.jit(lambda params, key: rollout_episodes(
                env, policy, params, key, episode_length, record))
        self._compiled: dict[Any, list[Any]] = {}

    def __call__(self, params: Any, key: jax.Array) -> tuple[EpisodeResults, Any]:
        dev = jax.devices()[0]
        params = jax.tree.map(lambda x: jax.device_put(jnp.asarray(x, jnp.asarray(x).dtype), dev), params)
        key = jax.device_put(key, dev)
        if self._parts is None:
            return self._jitted(params, key)
        self.compile(params, key)
        outs = [c(params, key) for c in self._compiled[self._signature(params, key)]]
        return jax.tree.map(lambda *xs: jnp.concatenate(xs), *outs), None

    @staticmethod
    def _signature(params, key):
        return (jax.tree.structure((params, key)),
                tuple((x.shape, x.dtype) for x in jax.tree.leaves((params, key))))

    def compile(self, params: Any, key: jax.Array, log: Callable[[str], None] | None = None) -> float:
        """Compiles the per-part programs for inputs shaped like (params, key), once (a call
        does it too, silently); `log` gets a line per part traced and compiled. Returns the
        seconds it took (0.0 where nothing was left to compile or there are no parts)."""
        if self._parts is None:
            return 0.0
        sig = self._signature(params, key)
        if sig in self._compiled:
            return 0.0
        t0 = time.perf_counter()
        if log:
            log(f"compiling the evaluation: {len(self._parts)} programs, one per group"
                + (f", traced in {self._remote.workers or len(self._parts)} worker processes"
                   if self._remote is not None else ""))
        self._compiled[sig] = self._compile_remote(params, key, log) or self._compile(params, key)
        seconds = time.perf_counter() - t0
        if log:
            log(f"compiled the evaluation in {seconds:.1f} s")
        return seconds

    def _compile(self, params, key) -> list[Any]:
        from manimorph_jax import xla_env

        done, _, _ = xla_env.compile_all((i, f.lower(params, key)) for i, f in enumerate(self._parts))
        return [done[i] for i in range(len(self._parts))]

    def _compile_remote(self, params, key, log=None) -> list[Any] | None:
        """The parts traced in worker processes; None (compile here) where the workers'
        programs take other inputs than these params."""
        if self._remote is None:
            return None
        from manimorph_jax import compile_procs

        progs, _ = compile_procs.compile_in_processes(
            self._remote.builder, self._remote.jobs, self._remote.workers, log=log)
        out = [progs["eval", i] for i in range(len(self._parts))]
        want = [(tuple(x.shape), jnp.dtype(x.dtype)) for x in jax.tree.leaves((params, key))]
        if any(p.in_tree != jax.tree.structure((params, key)) or want != [
                (tuple(a.shape), jnp.dtype(a.dtype)) for a in p.exported.in_avals] for p in out):
            logging.getLogger(__name__).warning(
                "the worker-traced evaluation takes other inputs than these params; tracing "
                "it here")
            return None
        return out

    def cache_size(self) -> int:
        """Compiled variants so far (-1 where this jax has no counter)."""
        if self._parts is not None:
            return len(self._compiled)
        size = getattr(self._jitted, "_cache_size", None)
        return int(size()) if size is not None else -1


def make_rollout_fn(env: Any, policy: Policy, episode_length: int,
                    record: Callable[[Any], Any] | None = None, remote: Any = None) -> RolloutFn:
    """jit of `rollout_episodes` over (params, key) -> (results, trace); one compile per env,
    policy and recorder (params of any value reuse it). remote: see RolloutFn."""
    return RolloutFn(env, policy, episode_length, record, remote)


def part_episodes(sub: Any, policy: Policy, episode_length: int, part: int):
    """Jitted (params, key) -> EpisodeResults of part `part` alone (RolloutFn's per-part
    program; its key is fold_in(key, part))."""
    return jax.jit(lambda params, key: rollout_episodes(
        sub, policy, params, jax.random.fold_in(key, part), episode_length)[0])


def part_episode_programs(sub: Any, nets: Any, ppo_cfg: Any, episode_length: int,
                          part: int) -> dict:
    """{("eval", part): (part_episodes of the network policy, abstract (params, key))} with
    params = (network params, normaliser, noise scale): what a RolloutFn(remote=...)
    builder returns for one part."""
    from manimorph_jax import ppo

    key = jax.ShapeDtypeStruct((2,), jnp.uint32)
    obs = jax.eval_shape(lambda k: jax.tree.map(lambda x: x[:1], sub.reset(k).obs), key)
    params = (*ppo.abstract_params(nets, obs), jax.ShapeDtypeStruct((), jnp.float32))
    run = part_episodes(sub, network_policy(nets, ppo_cfg), episode_length, part)
    return {("eval", part): (run, (params, key))}


def part_programs(experiment: dict, part: int, worlds_per_group: int, metric_names: list[str],
                  sizes: list[int]) -> dict:
    """compile_procs builder (runs in a worker): group `part`'s evaluation program of an
    experiment config (config.to_dict), as RolloutFn runs it (part_episode_programs)."""
    from manimorph_jax import config, train

    cfg = config.from_dict(experiment)
    env = train.make_env(cfg, worlds_per_group, only_group=part,
                         metric_names=tuple(metric_names), sizes=tuple(sizes))
    return part_episode_programs(env, train.make_networks(cfg, env), cfg.ppo,
                                 cfg.env.episode_length, part)


def network_policy(nets: Any, ppo_cfg: Any) -> "NetworkPolicy":
    """The trained policy: params = (network params, normaliser, noise scale []).

    noise 0 gives the mean action (deterministic), 1 a sample of N(mean, std^2) per step
    (networks.distributions.sample), so both modes share one compiled program.
    `rollout_episodes` binds it to its env (NetworkPolicy.for_env), so that the networks run
    once per group of one morphology where the env allows it (ppo.morphology_groups).
    """
    return NetworkPolicy(nets, ppo_cfg)


@dataclasses.dataclass(frozen=True, eq=False)
class NetworkPolicy:
    """A Policy over trained networks (see network_policy).

    Attributes:
      nets: the Networks (policy_apply).
      ppo_cfg: the run's PPOConfig (observation normalisation, share_morphology).
      groups: the obs batch seen as [groups, B / groups] worlds of one morphology each
        (ppo.apply_grouped); 0 applies the networks per world.
    """

    nets: Any
    ppo_cfg: Any
    groups: int = 0

    def for_env(self, env: Any) -> "NetworkPolicy":
        """This policy with `groups` set for env's world batch (ppo.morphology_groups)."""
        from manimorph_jax import ppo

        return dataclasses.replace(self, groups=ppo.morphology_groups(env, self.ppo_cfg))

    def __call__(self, params: Any, obs: layout.Obs, key: jax.Array) -> jax.Array:
        from manimorph_jax import ppo
        from manimorph_jax.networks import distributions

        net_params, normalizer, noise = params
        mean, log_std = ppo.policy_outputs(self.nets, self.ppo_cfg, net_params, normalizer, obs,
                                           self.groups)
        eps = distributions.sample(key, jnp.zeros_like(mean), log_std)
        return distributions.mode(mean, log_std) + noise * eps


def scripted_policy(fn: Callable[[Any, layout.Obs], jax.Array]) -> Policy:
    """Wraps a deterministic `(params, obs) -> action` (manimorph_jax.scripted) as a Policy."""
    return lambda params, obs, key: fn(params, obs)


# ----------------------------------------------------------------------------- groups and stats


@dataclasses.dataclass(frozen=True)
class GroupSlice:
    """A contiguous block of worlds of one (robot, task, control[, variant]) group."""

    robot: str
    task: str
    control: str
    offset: int
    size: int
    variant: str = ""

    @property
    def name(self) -> str:
        v = f"_{self.variant}" if self.variant else ""
        return f"{self.robot}_{self.task}{v}_{self.control}"


def group_slices(groups: Sequence[Any], worlds_per_group: int | Sequence[int]) -> list[GroupSlice]:
    """GroupSlices for groups in env order (config.GroupConfig or (robot, task, control)).

    Args:
      groups: the env's groups in order (MultiEnv and the reacher lay them out contiguously).
      worlds_per_group: one size for all groups, or one per group.
    """
    sizes = ([worlds_per_group] * len(groups) if isinstance(worlds_per_group, int)
             else list(worlds_per_group))
    out, off = [], 0
    for g, n in zip(groups, sizes):
        robot, task, control = ((g.robot, g.task, g.control) if hasattr(g, "robot") else tuple(g)[:3])
        out.append(GroupSlice(robot=robot, task=task, control=control, offset=off, size=int(n),
                              variant=getattr(g, "variant", "") or ""))
        off += int(n)
    return out


def wilson_interval(successes: float, n: float, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (default 95 %).

    Args:
      successes: number of successes k.
      n: number of trials (0 gives (0, 1)).
      z: normal quantile.

    Returns:
      (low, high) in [0, 1].
    """
    if n <= 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2.0 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / denom
    lo = 0.0 if successes <= 0 else max(0.0, centre - half)
    hi = 1.0 if successes >= n else min(1.0, centre + half)
    return lo, hi


def summarize_groups(results: EpisodeResults, slices: Sequence[GroupSlice]) -> list[dict[str, Any]]:
    """Per-group statistics of per-world results.

    Args:
      results: EpisodeResults [B] (numpy or jax).
      slices: contiguous world blocks covering [B].

    Returns:
      One dict per group: robot, task, control, variant, episodes, successes, success,
      success_lo, success_hi (95 % Wilson), return_mean, return_std, length_mean,
      first_success_mean (over successful episodes; NaN if none).
    """
    r = jax.tree.map(np.asarray, jax.device_get(results))
    rows = []
    for s in slices:
        sl = slice(s.offset, s.offset + s.size)
        succ, ret, length, first = r.success[sl], r.ret[sl], r.length[sl], r.first_success[sl]
        k, n = float(succ.sum()), float(s.size)
        lo, hi = wilson_interval(k, n)
        won = first[succ > 0]
        rows.append({
            "group": s.name, "robot": s.robot, "task": s.task, "control": s.control,
            "variant": s.variant, "episodes": int(n), "successes": int(k),
            "success": k / n if n else float("nan"), "success_lo": lo, "success_hi": hi,
            "return_mean": float(ret.mean()) if n else float("nan"),
            "return_std": float(ret.std()) if n else float("nan"),
            "length_mean": float(length.mean()) if n else float("nan"),
            "first_success_mean": float(won.mean()) if won.size else float("nan"),
        })
    return rows


def concat_rounds(rounds: Sequence[EpisodeResults], slices: Sequence[GroupSlice],
                  episodes: int) -> tuple[EpisodeResults, list[GroupSlice]]:
    """Joins R rounds of [B] results into `episodes` per group, groups kept contiguous.

    Returns:
      (results with [len(slices) * episodes], the slices of that layout).
    """
    rounds = [jax.tree.map(np.asarray, jax.device_get(r)) for r in rounds]
    parts, out_slices, off = [], [], 0
    for s in slices:
        per = [jax.tree.map(lambda x: x[s.offset:s.offset + s.size], r) for r in rounds]
        joined = jax.tree.map(lambda *xs: np.concatenate(xs)[:episodes], *per)
        parts.append(joined)
        n = int(joined.success.shape[0])
        out_slices.append(dataclasses.replace(s, offset=off, size=n))
        off += n
    return jax.tree.map(lambda *xs: np.concatenate(xs), *parts), out_slices


def evaluate_policy(rollout_fn: Callable[[Any, jax.Array], EpisodeResults], params: Any,
                    key: jax.Array, slices: Sequence[GroupSlice], episodes: int
                    ) -> tuple[list[dict[str, Any]], EpisodeResults]:
    """`episodes` per group in ceil(episodes / worlds per group) rounds of `rollout_fn`.

    Args:
      rollout_fn: (params, key) -> (EpisodeResults, trace) over the env's worlds
        (make_rollout_fn).
      params: the policy's params.
      key: PRNG key; round i uses fold_in(key, i).
      slices: the env's world blocks (every block the same size W).
      episodes: episodes per group.

    Returns:
      (per-group summary rows, the per-episode results [groups * episodes]).
    """
    w = min(s.size for s in slices)
    n_rounds = max(1, -(-episodes // w))
    rounds = [rollout_fn(params, jax.random.fold_in(key, i))[0] for i in range(n_rounds)]
    results, out = concat_rounds(rounds, slices, episodes)
    return summarize_groups(results, out), results


# ----------------------------------------------------------------------------- tables


def _cell(values: Sequence[float], pct: bool = True) -> str:
    v = [x for x in values if not math.isnan(x)]
    if not v:
        return "-"
    k = 100.0 if pct else 1.0
    m, s = float(np.mean(v)) * k, float(np.std(v)) * k
    return f"{m:.1f}±{s:.1f}"


TABLE_COLUMNS = tuple((c, t) for c in layout.CONTROLS for t in layout.TASKS)
"""Table I columns: (control, task), OSC Lift/Door/Wipe then JNT Lift/Door/Wipe."""


def table_cells(rows: Sequence[dict[str, Any]], key: str = "success") -> dict[tuple[str, str], list[float]]:
    """(control, task) -> the per-robot values of `key` (Table I cells before mean ± std)."""
    cells: dict[tuple[str, str], list[float]] = {}
    for r in rows:
        if r.get("variant"):
            continue
        cells.setdefault((r["control"], r["task"]), []).append(float(r[key]))
    return cells


def table_one(method_cells: dict[str, dict[tuple[str, str], list[float]]], *,
              what: str = "over robots") -> str:
    """Markdown table in the layout of the paper's Table I (success %, mean ± std).

    Args:
      method_cells: method name -> (control, task) -> values in [0, 1] (averaged with their std).
      what: what the ± is taken over (shown in the caption line).
    """
    head = "| Method | " + " | ".join(f"{c.upper()} {t.capitalize()}" for c, t in TABLE_COLUMNS) + " |"
    lines = [f"Success rate (%), mean ± std {what}.", "", head,
             "|---|" + "---|" * len(TABLE_COLUMNS)]
    for method, cells in method_cells.items():
        lines.append(f"| {method} | " + " | ".join(_cell(cells.get(col, [])) for col in TABLE_COLUMNS) + " |")
    return "\n".join(lines)


def group_table(rows: Sequence[dict[str, Any]]) -> str:
    """Markdown table of every group: success with its 95 % interval, return, length."""
    lines = ["| group | episodes | success % (95 % CI) | return (std) | length |",
             "|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['group']} | {r['episodes']} | {100 * r['success']:.1f} "
            f"({100 * r['success_lo']:.1f}-{100 * r['success_hi']:.1f}) | "
            f"{r['return_mean']:.2f} ({r['return_std']:.2f}) | {r['length_mean']:.1f} |")
    return "\n".join(lines)


# ----------------------------------------------------------------------------- checkpoints


class Loaded(NamedTuple):
    """A restored policy: the run's config, its params and normaliser, the checkpoint step.

    Attributes:
      cfg: the run's ExperimentConfig (config.json).
      params: network parameters.
      normalizer: observation normaliser statistics.
      step: training iteration of the checkpoint.
      run_dir: the run directory.
      source: the file or checkpoint directory the policy was read from.
    """

    cfg: Any
    params: Any
    normalizer: Any
    step: int
    run_dir: Path
    source: Path


def resolve_checkpoint(path: str | Path) -> tuple[Path, Path, int | None]:
    """(run dir, checkpoints dir, step or None for the newest) of a run or step directory.

    Raises:
      checkpoint.CheckpointError: neither a run dir with config.json nor a step dir under one.
    """
    from manimorph_jax import checkpoint

    p = Path(path)
    if not p.exists():
        raise checkpoint.CheckpointError(f"no such run or checkpoint directory: {p}")
    if (p / "config.json").exists():
        return p, p / "checkpoints", None
    if p.name.isdigit() and (p.parent.parent / "config.json").exists():
        return p.parent.parent, p.parent, int(p.name)
    if p.name == "checkpoints" and (p.parent / "config.json").exists():
        return p.parent, p, None
    raise checkpoint.CheckpointError(
        f"{p} is neither a run directory (with config.json) nor a checkpoint step directory "
        "(<run>/checkpoints/<step>)")


def load_checkpoint(path: str | Path) -> Loaded:
    """Loads a run's policy: the newest one, or the given checkpoint step's.

    A run directory holding training's policy-only file (checkpoint.POLICY_FILE, rewritten at
    every checkpoint) is read from it: no simulator state, no train.build. A step directory, or
    a run without that file, restores the orbax checkpoint into the experiment's TrainState.

    Args:
      path: runs/<exp>/<name>, runs/<exp>/<name>/checkpoints or .../checkpoints/<step>.

    Raises:
      checkpoint.CheckpointError, config.ConfigError: one-line problems with the input.
    """
    from manimorph_jax import checkpoint, config, ppo, train

    run_dir, ckpt_dir, step = resolve_checkpoint(path)
    try:
        cfg = config.load_json(run_dir / "config.json")
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise checkpoint.CheckpointError(
            f"cannot read {run_dir / 'config.json'}: {type(e).__name__}: {str(e).splitlines()[0][:160]}"
        ) from None
    policy_file = run_dir / checkpoint.POLICY_FILE
    if step is None and policy_file.is_file():
        f_obs = _token_width(cfg)
        params, normalizer, it = checkpoint.load_policy(policy_file, ppo.init_normalizer(f_obs))
        return Loaded(cfg, params, normalizer, it, run_dir, policy_file)
    trainer = train.build(cfg)
    state, step = checkpoint.restore(ckpt_dir, trainer.fns.abstract_state(), step)
    return Loaded(cfg, state.params, state.normalizer, step, run_dir, ckpt_dir / str(step))


def _token_width(cfg: Any) -> int:
    """F_OBS of the experiment's env (the reacher's or the MJX node layout's)."""
    if cfg.env.kind == "reacher":
        from manimorph_jax import reacher

        return reacher.F_OBS
    from manimorph_jax import graph

    return graph.F_OBS


def eval_config(cfg: Any, episode_length: int | None = None) -> Any:
    """The run's config with another episode length (None: the run's)."""
    if episode_length is None:
        return cfg
    return dataclasses.replace(cfg, env=dataclasses.replace(cfg.env, episode_length=int(episode_length)))


# ----------------------------------------------------------------------------- whole evaluation


class Evaluator(NamedTuple):
    """The compiled evaluation of one config: env, networks, rollout function, world layout."""

    env: Any
    nets: Any
    rollout: RolloutFn
    slices: list[GroupSlice]
    episode_length: int


def build_evaluator(cfg: Any, worlds_per_group: int, episode_length: int | None = None) -> Evaluator:
    """Env with `worlds_per_group` worlds in each of cfg.env.groups, networks, jitted rollout.

    Cached on (name, env, ppo, net configs, worlds, length): repeated evaluations of one
    experiment in a process (tests, several checkpoints of a run) reuse the compiled program.
    """
    cfg = eval_config(cfg, episode_length)
    return _build_evaluator(cfg.name, cfg.env, cfg.ppo, cfg.net, int(worlds_per_group))


@functools.lru_cache(maxsize=4)
def _build_evaluator(name: str, env_cfg: Any, ppo_cfg: Any, net_cfg: Any,
                     worlds_per_group: int) -> Evaluator:
    from manimorph_jax import train
    from manimorph_jax.config import ExperimentConfig

    # The name stays: worker processes rebuild this config from its registered experiment
    # (config.from_dict), and an unregistered name fails there.
    cfg = ExperimentConfig(name=name, env=env_cfg, ppo=ppo_cfg, net=net_cfg)
    env = train.make_env(cfg, worlds_per_group)
    nets = train.make_networks(cfg, env)
    rollout = make_rollout_fn(env, network_policy(nets, cfg.ppo), cfg.env.episode_length,
                              remote=_remote_build(cfg, env, worlds_per_group))
    return Evaluator(env=env, nets=nets, rollout=rollout,
                     slices=group_slices(cfg.env.groups, worlds_per_group),
                     episode_length=cfg.env.episode_length)


def _remote_build(cfg: Any, env: Any, worlds_per_group: int) -> Any:
    """Worker processes for tracing the groups' evaluation programs (compile_procs'
    default, as the trainer's), or None."""
    from manimorph_jax import compile_procs, train

    n_groups = len(cfg.env.groups)
    workers = compile_procs.default_workers(n_groups)
    if (not workers or n_groups < 2 or cfg.env.kind != "mjx" or jax.process_count() != 1
            or cfg.env.impl != "jax"):  # Warp's FFI calls stay in the process that traces them
        return None
    return train.remote_build(cfg, env, workers, "manimorph_jax.evaluate:part_programs",
                              worlds_per_group=worlds_per_group)


def evaluate_state(evaluator: Evaluator, state: Any, key: jax.Array, episodes: int,
                   modes: Sequence[str] = MODES, log: Callable[[str], None] | None = None
                   ) -> dict[str, list[dict[str, Any]]]:
    """Per-mode, per-group summaries of a policy.

    Args:
      evaluator: build_evaluator(...).
      state: anything with `params` and `normalizer` (a TrainState, a Loaded).
      key: PRNG key; mode i uses fold_in(key, i).
      episodes: episodes per group.
      modes: subset of MODES.
      log: called with a progress line before and after each mode (the CLI prints them).

    Returns:
      mode -> summary rows (see summarize_groups), each with "mode" added.
    """
    net_params, normalizer = state.params, state.normalizer
    out = {}
    for i, mode in enumerate(modes):
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}; valid: {', '.join(MODES)}")
        noise = jnp.asarray(1.0 if mode == "stochastic" else 0.0, jnp.float32)
        params = (net_params, normalizer, noise)
        compiled = evaluator.rollout.compile(params, key, log) if log and i == 0 else 0.0
        t0 = time.perf_counter()
        if log:
            log(f"{mode}: {episodes} episodes per group, {len(evaluator.slices)} groups, "
                f"{evaluator.episode_length} steps each"
                + ("" if i or compiled else " (first call compiles)"))
        rows, _ = evaluate_policy(evaluator.rollout, params, jax.random.fold_in(key, i),
                                  evaluator.slices, episodes)
        out[mode] = [{"mode": mode, **r} for r in rows]
        if log:
            mean = sum(r["success"] for r in rows) / max(len(rows), 1)
            log(f"{mode}: done in {time.perf_counter() - t0:.1f} s, mean success {mean:.3f}")
    return out


def method_name(cfg: Any) -> str:
    """A Table I row label from a config: the network family (and variant)."""
    net = cfg.net
    name = type(net).__name__.replace("Config", "")
    if getattr(net, "variant", None) == "all_nodes":
        name = "All Nodes"
    if getattr(net, "late_fusion", False):
        name += " (late fusion)"
    return name


# ----------------------------------------------------------------------------- host side (impure)


CSV_FIELDS = ("mode", "group", "robot", "task", "control", "variant", "episodes", "successes",
              "success", "success_lo", "success_hi", "return_mean", "return_std", "length_mean",
              "first_success_mean")


def write_results(out_dir: Path, meta: dict[str, Any], by_mode: dict[str, list[dict]],
                  label: str) -> dict[str, Path]:
    """Writes eval.json, eval.csv and eval.md into out_dir (impure: files)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {"json": out_dir / "eval.json", "csv": out_dir / "eval.csv", "md": out_dir / "eval.md"}
    paths["json"].write_text(json.dumps({**meta, "results": by_mode}, indent=2, allow_nan=True) + "\n")
    with paths["csv"].open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for rows in by_mode.values():
            w.writerows(rows)
    md = [f"# Evaluation of {meta.get('run_dir', '?')} (step {meta.get('step', '?')})", "",
          f"{meta.get('episodes')} episodes per group of {meta.get('episode_length')} steps; "
          "success = the env's success flag set at any step of the episode; 95 % Wilson intervals.",
          ""]
    for mode, rows in by_mode.items():
        md += [f"## {mode}", "", table_one({label: table_cells(rows)}), "", group_table(rows), ""]
    paths["md"].write_text("\n".join(md))
    return paths


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m manimorph_jax.evaluate",
                                description="Evaluate a checkpoint on every robot x task x control group.")
    p.add_argument("ckpt", help="run directory (runs/<exp>/<name>) or checkpoint step directory")
    p.add_argument("--episodes", type=int, default=100, help="episodes per group (default 100)")
    p.add_argument("--modes", default=",".join(MODES),
                   help=f"comma-separated subset of {', '.join(MODES)}")
    p.add_argument("--out", default=None, help="output directory (default <run dir>/eval)")
    p.add_argument("--max-worlds-per-group", type=int, default=1000,
                   help="worlds per group stepped at once; more episodes run in rounds")
    p.add_argument("--episode-length", type=int, default=None,
                   help="steps per episode (default: the run's env.episode_length)")
    p.add_argument("--seed", type=int, default=None, help="evaluation seed (default: the run's seed)")
    return p


def main(argv: list[str] | None = None) -> int:
    """CLI entry (impure: reads checkpoints, writes files, prints)."""
    from manimorph_jax import checkpoint, xla_env
    from manimorph_jax.config import ConfigError

    xla_env.configure()  # no effect once a backend has started (tests set it in conftest)
    logging.getLogger("absl").setLevel(logging.WARNING)
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        modes = tuple(m for m in args.modes.split(",") if m)
        bad = [m for m in modes if m not in MODES]
        if bad or not modes:
            raise ConfigError(f"unknown --modes {','.join(bad) or '(empty)'}; valid: {', '.join(MODES)}")
        if args.episodes < 1 or args.max_worlds_per_group < 1:
            raise ConfigError("--episodes and --max-worlds-per-group must be >= 1")
        if args.episode_length is not None and args.episode_length < 1:
            raise ConfigError("--episode-length must be >= 1")
        loaded = load_checkpoint(args.ckpt)
        worlds = min(args.episodes, args.max_worlds_per_group)
        t0 = time.perf_counter()
        ev = build_evaluator(loaded.cfg, worlds, args.episode_length)
        seed = loaded.cfg.seed if args.seed is None else args.seed
        key = jax.random.fold_in(jax.random.PRNGKey(seed), 0xE7A1)
        by_mode = evaluate_state(ev, loaded, key, args.episodes, modes,
                                 log=lambda m: print(m, file=sys.stderr, flush=True))
        wall = time.perf_counter() - t0
    except (ConfigError, checkpoint.CheckpointError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else loaded.run_dir / "eval"
    meta = {"run_dir": str(loaded.run_dir), "source": str(loaded.source),
            "experiment": loaded.cfg.name, "step": loaded.step,
            "env_steps": loaded.step * loaded.cfg.ppo.steps_per_iteration,
            "episodes": args.episodes, "episode_length": ev.episode_length,
            "worlds_per_group": worlds, "seed": seed, "method": method_name(loaded.cfg),
            "wall_s": wall, "device": str(jax.devices()[0])}
    paths = write_results(out, meta, by_mode, method_name(loaded.cfg))
    for mode, rows in by_mode.items():
        print(f"{mode}:")
        print(group_table(rows))
    print(f"wrote {paths['json']}, {paths['csv']}, {paths['md']} ({wall:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
