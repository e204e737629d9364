"""Zero-shot generalisation on Lift: unseen objects (Ball, Cylinder) and object physics.

    python -m manimorph_jax.generalize CKPT [--episodes N] [--objects cube,ball,cylinder]
        [--properties density,friction,scale] [--factors 0.5,1,1.5,2] [--grid sweep|full]
        [--robots Jaco,IIWA,Kinova3,Sawyer] [--control osc] [--mode deterministic] [--out DIR]
    python -m manimorph_jax.generalize --policy scripted ...     # the scripted Lift policy

Every robot x object is one env group (the object's exported scene: robosuite's cube, Ball or
Cylinder) whose worlds each carry their own mjx.Model: the object's density, sliding friction
and uniform scale are multiplied by a factor (50 % to 200 % by default), one property at a
time around the nominal object ("sweep") or all combinations ("full"). The policy sees the
varied object through the object node's static context (kind, half sizes, mass, friction are
recomputed from the world's model), as it would see a new object. Success is robosuite's lift
margin measured from the object's own resting height (`_with_relative_success`: robosuite's
absolute 4 cm above the table top is met by a 200 % cube lying on the table). Each (robot, object,
condition) gets N episodes; results are written as gen.json / gen.csv / gen.md and a heat map
gen_heatmap.png (success per robot x object row and condition column) under <out>
(default <run dir>/generalize/).

Per-world models follow MuJoCo Playground's domain-randomisation pattern: only the varied
model fields get a leading world axis (vmap in_axes 0), every other field is shared.
"""

from __future__ import annotations

import argparse
import copy
import csv
import dataclasses
import itertools
import json
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from manimorph_jax import evaluate, graph as graph_lib, layout
from manimorph_jax import multi_env

OBJECTS = {"cube": None, "ball": "ball", "cylinder": "cylinder"}
"""Lift objects: name -> scene variant (None: robosuite's cube, the training object)."""
PROPERTIES = ("density", "friction", "scale")
DEFAULT_FACTORS = (0.5, 1.0, 1.5, 2.0)
VARIED_FIELDS = ("body_mass", "body_inertia", "geom_size", "geom_rbound", "geom_aabb",
                 "geom_friction", "mesh_convex")
"""mjx.Model fields that an object variation changes (the only per-world fields)."""


@dataclasses.dataclass(frozen=True)
class Condition:
    """Multipliers of the object's nominal density, sliding friction and size."""

    density: float = 1.0
    friction: float = 1.0
    scale: float = 1.0

    @property
    def name(self) -> str:
        parts = [f"{p}={getattr(self, p):g}" for p in PROPERTIES if getattr(self, p) != 1.0]
        return ",".join(parts) or "nominal"


def conditions(properties: Sequence[str] = PROPERTIES, factors: Sequence[float] = DEFAULT_FACTORS,
               grid: str = "sweep") -> list[Condition]:
    """The evaluated conditions: nominal first, then one property at a time, or the product.

    Raises:
      ValueError: an unknown property or grid, or a factor <= 0.
    """
    bad = [p for p in properties if p not in PROPERTIES]
    if bad:
        raise ValueError(f"unknown properties {', '.join(bad)}; valid: {', '.join(PROPERTIES)}")
    if any(f <= 0 for f in factors):
        raise ValueError(f"factors must be > 0, got {list(factors)}")
    out = [Condition()]
    if grid == "sweep":
        for p in properties:
            out += [Condition(**{p: float(f)}) for f in factors if f != 1.0]
    elif grid == "full":
        for combo in itertools.product(*[sorted(set(factors) | {1.0}) for _ in properties]):
            c = Condition(**dict(zip(properties, map(float, combo))))
            if c != Condition():
                out.append(c)
    else:
        raise ValueError(f"unknown grid {grid!r}; valid: sweep, full")
    return out


# ----------------------------------------------------------------------------- model variation


