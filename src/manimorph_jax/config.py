"""Experiment configs: frozen, keyword-only, nested dataclasses, and the CLI override mapper.

An experiment is one `ExperimentConfig(env=EnvConfig(...), ppo=PPOConfig(...), net=<network
config>, run=RunConfig(...), seed=...)`. Named experiments live in one table in the
top-level `experiments/` folder (see `get_experiment`). Command-line overrides such as
`--ppo.num-envs 4096 --seed 3` map onto the dataclass fields through `apply_overrides`; an
unknown field or a bad value fails with one line that names the valid choices.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import json
import math
import sys
import types
import typing
from pathlib import Path
from typing import Any

from manimorph_jax import layout

ENV_KINDS = ("mjx", "reacher")
"""`EnvConfig.kind`: "mjx" is the robosuite port (manimorph_jax.multi_env); "reacher" is the
pure-JAX planar reacher (manimorph_jax.reacher) used by the CPU-sized `smoke` experiment."""

LR_SCHEDULES = ("constant", "linear", "cosine")


class ConfigError(ValueError):
    """A bad experiment name, override or config value (the message is one line)."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class GroupConfig:
    """One vmapped group of identical worlds.

    Attributes:
      robot: one of layout.ROBOTS.
      task: one of layout.TASKS.
      control: one of layout.CONTROLS ("osc" or "jnt").
    """

    robot: str
    task: str
    control: str

    def __post_init__(self):
        for field, value, valid in (
            ("robot", self.robot, layout.ROBOTS),
            ("task", self.task, layout.TASKS),
            ("control", self.control, layout.CONTROLS),
        ):
            if value not in valid:
                raise ConfigError(f"unknown {field} {value!r}; valid choices: {', '.join(valid)}")

    @property
    def name(self) -> str:
        return f"{self.robot}_{self.task}_{self.control}"


