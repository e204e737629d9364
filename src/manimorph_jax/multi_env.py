"""Multi-env: several (robot, task, control) groups stepped inside one jitted step.

Each group is an env.Env vmapped over its own batch size; the groups' observations (padded node
layout, layout.Obs), rewards, dones and truncations are concatenated along [B] at static
offsets, so PPO sees one [B, ...] batch and one [B, N_MAX, A_SLOT] action:

    me = make_multi_env("multi_osc", batch=8192)        # 4 robots x 3 tasks, OSC
    state = me.reset(key)
    state = me.step(state, action)                      # action [B, N_MAX, A_SLOT]

Groups keep their own mjx.Data (models differ), in `MultiState.groups`. Metrics are the union
of the groups' metric names; a world's entry is 0 for names its task does not have.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

import flax.struct
import jax
import jax.numpy as jnp

from manimorph_jax import env as env_lib
from manimorph_jax.layout import A_SLOT, CONTROLS, N_MAX, ROBOTS, TASKS, Obs


@dataclasses.dataclass(frozen=True)
class Group:
    """One vmapped group: an Env and its number of worlds."""

    env: env_lib.Env
    batch: int


@dataclasses.dataclass(frozen=True, kw_only=True)
class GroupSpec:
    """What a group is made of (configs, before loading scenes)."""

    robot: str
    task: str
    control: str
    batch: int
    variant: str | None = None


@flax.struct.dataclass
class MultiState:
    """Concatenated view ([B] = sum of group batches) plus the per-group env states.

    Attributes:
      groups: tuple of env.State, one per group, each with its own leading [b_g].
      obs: Obs [B, ...].  reward, done, truncation: [B].
      metrics: dict name -> [B].
      info: "final_obs" Obs [B, ...], "steps" [B], "episode_return" [B].
    """

    groups: tuple
    obs: Obs
    reward: jax.Array
    done: jax.Array
    truncation: jax.Array
    metrics: dict[str, jax.Array]
    info: dict[str, Any]


def _cat(xs):
    return jax.tree_util.tree_map(lambda *a: jnp.concatenate(a, axis=0), *xs)


class MultiEnv:
    """Static container of groups; `reset`/`step` are pure and jit-able."""

    def __init__(self, groups: Sequence[Group], metric_names: Sequence[str] | None = None):
        if not groups:
            raise ValueError("MultiEnv needs at least one group")
        for g in groups:
            if g.batch < 1:
                raise ValueError(f"group batch must be >= 1, got {g.batch}")
        self.groups = tuple(groups)
        offs = [0]
        for g in self.groups:
            offs.append(offs[-1] + g.batch)
        self.offsets = tuple(offs)
        self.batch = offs[-1]
        if metric_names is None:
            # A group's metric names are its task's reward terms (robot-independent): one
            # shape-only reset per task kind, jitted so that batch_reset reuses its trace.
            names: dict[str, None] = {}
            seen = set()
            for g in self.groups:
                kind = (type(g.env.task), repr(getattr(g.env.task, "cfg", None)))
                if kind in seen:
                    continue
                seen.add(kind)
                terms = jax.eval_shape(jax.jit(g.env.reset), jax.random.PRNGKey(0)).metrics
                names.update(dict.fromkeys(terms))
            metric_names = tuple(names)
        self.metric_names = tuple(metric_names)

    def group_env(self, i: int) -> "MultiEnv":
        """Group i alone, with this env's metric names (its states join back with `join`)."""
        return MultiEnv([self.groups[i]], self.metric_names)

    def part_state(self, state: MultiState, i: int) -> MultiState:
        """Group i's state as `group_env(i)` sees it."""
        return self.group_env(i)._view([state.groups[i]])

    def from_groups(self, group_states: Sequence[env_lib.State]) -> MultiState:
        """The MultiState of per-group env states (`reset`'s result from its groups' resets:
        `reset(key)` equals `from_groups([reset_group(i, k) for i, k in enumerate(split)])`
        with `split = jax.random.split(key, len(groups))`)."""
        return self._view(list(group_states))

    def reset_group(self, i: int, key: jax.Array) -> env_lib.State:
        """Group i's part of `reset`, given its key (see from_groups)."""
        g = self.groups[i]
        return env_lib.batch_reset(g.env, key, g.batch)

    def join(self, states: Sequence[MultiState]) -> MultiState:
        """States of `group_env(i)` for every group i, in order, as one MultiState."""
        return self._view([s.groups[0] for s in states])

    def _view(self, states) -> MultiState:
        def metrics(s, b):
            return {k: s.metrics.get(k, jnp.zeros((b,), jnp.float32)) for k in self.metric_names}

        return MultiState(
            groups=tuple(states),
            obs=_cat([s.obs for s in states]),
            reward=jnp.concatenate([s.reward for s in states]),
            done=jnp.concatenate([s.done for s in states]),
            truncation=jnp.concatenate([s.truncation for s in states]),
            metrics=_cat([metrics(s, g.batch) for s, g in zip(states, self.groups)]),
            info={
                "final_obs": _cat([s.info["final_obs"] for s in states]),
                "steps": jnp.concatenate([s.info["steps"] for s in states]),
                "episode_return": jnp.concatenate([s.info["episode_return"] for s in states]),
            },
        )

    def reset(self, key: jax.Array) -> MultiState:
        """All groups' worlds reset with independent keys."""
        keys = jax.random.split(key, len(self.groups))
        return self.from_groups([self.reset_group(i, k) for i, k in enumerate(keys)])

    def step(self, state: MultiState, action: jax.Array, fresh: MultiState | None = None
             ) -> MultiState:
        """One control step of every world. action: [B, N_MAX, A_SLOT]; fresh: the states the
        worlds that end start from (e.g. `reset(key)`; None: each group's step draws its own,
        env.Env.step)."""
        if action.shape != (self.batch, N_MAX, A_SLOT):
            raise ValueError(f"action has shape {tuple(action.shape)}, expected "
                             f"({self.batch}, {N_MAX}, {A_SLOT})")
        states = []
        for i, (g, s) in enumerate(zip(self.groups, state.groups)):
            a = action[self.offsets[i]:self.offsets[i + 1]]
            states.append(env_lib.batch_step(g.env, s, a, None if fresh is None else fresh.groups[i]))
        return self._view(states)

    def describe(self) -> list[dict[str, Any]]:
        """Static table of the groups (name, control, batch, offset) for logs."""
        return [{"robot": g.env.robot, "task": TASKS[g.env.task_id] if g.env.task_id >= 0 else "?",
                 "control": g.env.cfg.control, "batch": g.batch, "offset": o}
                for g, o in zip(self.groups, self.offsets)]