def vary_object(mjx_model: Any, idx: Any, density: jax.Array, friction: jax.Array,
                scale: jax.Array) -> Any:
    """The Lift object with its size, density and sliding friction multiplied (pure, vmappable).

    Scale multiplies every object geom's size, bounding radius and box, and for a mesh
    stand-in (the Cylinder prism) its convex hull vertices and faces; mass follows the volume
    at constant density (tasks.lift.set_object_size) and then the density factor multiplies
    mass and inertia; friction multiplies the sliding coefficient only.

    Args:
      mjx_model: the scene's mjx.Model.
      idx: the Lift task's SceneIndex.
      density, friction, scale: [] multipliers (1.0 = nominal).

    Returns:
      The varied mjx.Model.
    """
    from manimorph_jax.tasks.lift import set_object_size

    m = mjx_model
    g = idx.obj_geoms
    g0 = int(g[0])
    m = set_object_size(m, idx, m.geom_size[g0] * scale)
    m = m.replace(geom_aabb=m.geom_aabb.at[g].multiply(scale))
    if len(g) > 1:
        m = m.replace(geom_size=m.geom_size.at[g[1:]].multiply(scale),
                      geom_rbound=m.geom_rbound.at[g[1:]].multiply(scale))
    impl = getattr(m, "_impl", None)
    convex = getattr(impl, "mesh_convex", None)
    if convex:
        mesh_ids = {int(np.asarray(m.geom_dataid)[gg]) for gg in g
                    if int(np.asarray(m.geom_type)[gg]) == 7}  # mjGEOM_MESH
        new = tuple(c.replace(vert=c.vert * scale, face=c.face * scale)
                    if (i in mesh_ids and c is not None) else c for i, c in enumerate(convex))
        m = m.replace(_impl=impl.replace(mesh_convex=new))
    b = idx.obj_body
    m = m.replace(body_mass=m.body_mass.at[b].multiply(density),
                  body_inertia=m.body_inertia.at[b].multiply(density),
                  geom_friction=m.geom_friction.at[g, 0].multiply(friction))
    return m


def batch_models(mjx_model: Any, idx: Any, conds: Sequence[Condition], repeat: int
                 ) -> tuple[Any, Any]:
    """Per-world models: each condition `repeat` times, conditions contiguous.

    Returns:
      (model whose VARIED_FIELDS leaves have a leading [len(conds) * repeat], in_axes pytree
      with 0 on those leaves and None elsewhere).
    """
    f = {p: jnp.repeat(jnp.asarray([getattr(c, p) for c in conds], jnp.float32), repeat)
         for p in PROPERTIES}
    batched = jax.jit(jax.vmap(lambda d, fr, s: vary_object(mjx_model, idx, d, fr, s)))(
        f["density"], f["friction"], f["scale"])
    flat, treedef = jax.tree_util.tree_flatten_with_path(mjx_model)
    flat_b = jax.tree_util.tree_leaves(batched)
    leaves, axes = [], []
    for (path, x), xb in zip(flat, flat_b):
        varied = any(name in jax.tree_util.keystr(path) for name in VARIED_FIELDS)
        leaves.append(xb if varied else x)
        axes.append(0 if varied else None)
    return jax.tree_util.tree_unflatten(treedef, leaves), jax.tree_util.tree_unflatten(treedef, axes)


def _with_object_context(state: Any, env: Any, model: Any) -> Any:
    """Writes the object's context computed from `model` into obs and final_obs."""
    ctx = env.task.object_context(env.scene, model)
    node = env.graph.object_node
    start = graph_lib.CTX_OBJ_COLS.start

    def patch(obs):
        return obs.replace(context=obs.context.at[node, start:start + ctx.shape[0]].set(ctx))

    info = {**state.info, "final_obs": patch(state.info["final_obs"])}
    return state.replace(obs=patch(state.obs), info=info)


LIFT_MARGIN = 0.04
"""robosuite Lift's success margin: object centre above the table top by 4 cm."""
_HEIGHT_COL = graph_lib.OBJ_COLS.start + 17
"""Token column of Lift's object height above the table (tasks.F_OBJ extras[1])."""


def rest_height(env: Any, model: Any) -> jax.Array:
    """[] height of the object's centre above its bottom (resting on the table) in `model`."""
    from manimorph_jax.tasks import common

    idx = env.task.idx
    g = int(idx.obj_geoms[0])
    if idx.obj_geom_type == 7:  # mjGEOM_MESH: the stand-in's box half height
        return model.geom_aabb[g, 5]
    return common.bottom_offset(idx.obj_kind, model.geom_size[g])


