"""Batch evaluation speed: N episodes per scene of every group, one jitted rollout (GPU script).

    python benchmarks/bench_eval.py [--exp multi_osc] [--episodes 1000] [--episode-length 500]
        [--max-worlds-per-group 1000] [--ckpt RUN_DIR] [--repeats 1] [--out bench_eval]
        [--env.solver-iterations N ...]

Times what `make eval` does for one mode: build the env with min(episodes, max-worlds) worlds
per group, compile the rollout (first call), then evaluate `--episodes` per group (rounds of
fresh keys when episodes > worlds) `--repeats` times. Without --ckpt the network has random
weights (the cost does not depend on their values, only the physics of what they do).
Target (issue 6): 1000 episodes per scene of multi_osc (12 scenes, 500 steps) in < 60 s on one
GPU, compile excluded. Prints a table and writes <out>.json and <out>.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp

from manimorph_jax import config, evaluate, xla_env


def _random_params(ev, key):
    """Freshly initialised network weights (an observation of zeros fixes the shapes)."""
    from manimorph_jax import ppo

    env = ev.env.parts()[0][0] if hasattr(ev.env, "parts") else ev.env  # one group's shapes
    obs = jax.eval_shape(env.reset, key).obs
    obs = jax.tree.map(lambda s: jnp.zeros((1,) + s.shape[1:], s.dtype), obs)
    params = jax.jit(ev.nets.init)(key, obs)
    return params, ppo.init_normalizer(obs.tokens.shape[-1])


def bench(cfg, episodes: int, max_worlds: int, repeats: int, ckpt: str | None) -> dict:
    worlds = min(episodes, max_worlds)
    t0 = time.perf_counter()
    ev = evaluate.build_evaluator(cfg, worlds)
    t_build = time.perf_counter() - t0
    if ckpt:
        loaded = evaluate.load_checkpoint(ckpt)
        params, norm = loaded.params, loaded.normalizer
    else:
        params, norm = _random_params(ev, jax.random.PRNGKey(1))
    p = (params, norm, jnp.float32(0.0))
    t_compile = ev.rollout.compile(p, jax.random.PRNGKey(0), log=lambda m: print(m, flush=True))
    t0 = time.perf_counter()
    jax.block_until_ready(ev.rollout(p, jax.random.PRNGKey(0)))
    t_first = time.perf_counter() - t0 + t_compile
    print(f"first call ran in {time.perf_counter() - t0:.1f} s after the {t_compile:.1f} s compile",
          flush=True)  # under impl warp this call also compiles Warp's kernels
    times = []
    for r in range(repeats):
        t0 = time.perf_counter()
        rows, _ = evaluate.evaluate_policy(ev.rollout, p, jax.random.PRNGKey(100 + r), ev.slices, episodes)
        times.append(time.perf_counter() - t0)
        print(f"evaluation {r + 1}/{repeats}: {episodes} episodes per group in {times[-1]:.1f} s", flush=True)
    t_eval = min(times)
    n_groups = len(cfg.env.groups)
    rounds = -(-episodes // worlds)
    env_steps = rounds * worlds * n_groups * ev.episode_length
    return {
        "experiment": cfg.name, "groups": n_groups, "episodes_per_group": episodes,
        "worlds_per_group": worlds, "rounds": rounds, "episode_length": ev.episode_length,
        "build_s": t_build, "compile_s": t_compile, "first_call_s": t_first, "eval_s": t_eval, "eval_all_s": times,
        "episodes_per_s": episodes * n_groups / t_eval, "env_steps_per_s": env_steps / t_eval,
        "success_mean": float(sum(r["success"] for r in rows) / len(rows)),
        "recompiles": ev.rollout.cache_size() - 1,
    }


def main(argv: list[str] | None = None) -> int:
    xla_env.configure()
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--exp", default="multi_osc")
    p.add_argument("--episodes", type=int, default=1000, help="episodes per group (scene)")
    p.add_argument("--episode-length", type=int, default=None, help="default: the experiment's (500)")
    p.add_argument("--max-worlds-per-group", type=int, default=1000)
    p.add_argument("--ckpt", default=None, help="evaluate this run's policy instead of random weights")
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--out", default="bench_eval")
    args, rest = p.parse_known_args(sys.argv[1:] if argv is None else argv)
    cfg = config.apply_overrides(config.get_experiment(args.exp), rest)
    if args.episode_length:
        cfg = evaluate.eval_config(cfg, args.episode_length)
    dev = jax.devices()[0]
    res = bench(cfg, args.episodes, args.max_worlds_per_group, args.repeats, args.ckpt)
    res.update({"device": f"{dev.platform}:{getattr(dev, 'device_kind', '')}", "jax": jax.__version__,
                "host": platform.node(), "command": " ".join(sys.argv)})
    full = res["eval_s"] * 500 / res["episode_length"]
    head = ("| experiment | device | groups x episodes | worlds/group x rounds | steps | compile+first s "
            "| eval s | episodes/s | env steps/s | eval s at 500 steps (linear) |")
    row = (f"| {res['experiment']} | {res['device']} | {res['groups']} x {res['episodes_per_group']} | "
           f"{res['worlds_per_group']} x {res['rounds']} | {res['episode_length']} | {res['first_call_s']:.1f} | "
           f"{res['eval_s']:.1f} | {res['episodes_per_s']:,.0f} | {res['env_steps_per_s']:,.0f} | {full:.1f} |")
    table = "\n".join([head, "|" + "---|" * 10, row])
    print(table, flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out + ".json").write_text(json.dumps(res, indent=2) + "\n")
    Path(args.out + ".md").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