WARP_GRAPH_MODES = ("NONE", "JAX", "WARP", "WARP_STAGED", "WARP_STAGED_EX")
"""warp.JaxCallableGraphMode names: env.warp_graph_mode's choices (manimorph_jax.warp_physics)."""
WARP_SUBSTEPS = ("split", "forward")
"""env.warp_substep's choices (manimorph_jax.warp_physics.SUBSTEPS)."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class EnvConfig:
    """Which worlds are simulated.

    Attributes:
      kind: "mjx" (robosuite port) or "reacher" (pure-JAX planar reacher, CPU smoke runs).
      groups: the (robot, task, control) groups; `PPOConfig.num_envs` is split evenly over them.
      episode_length: steps per episode before truncation (robosuite horizon 500 at 20 Hz).
      reward: "task" (the task's shaped reward) or "reach" (only the reaching term, a
        CPU-friendly shape for smoke runs on the MJX env).
      solver_iterations, ls_iterations: constraint-solver iteration caps (default 8 / 8,
        manimorph_jax.env.SOLVER_CAPS; none: the scenes' exported 50 / 50).
      solver_tolerance: the constraint solver's tolerance (default 1e-6,
        manimorph_jax.env.SOLVER_TOLERANCE; none: the scenes' exported 1e-8).
      ls_loop: the solver's line-search loop, "scan" (MJX's, default) or "while"
        (manimorph_jax.env.EnvConfig.ls_loop).
      newton_loop: the solver's Newton loop, "while" (MJX's, default) or "fixed" (its cap's
        iterations in a static-length loop; manimorph_jax.env.EnvConfig.newton_loop).
      stage_barriers: optimization barriers between the physics stages of each substep
        (manimorph_jax.env.EnvConfig.stage_barriers; off by default).
      max_contact_points: MJX's contact cap per world (default 32, manimorph_jax.env.CONTACT_CAP;
        none: every contact slot); under impl warp, the batch's shared contact slots per world.
      impl: MJX's implementation of the physics: "jax" (default) or "warp" (MuJoCo Warp's
        kernels; needs warp-lang: manimorph_jax.warp_physics, manimorph_jax.env.EnvConfig.impl).
      warp_graph_mode: impl warp on a GPU: the CUDA graph mode of MJX's Warp calls
        (manimorph_jax.env.EnvConfig.warp_graph_mode; None: warp_physics.GRAPH_MODE).
      warp_substep: impl warp: "split" (default: mujoco_warp's step1, the controller, step2) or
        "forward" (a constraint-free forward for the controller, then a full step; the
        substep before session 27); manimorph_jax.env.EnvConfig.warp_substep.
    """

    kind: str = "mjx"
    groups: tuple[GroupConfig, ...] = ()
    episode_length: int = 500
    reward: str = "task"
    solver_iterations: int | None = 8  # = manimorph_jax.env.SOLVER_CAPS (config stays jax-free)
    ls_iterations: int | None = 8
    solver_tolerance: float | None = 1e-6  # = manimorph_jax.env.SOLVER_TOLERANCE
    ls_loop: str = "scan"  # one of manimorph_jax.mjx_solver.LS_LOOPS (config stays jax-free)
    newton_loop: str = "while"  # one of manimorph_jax.mjx_solver.NEWTON_LOOPS
    stage_barriers: bool = False
    max_contact_points: int | None = 32  # = manimorph_jax.env.CONTACT_CAP
    impl: str = "jax"  # one of manimorph_jax.warp_physics.IMPLS
    warp_graph_mode: str | None = None  # one of WARP_GRAPH_MODES
    warp_substep: str = "split"  # one of WARP_SUBSTEPS

    def __post_init__(self):
        if self.kind not in ENV_KINDS:
            raise ConfigError(f"unknown env.kind {self.kind!r}; valid choices: {', '.join(ENV_KINDS)}")
        if not self.groups:
            raise ConfigError("env.groups is empty; give at least one robot:task:control group")
        if self.episode_length <= 0:
            raise ConfigError(f"env.episode_length must be positive, got {self.episode_length}")
        if self.reward not in ("task", "reach"):
            raise ConfigError(f"unknown env.reward {self.reward!r}; valid choices: task, reach")
        for name in ("solver_iterations", "ls_iterations", "max_contact_points"):
            v = getattr(self, name)
            if v is not None and v < 1:
                raise ConfigError(f"env.{name} must be >= 1 (or none), got {v}")
        if self.solver_tolerance is not None and not self.solver_tolerance > 0:
            raise ConfigError(f"env.solver_tolerance must be > 0 (or none), got {self.solver_tolerance}")
        if self.ls_loop not in ("scan", "while"):
            raise ConfigError(f"unknown env.ls_loop {self.ls_loop!r}; valid choices: scan, while")
        if self.ls_loop != "scan" and self.stage_barriers:
            raise ConfigError("env.ls_loop while and env.stage_barriers: choose one")
        if self.newton_loop not in ("while", "fixed"):
            raise ConfigError(f"unknown env.newton_loop {self.newton_loop!r}; valid choices: "
                              f"while, fixed")
        if self.newton_loop != "while" and self.stage_barriers:
            raise ConfigError("env.newton_loop fixed and env.stage_barriers: choose one")
        if self.impl not in ("jax", "warp"):
            raise ConfigError(f"unknown env.impl {self.impl!r}; valid choices: jax, warp")
        if self.warp_graph_mode is not None and self.warp_graph_mode not in WARP_GRAPH_MODES:
            raise ConfigError(f"unknown env.warp_graph_mode {self.warp_graph_mode!r}; valid "
                              f"choices: {', '.join(WARP_GRAPH_MODES)}")
        if self.warp_substep not in WARP_SUBSTEPS:
            raise ConfigError(f"unknown env.warp_substep {self.warp_substep!r}; valid choices: "
                              f"{', '.join(WARP_SUBSTEPS)}")
        if self.impl == "warp" and (self.ls_loop != "scan" or self.newton_loop != "while"
                                    or self.stage_barriers):
            raise ConfigError("env.impl warp runs Warp's own solver: env.ls_loop, "
                              "env.newton_loop and env.stage_barriers apply to impl jax only")


@dataclasses.dataclass(frozen=True, kw_only=True)
class PPOConfig:
    """Brax-style PPO hyperparameters.

    Attributes:
      num_envs: parallel worlds in total (split evenly over the env groups and the devices).
      num_timesteps: env steps to train for; `num_iterations` is derived from it.
      unroll_length: rollout steps per iteration (T).
      num_minibatches: minibatches per epoch; T * num_envs must divide evenly.
      num_epochs: passes over each rollout.
      max_microbatch: most samples one forward/backward pass of the update holds: a larger
        minibatch is split into the fewest equal microbatches within it and their gradients
        averaged (the same Adam step, less memory: the Transformer's activations are about
        2 MB a sample, so multi_osc's 32,784-sample minibatches at 8196 worlds need 63 GB in
        one pass); 0: never split.
      learning_rate: Adam step size (peak of the schedule).
      lr_schedule: "constant", "linear" (to 0 at the end) or "cosine".
      max_grad_norm: global gradient-norm clip.
      gamma: discount.
      gae_lambda: GAE lambda.
      clip_eps: PPO ratio clip.
      value_clip_eps: clip of the value change per update (None: unclipped value loss).
      value_coef: weight of the value loss.
      entropy_coef: weight of the entropy bonus.
      reward_scaling: multiplies rewards before GAE.
      normalize_observations: running mean/std of the node tokens, per node slot.
      obs_clip: clip of the normalised tokens.
      normalize_advantages: per-minibatch advantage standardisation.
      share_morphology: where the env's groups are of equal size and their worlds share one
        morphology (`groups_share_context`: the envs here), the networks' context-only parts
        (hypernetworks) run once per group instead of once per world (Networks.policy_apply's
        `shared`), in rollouts and updates; each minibatch then holds an equal share of every
        group's samples (stratified). Same function, less work; False: per world, minibatches
        drawn from all samples at once.
      reset_pool: for envs that take their resets from outside the step
        (`resets_from_pool`: the MJX envs), each rollout's resets are drawn once, by a separate
        program, before it starts (one fresh reset state per world; a world that ends twice in
        one rollout starts both episodes from it), so the rollout's step program holds no copy
        of the reset (29-36 % of one group's env step); False: every step computes a fresh
        reset for every world (env.Env.step without `fresh`), as it also does under several
        processes (jax.distributed; a pool there is not tested). On several devices of one
        process the pool is sharded like the worlds.
    """

    num_envs: int = 3072
    num_timesteps: int = 100_000_000
    unroll_length: int = 32
    num_minibatches: int = 8
    num_epochs: int = 4
    max_microbatch: int = 16384
    learning_rate: float = 3e-4
    lr_schedule: str = "linear"
    max_grad_norm: float = 0.5
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_eps: float = 0.2
    value_clip_eps: float | None = 0.2
    value_coef: float = 0.5
    entropy_coef: float = 0.0
    reward_scaling: float = 1.0
    normalize_observations: bool = True
    obs_clip: float = 10.0
    normalize_advantages: bool = True
    share_morphology: bool = True
    reset_pool: bool = True

    def __post_init__(self):
        if self.lr_schedule not in LR_SCHEDULES:
            raise ConfigError(
                f"unknown ppo.lr_schedule {self.lr_schedule!r}; valid choices: {', '.join(LR_SCHEDULES)}"
            )
        for name in ("num_envs", "num_timesteps", "unroll_length", "num_minibatches", "num_epochs"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"ppo.{name} must be positive, got {getattr(self, name)}")
        if (self.num_envs * self.unroll_length) % self.num_minibatches:
            raise ConfigError(
                f"ppo.num_envs * ppo.unroll_length = {self.num_envs * self.unroll_length} is not "
                f"divisible by ppo.num_minibatches = {self.num_minibatches}"
            )
        if self.max_microbatch < 0:
            raise ConfigError(f"ppo.max_microbatch must be >= 0 (0: never split), got {self.max_microbatch}")

    @property
    def steps_per_iteration(self) -> int:
        return self.num_envs * self.unroll_length

    @property
    def num_iterations(self) -> int:
        return max(1, math.ceil(self.num_timesteps / self.steps_per_iteration))

    @property
    def num_updates(self) -> int:
        """Optimiser steps over the whole run (the LR schedule's horizon)."""
        return self.num_iterations * self.num_epochs * self.num_minibatches


@dataclasses.dataclass(frozen=True, kw_only=True)
class RunConfig:
    """Host-loop settings: output, logging, evaluation, checkpoints. They never change results.

    Attributes:
      out_dir: runs go to <out_dir>/<experiment>/<name or timestamp>/.
      name: run directory name (default: a UTC timestamp).
      log_every: iterations between metrics rows / progress lines.
      checkpoint_every: iterations between checkpoints (the last iteration is always saved).
      keep_checkpoints: checkpoints kept (the newest K).
      eval_episodes: deterministic evaluation episodes at the end (and at each eval_every).
      eval_every: iterations between evaluations during training (0: only at the end).
      num_devices: devices the batch of worlds is sharded over (0: all of jax.devices()).
      tensorboard: also write TensorBoard events.
      stop_after: stop after this many iterations of this invocation (None: run to the end);
        the run can be continued with --resume, as after a preemption.
      time_limit_s: wall-clock budget of this invocation in seconds, counted from the start of
        training (compilation included; None: no limit). When another iteration, as long as
        the last one, would end past it (or one already has), the run checkpoints, runs its
        final evaluation and stops; --resume continues it. The final evaluation's time is kept
        free: what is left of its compile while it still runs (guessed as long as the setup
        before the first iteration) and its episode_length steps at the last iteration's time
        per step (an upper guess). Each invocation runs at least one iteration.
      trace_workers: processes that trace the MJX groups' training programs in parallel
        (compile_procs; the same programs, compiled here). None: one per group, up to the
        CPUs less one, where there are >= 2 groups, >= 4 CPUs, one device and one process;
        0: trace everything in this process.
    """

    out_dir: str = "runs"
    name: str | None = None
    log_every: int = 1
    checkpoint_every: int = 50
    keep_checkpoints: int = 3
    eval_episodes: int = 16
    eval_every: int = 0
    num_devices: int = 0
    tensorboard: bool = True
    stop_after: int | None = None
    time_limit_s: float | None = None
    trace_workers: int | None = None

    def __post_init__(self):
        for name in ("log_every", "checkpoint_every", "keep_checkpoints"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"run.{name} must be positive, got {getattr(self, name)}")
        if self.time_limit_s is not None and self.time_limit_s <= 0:
            raise ConfigError(f"run.time_limit_s must be positive, got {self.time_limit_s}")
        if self.eval_episodes < 0 or self.eval_every < 0 or self.num_devices < 0:
            raise ConfigError("run.eval_episodes, run.eval_every and run.num_devices must be >= 0")
        if self.trace_workers is not None and self.trace_workers < 0:
            raise ConfigError(f"run.trace_workers must be >= 0, got {self.trace_workers}")


@dataclasses.dataclass(frozen=True, kw_only=True)
class ExperimentConfig:
    """A whole experiment.

    Attributes:
      name: the registry name (runs go under runs/<name>/).
      env: EnvConfig.
      ppo: PPOConfig.
      net: a network config (ManiMorphConfig, MetaMorphConfig or ModuMorphConfig).
      run: RunConfig.
      seed: PRNG seed of everything (env resets, init, sampling).
    """

    name: str
    env: EnvConfig
    ppo: PPOConfig
    net: Any
    run: RunConfig = RunConfig()
    seed: int = 0

    def __post_init__(self):
        n_groups = len(self.env.groups)
        if self.ppo.num_envs % n_groups:
            lo = self.ppo.num_envs // n_groups * n_groups
            raise ConfigError(
                f"ppo.num_envs={self.ppo.num_envs} must be a multiple of the {n_groups} env groups "
                f"(e.g. {max(lo, n_groups)} or {lo + n_groups})"
            )

    @property
    def envs_per_group(self) -> int:
        return self.ppo.num_envs // len(self.env.groups)


# ----------------------------------------------------------------------------- registry


def repo_root() -> Path:
    """The checkout holding src/manimorph_jax and experiments/."""
    return Path(__file__).resolve().parents[2]


def _experiments_module() -> types.ModuleType:
    """Imports the top-level experiments/ package (by path from the checkout, else by name)."""
    if "experiments" in sys.modules and hasattr(sys.modules["experiments"], "EXPERIMENTS"):
        return sys.modules["experiments"]
    init = repo_root() / "experiments" / "__init__.py"
    if init.exists():
        spec = importlib.util.spec_from_file_location(
            "experiments", init, submodule_search_locations=[str(init.parent)]
        )
        module = importlib.util.module_from_spec(spec)
        sys.modules["experiments"] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules["experiments"]
            raise
        return module
    return importlib.import_module("experiments")


def experiment_names() -> tuple[str, ...]:
    """Names of every registered experiment, in table order."""
    return tuple(_experiments_module().EXPERIMENTS)


def get_experiment(name: str) -> ExperimentConfig:
    """The registered experiment `name`; an unknown name raises a one-line ConfigError."""
    table = _experiments_module().EXPERIMENTS
    if name not in table:
        raise ConfigError(f"unknown experiment {name!r}; known: {', '.join(table)}")
    return table[name]


# ----------------------------------------------------------------------------- overrides


def _field_types(cls) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _strip_optional(tp) -> tuple[Any, bool]:
    args = typing.get_args(tp)
    if typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else typing.Union[tuple(rest)]), True
    return tp, False


def _parse_scalar(text: str, tp, where: str):
    if tp is bool:
        low = text.lower()
        if low in ("1", "true", "yes", "on"):
            return True
        if low in ("0", "false", "no", "off"):
            return False
        raise ConfigError(f"{where}: expected a bool (true/false), got {text!r}")
    if tp in (int, float, str):
        try:
            return tp(text)
        except ValueError:
            raise ConfigError(f"{where}: expected {tp.__name__}, got {text!r}") from None
    raise ConfigError(f"{where}: cannot parse a value of type {tp}")


def _parse_value(text: str, tp, current, where: str):
    tp, optional = _strip_optional(tp)
    if optional and text.lower() in ("none", "null"):
        return None
    if tp is Any:
        tp = type(current) if current is not None else str
    origin = typing.get_origin(tp)
    if origin is tuple:
        (elem, *_rest) = typing.get_args(tp) or (str,)
        items = [t for t in text.split(",") if t] if text else []
        if dataclasses.is_dataclass(elem):
            names = [f.name for f in dataclasses.fields(elem)]
            out = []
            for item in items:
                parts = item.split(":")
                if len(parts) != len(names):
                    raise ConfigError(
                        f"{where}: expected items {':'.join(names)} separated by commas, got {item!r}"
                    )
                out.append(elem(**dict(zip(names, parts))))
            return tuple(out)
        return tuple(_parse_scalar(t, elem, where) for t in items)
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        for option in typing.get_args(tp):
            try:
                return _parse_scalar(text, option, where)
            except ConfigError:
                continue
        raise ConfigError(f"{where}: cannot parse {text!r} as {tp}")
    return _parse_scalar(text, tp, where)


def _set_path(obj, path: list[str], text: str, flag: str, prefix: str = "--"):
    """Returns a copy of dataclass `obj` with the field at `path` parsed from `text`."""
    names = [f.name for f in dataclasses.fields(obj)]
    head = path[0]
    if head not in names:
        raise ConfigError(
            f"unknown override {flag}; valid fields here: "
            + ", ".join(prefix + n.replace("_", "-") for n in names)
        )
    current = getattr(obj, head)
    if len(path) > 1:
        if not dataclasses.is_dataclass(current):
            raise ConfigError(f"unknown override {flag}: {head} has no sub-fields")
        new = _set_path(current, path[1:], text, flag, f"{prefix}{head.replace('_', '-')}.")
    else:
        if dataclasses.is_dataclass(current):
            sub = ", ".join(f"{flag}.{f.name.replace('_', '-')}" for f in dataclasses.fields(current))
            raise ConfigError(f"override {flag} needs a sub-field: {sub}")
        new = _parse_value(text, _field_types(type(obj))[head], current, flag)
    try:
        return dataclasses.replace(obj, **{head: new})
    except ConfigError:
        raise
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{flag}: {str(e).splitlines()[0]}") from None


def parse_override_args(args: list[str]) -> list[tuple[str, str]]:
    """Splits ["--a.b", "1", "--c=2", "--flag"] into [("--a.b", "1"), ("--c", "2"), ("--flag", "true")]."""
    pairs, i = [], 0
    while i < len(args):
        arg = args[i]
        if not arg.startswith("--") or len(arg) == 2:
            raise ConfigError(f"unexpected argument {arg!r}; overrides look like --ppo.num-envs 64")
        if "=" in arg:
            flag, value = arg.split("=", 1)
            i += 1
        elif i + 1 < len(args) and not args[i + 1].startswith("--"):
            flag, value = arg, args[i + 1]
            i += 2
        else:
            flag, value = arg, "true"
            i += 1
        pairs.append((flag, value))
    return pairs


def apply_overrides(cfg, args: list[str]):
    """Applies CLI-style overrides (`--ppo.num-envs 64 --seed 3 --env.groups Sawyer:lift:osc`).

    Args:
      cfg: an ExperimentConfig (or any dataclass).
      args: the argument list.

    Returns:
      The new config; the input is unchanged.

    Raises:
      ConfigError: one line naming the bad flag and the valid fields or values.
    """
    for flag, value in parse_override_args(args):
        path = flag[2:].replace("-", "_").split(".")
        cfg = _set_path(cfg, path, value, flag)
    return cfg


# ----------------------------------------------------------------------------- json


def to_dict(cfg) -> dict:
    """A JSON-ready dict of a config (network configs carry their class name)."""
    out = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            value = {"__class__": type(value).__name__, **to_dict(value)}
        elif isinstance(value, tuple):
            value = [to_dict(v) if dataclasses.is_dataclass(v) else v for v in value]
        out[f.name] = value
    return out


def _from_dict_like(template, data: dict, where: str):
    if "__class__" in data and data["__class__"] != type(template).__name__:
        raise ConfigError(
            f"{where}: saved config has {data['__class__']}, the experiment has {type(template).__name__}"
        )
    hints = _field_types(type(template))
    kwargs = {}
    for f in dataclasses.fields(template):
        if f.name not in data:
            continue
        value, current = data[f.name], getattr(template, f.name)
        if dataclasses.is_dataclass(current):
            value = _from_dict_like(current, value, f"{where}.{f.name}")
        elif isinstance(value, list):
            elem = typing.get_args(_strip_optional(hints[f.name])[0])
            elem = elem[0] if elem else None
            if elem is not None and dataclasses.is_dataclass(elem):
                value = tuple(elem(**v) for v in value)
            else:
                value = tuple(value)
        kwargs[f.name] = value
    unknown = set(data) - {f.name for f in dataclasses.fields(template)} - {"__class__"}
    if unknown:
        raise ConfigError(f"{where}: unknown saved fields {', '.join(sorted(unknown))}")
    return dataclasses.replace(template, **kwargs)


def from_dict(data: dict) -> ExperimentConfig:
    """Rebuilds an ExperimentConfig saved by `to_dict` (its experiment must be registered)."""
    return _from_dict_like(get_experiment(data["name"]), data, "config")


def save_json(cfg: ExperimentConfig, path: Path) -> None:
    Path(path).write_text(json.dumps(to_dict(cfg), indent=2) + "\n")


def load_json(path: Path) -> ExperimentConfig:
    return from_dict(json.loads(Path(path).read_text()))