def _with_relative_success(state: Any, env: Any, model: Any) -> Any:
    """Success as the object lifted by robosuite's margin above its own resting height.

    robosuite's check (centre > table top + 4 cm) is met by a cube of twice the size lying on
    the table (half size 4.2 cm); here the centre must rise above table top + 4 cm plus the
    extra resting height of the varied object over the nominal one, so that the nominal
    condition is robosuite's check exactly. Read from the pre-reset observation
    (info["final_obs"]); robosuite's flag stays in metrics["env/success_abs"].
    """
    rise = rest_height(env, model) - rest_height(env, env.mjx_model)
    height = state.info["final_obs"].tokens[env.graph.object_node, _HEIGHT_COL]
    lifted = (height - rise > LIFT_MARGIN).astype(jnp.float32)
    metrics = {**state.metrics, "env/success_abs": state.metrics["env/success"], "env/success": lifted}
    return state.replace(metrics=metrics)


def _bound(env: Any, model: Any) -> Any:
    """A shallow copy of env.Env simulating `model` (traced inside vmap)."""
    e = copy.copy(env)
    e.mjx_model = model
    return e


class VariedMultiEnv(multi_env.MultiEnv):
    """A MultiEnv whose groups step one mjx.Model per world (see batch_models)."""

    def __init__(self, groups: Sequence[multi_env.Group], models: Sequence[tuple[Any, Any]]):
        super().__init__(groups)
        if len(models) != len(self.groups):
            raise ValueError("VariedMultiEnv needs one (models, in_axes) per group")
        self.models = tuple(models)
        self.metric_names = self.metric_names + ("env/success_abs",)

    def reset(self, key: jax.Array) -> multi_env.MultiState:
        keys = jax.random.split(key, len(self.groups))
        states = []
        for g, (mb, axes), k in zip(self.groups, self.models, keys):
            fn = lambda m, kk, env=g.env: _with_relative_success(
                _with_object_context(_bound(env, m).reset(kk), env, m), env, m)
            states.append(jax.vmap(fn, in_axes=(axes, 0))(mb, jax.random.split(k, g.batch)))
        return self._view(states)

    def step(self, state: multi_env.MultiState, action: jax.Array) -> multi_env.MultiState:
        states = []
        for i, (g, (mb, axes), s) in enumerate(zip(self.groups, self.models, state.groups)):
            a = action[self.offsets[i]:self.offsets[i + 1]]
            fn = lambda m, ss, aa, env=g.env: _with_relative_success(
                _with_object_context(_bound(env, m).step(ss, aa), env, m), env, m)
            states.append(jax.vmap(fn, in_axes=(axes, 0, 0))(mb, s, a))
        return self._view(states)


def build_env(robots: Sequence[str], objects: Sequence[str], conds: Sequence[Condition],
              worlds_per_condition: int, control: str, episode_length: int,
              reach_reward: bool = False) -> tuple[Any, list[evaluate.GroupSlice]]:
    """The generalisation env (train.MjxEnv over a VariedMultiEnv) and its world slices.

    Groups are robot-major (robot, then object); inside a group the conditions are contiguous
    blocks of `worlds_per_condition` worlds.
    """
    from manimorph_jax import env as env_lib
    from manimorph_jax import train

    bad = [o for o in objects if o not in OBJECTS]
    if bad:
        raise ValueError(f"unknown objects {', '.join(bad)}; valid: {', '.join(OBJECTS)}")
    bad = [r for r in robots if r not in layout.ROBOTS]
    if bad:
        raise ValueError(f"unknown robots {', '.join(bad)}; valid: {', '.join(layout.ROBOTS)}")
    # No per-reset cube-size sampling: each world's object is exactly its condition's.
    cfg = env_lib.EnvConfig(control=control, horizon=episode_length, randomize_model=False)
    groups, models, slices, off = [], [], [], 0
    for robot in robots:
        for obj in objects:
            e = env_lib.make_env(robot, "lift", cfg, variant=OBJECTS[obj])
            n = worlds_per_condition * len(conds)
            groups.append(multi_env.Group(e, n))
            models.append(batch_models(e.mjx_model, e.task.idx, conds, worlds_per_condition))
            for c in conds:
                slices.append(evaluate.GroupSlice(robot=robot, task="lift", control=control,
                                                  offset=off, size=worlds_per_condition,
                                                  variant=f"{obj}:{c.name}"))
                off += worlds_per_condition
    return train.MjxEnv(VariedMultiEnv(groups, models), reach_reward=reach_reward), slices