GROUP_SETS = {
    "multi_osc": ("osc", ROBOTS, TASKS),
    "multi_jnt": ("jnt", ROBOTS, TASKS),
}
"""Named group sets: (control, robots, tasks); every robot x task pair is one group."""


def groups_for(name: str, batch: int) -> list[GroupSpec]:
    """GroupSpecs of a named set with `batch` worlds split as evenly as possible.

    Also accepts "<control>:<Robot>_<task>[,<Robot>_<task>...]", e.g. "osc:Sawyer_lift,IIWA_door".
    """
    if ":" in name:
        control, pairs = name.split(":", 1)
        if control not in CONTROLS:
            raise ValueError(f"unknown control {control!r}; valid: {', '.join(CONTROLS)}")
        combos = []
        for p in pairs.split(","):
            robot, _, task = p.partition("_")
            if robot not in ROBOTS or task.lower() not in TASKS:
                raise ValueError(f"unknown group {p!r}; expected <Robot>_<task> with robot in "
                                 f"{', '.join(ROBOTS)} and task in {', '.join(TASKS)}")
            combos.append((robot, task.lower()))
    elif name in GROUP_SETS:
        control, robots, tasks = GROUP_SETS[name]
        combos = [(r, t) for r in robots for t in tasks]
    else:
        raise ValueError(f"unknown group set {name!r}; valid: {', '.join(GROUP_SETS)} "
                         "or <control>:<Robot>_<task>,...")
    if batch < len(combos):
        raise ValueError(f"batch {batch} is smaller than the {len(combos)} groups of {name!r}")
    base, extra = divmod(batch, len(combos))
    return [GroupSpec(robot=r, task=t, control=control, batch=base + (i < extra))
            for i, (r, t) in enumerate(combos)]


def make_multi_env(groups: str | Sequence[GroupSpec], batch: int | None = None,
                   cfg: env_lib.EnvConfig | None = None,
                   metric_names: Sequence[str] | None = None) -> MultiEnv:
    """Loads scenes and tasks for the groups and builds the MultiEnv.

    Args:
      groups: a name for groups_for (then `batch` is required) or explicit GroupSpecs.
      batch: total worlds for a named set.
      cfg: EnvConfig template (its control is replaced by each group's).
      metric_names: the metric names (default: the union of the groups' own).
    """
    if isinstance(groups, str):
        if batch is None:
            raise ValueError("make_multi_env: a named group set needs `batch`")
        groups = groups_for(groups, batch)
    cfg = cfg or env_lib.EnvConfig()
    out = []
    for gs in groups:
        e = env_lib.make_env(gs.robot, gs.task, dataclasses.replace(cfg, control=gs.control),
                             variant=gs.variant)
        out.append(Group(e, gs.batch))
    return MultiEnv(out, metric_names)