def annotate(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Adds object / condition / property / factor columns parsed from each row's variant."""
    out = []
    for r in rows:
        obj, _, cond = r["variant"].partition(":")
        prop, factor = "nominal", 1.0
        if cond != "nominal" and "," not in cond:
            prop, _, f = cond.partition("=")
            factor = float(f)
        out.append({**r, "object": obj, "condition": cond, "property": prop, "factor": factor})
    return out


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """Success % per robot x object (rows) and condition (columns)."""
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    keys = list(dict.fromkeys((r["robot"], r["object"]) for r in rows))
    cell = {(r["robot"], r["object"], r["condition"]): r for r in rows}
    lines = ["| robot | object | " + " | ".join(conds) + " |", "|---|---|" + "---|" * len(conds)]
    for robot, obj in keys:
        vals = []
        for c in conds:
            r = cell.get((robot, obj, c))
            vals.append("-" if r is None else f"{100 * r['success']:.0f}")
        lines.append(f"| {robot} | {obj} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def heatmap(rows: Sequence[dict[str, Any]], path: Path, title: str = "") -> Path:
    """Success heat map (robot x object rows, condition columns) as PNG (matplotlib, Agg)."""
    from manimorph_jax.plots import pyplot

    plt = pyplot()
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    keys = list(dict.fromkeys((r["robot"], r["object"]) for r in rows))
    grid = np.full((len(keys), len(conds)), np.nan)
    for r in rows:
        grid[keys.index((r["robot"], r["object"])), conds.index(r["condition"])] = 100 * r["success"]
    fig, ax = plt.subplots(figsize=(1.0 + 0.75 * len(conds), 0.9 + 0.35 * len(keys)), dpi=80)
    im = ax.imshow(grid, vmin=0, vmax=100, cmap="viridis", aspect="auto")
    ax.set_xticks(range(len(conds)), [c.replace(",", "\n") for c in conds], rotation=45,
                  ha="right", fontsize=7)
    ax.set_yticks(range(len(keys)), [f"{r} {o}" for r, o in keys], fontsize=7)
    for i in range(len(keys)):
        for j in range(len(conds)):
            if not np.isnan(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", fontsize=6,
                        color="white" if grid[i, j] < 50 else "black")
    fig.colorbar(im, ax=ax, label="success %")
    ax.set_title(title or "Lift zero-shot success (%)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- CLI (impure)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m manimorph_jax.generalize",
                                description="Zero-shot Lift generalisation: objects x density/friction/scale.")
    p.add_argument("ckpt", nargs="?", default=None, help="run directory or checkpoint step directory")
    p.add_argument("--policy", default="checkpoint", choices=("checkpoint", "scripted"))
    p.add_argument("--episodes", type=int, default=100, help="episodes per robot x object x condition")
    p.add_argument("--objects", default=",".join(OBJECTS))
    p.add_argument("--properties", default=",".join(PROPERTIES))
    p.add_argument("--factors", default=",".join(f"{f:g}" for f in DEFAULT_FACTORS))
    p.add_argument("--grid", default="sweep", choices=("sweep", "full"))
    p.add_argument("--robots", default=",".join(layout.ROBOTS))
    p.add_argument("--control", default=None, help="osc or jnt (default: the run's Lift control)")
    p.add_argument("--mode", default="deterministic", choices=evaluate.MODES)
    p.add_argument("--episode-length", type=int, default=None)
    p.add_argument("--max-worlds-per-condition", type=int, default=250)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--out", default=None)
    return p


def main(argv: list[str] | None = None) -> int:
    """CLI entry (impure: loads checkpoints, writes files, prints)."""
    from manimorph_jax import checkpoint, config, scripted, train, xla_env
    from manimorph_jax.config import ConfigError

    xla_env.configure()  # no effect once a backend has started
    logging.getLogger("absl").setLevel(logging.WARNING)
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        split = lambda s: [x for x in s.split(",") if x]
        robots, objects, props = split(args.robots), split(args.objects), split(args.properties)
        try:
            factors = [float(f) for f in split(args.factors)]
        except ValueError:
            raise ConfigError(f"--factors must be numbers, got {args.factors!r}") from None
        conds = conditions(props, factors, args.grid)
        if args.episodes < 1 or args.max_worlds_per_condition < 1:
            raise ConfigError("--episodes and --max-worlds-per-condition must be >= 1")
        if args.policy == "checkpoint":
            if args.ckpt is None:
                raise ConfigError("give a run directory / checkpoint, or --policy scripted")
            loaded = evaluate.load_checkpoint(args.ckpt)
            cfg = loaded.cfg
            if cfg.env.kind != "mjx":
                raise ConfigError(f"experiment {cfg.name} runs the {cfg.env.kind} env; "
                                  "generalisation needs an MJX (robosuite) policy")
            lift = [g for g in cfg.env.groups if g.task == "lift"]
            control = args.control or (lift or cfg.env.groups)[0].control
            out = Path(args.out) if args.out else loaded.run_dir / "generalize"
        else:
            control = args.control or "osc"
            cfg = config.get_experiment(f"sawyer_lift_{control}")
            loaded = None
            out = Path(args.out or "runs/generalize_scripted")
        length = args.episode_length or cfg.env.episode_length
        worlds = min(args.episodes, args.max_worlds_per_condition)
        t0 = time.perf_counter()
        env, slices = build_env(robots, objects, conds, worlds, control, length,
                                reach_reward=cfg.env.reward == "reach")
        if loaded is not None:
            nets = train.make_networks(cfg, env)
            policy = evaluate.network_policy(nets, cfg.ppo)
            noise = jnp.asarray(1.0 if args.mode == "stochastic" else 0.0, jnp.float32)
            params = (loaded.params, loaded.normalizer, noise)
            label = evaluate.method_name(cfg)
        else:
            policy, params, label = evaluate.scripted_policy(scripted.lift_policy), scripted.LiftParams(), "scripted"
        seed = cfg.seed if args.seed is None else args.seed
        key = jax.random.fold_in(jax.random.PRNGKey(seed), 0x6E4)
        rollout = evaluate.make_rollout_fn(env, policy, length)
        rows, _ = evaluate.evaluate_policy(rollout, params, key, slices, args.episodes)
        rows = annotate([{"mode": args.mode, **r} for r in rows])
        wall = time.perf_counter() - t0
    except (ConfigError, checkpoint.CheckpointError, ValueError) as e:
        print(f"error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    meta = {"run_dir": str(loaded.run_dir) if loaded else None, "policy": label,
            "step": loaded.step if loaded else None, "control": control, "mode": args.mode,
            "episodes": args.episodes, "episode_length": length, "grid": args.grid,
            "conditions": [c.name for c in conds], "wall_s": wall, "device": str(jax.devices()[0])}
    (out / "gen.json").write_text(json.dumps({**meta, "results": rows}, indent=2) + "\n")
    fields = list(evaluate.CSV_FIELDS) + ["object", "condition", "property", "factor"]
    with (out / "gen.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    table = markdown_table(rows)
    (out / "gen.md").write_text(
        f"# Lift generalisation: {label} ({control.upper()}, {args.mode})\n\n"
        f"Success % over {args.episodes} episodes of {length} steps per cell; conditions multiply "
        "the object's nominal density / sliding friction / size.\n\n" + table + "\n")
    heatmap(rows, out / "gen_heatmap.png", f"{label} {control.upper()} Lift zero-shot success (%)")
    print(table)
    print(f"wrote {out}/gen.json, gen.csv, gen.md, gen_heatmap.png ({wall:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
