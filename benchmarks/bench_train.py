"""Training throughput: env steps/s of the jitted PPO iteration vs the env alone (GPU script).

    python benchmarks/bench_train.py [--exp multi_osc] [--num-envs 1024,4096] [--iterations 5]
                                     [--out bench_train] [overrides such as --ppo.unroll-length 16]

For each world count it builds the experiment, compiles the iteration's programs (at once,
timed; the groups traced in worker processes where run.trace_workers allows, see TRAINING.md),
times the first iteration and then `--iterations` more, then as many again with each phase
waited for (the groups' rollouts, then the update: where the iteration's time goes), the
rollouts' policy work alone (`policy_only_s`: the same policy calls without env steps), and, on the
same env and device, a jitted scan of `unroll_length` env steps with zero actions (physics,
observations, rewards: the bound the training loop cannot beat; skipped with trace workers, as it
would trace the whole multi-env here: bench_env.py measures it). `--iterations 0` compiles and
initialises only. Every row has the compile's CPU seconds in this process (`compile_cpu_s`, its
threads' compiles; the trace workers' time is their own) and the cores that kept busy
(`compile_cores`). It prints a table and writes <out>.json and <out>.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import jax

from manimorph_jax import xla_env
import jax.numpy as jnp

from manimorph_jax import config, logging_utils, ppo, train


def _env_only(env, unroll_length: int):
    def run(state):
        def step(s, _):
            action = jnp.zeros(s.obs.act_mask.shape, jnp.float32)
            return env.step(s, action), None

        return jax.lax.scan(step, state, None, length=unroll_length)[0]

    return jax.jit(run)


def _policy_only(trainer, cfg: config.ExperimentConfig, state, iterations: int) -> float:
    """Seconds per iteration of the rollouts' policy work alone: a jitted scan of
    `unroll_length` policy calls (normalisation, networks, sampling, log-prob) on the first
    group's worlds, each step's observation nudged by the last step's actions (so nothing is
    loop-invariant), times the number of groups (they are of one size, their node slots padded
    to the same N_MAX). Against the rollout phase it says how much of it is the policy."""
    env, nets, p = trainer.env, trainer.nets, cfg.ppo
    parts = list(env.parts()) if hasattr(env, "parts") else [(None, None, p.num_envs)]
    obs = (env.part_state(state.env_state, 0) if hasattr(env, "parts") else state.env_state).obs
    groups = 1 if ppo.morphology_groups(env, p) else 0

    @jax.jit
    def run(params, normalizer, obs, key):
        act = ppo._policy(nets, p, params, normalizer, rows=(0, p.num_envs), groups=groups)

        def step(o, k):
            action, log_prob = act(o, k)
            nudge = 1e-3 * jnp.tanh(jnp.mean(action) + jnp.mean(log_prob))
            return o.replace(tokens=o.tokens + nudge), None

        return jax.lax.scan(step, obs, jax.random.split(key, p.unroll_length))[0].tokens

    key = jax.random.PRNGKey(3)
    jax.block_until_ready(run(state.params, state.normalizer, obs, key))
    t0 = time.perf_counter()
    for _ in range(iterations):
        out = run(state.params, state.normalizer, obs, key)
    jax.block_until_ready(out)
    return (time.perf_counter() - t0) / iterations * len(parts)


def bench(cfg: config.ExperimentConfig, iterations: int, fused: bool = False) -> dict:
    trainer = train.build(cfg)
    if fused:  # one program for the whole iteration instead of per-group rollouts + update
        trainer = trainer._replace(fns=ppo.make_train_fns(
            trainer.env, trainer.nets, cfg.ppo, mesh=trainer.fns.mesh, donate=True, split=False))
    workers = 0 if fused else train.trace_workers(cfg, trainer)
    t0, cpu0 = time.perf_counter(), time.process_time()
    trainer.fns.compile(log=lambda msg: print(msg, flush=True),
                        remote=train.remote_build(cfg, trainer.env, workers) if workers else None)
    t_compile = time.perf_counter() - t0
    # CPU seconds of this process (every thread: XLA compiles in threads here; the trace workers'
    # time is their own) per second of the compile: how many cores the compile kept busy.
    cpu_compile = time.process_time() - cpu0
    t0 = time.perf_counter()
    state = trainer.fns.init(jax.random.PRNGKey(cfg.seed))
    jax.block_until_ready(state)
    t_init = time.perf_counter() - t0
    print(f"init {t_init:.1f} s", flush=True)
    compiled = {
        "num_envs": cfg.ppo.num_envs,
        "unroll_length": cfg.ppo.unroll_length,
        "programs": "fused" if fused else "split",
        "trace_workers": workers,
        "microbatches": trainer.fns.microbatches,
        "reset_pool": trainer.fns.reset_pool,
        "compile_s": round(t_compile, 2),
        "compile_cpu_s": round(cpu_compile, 1),
        "compile_cores": round(cpu_compile / max(t_compile, 1e-9), 2),
        "init_s": round(t_init, 2),
    }
    if iterations == 0:  # compile (and init) only
        return compiled
    t0 = time.perf_counter()
    state, _ = trainer.fns.iteration(state)
    jax.block_until_ready(state)
    t_first = time.perf_counter() - t0
    print(f"first iteration {t_first:.1f} s ({cfg.ppo.steps_per_iteration / t_first:,.0f} env steps/s); "
          f"timing {iterations} more, then {iterations} phase by phase", flush=True)
    t0 = time.perf_counter()
    for _ in range(iterations):
        state, metrics = trainer.fns.iteration(state)
    jax.block_until_ready(state)
    t_iter = (time.perf_counter() - t0) / iterations
    print(f"iterations {t_iter:.2f} s each ({cfg.ppo.steps_per_iteration / t_iter:,.0f} env steps/s)",
          flush=True)
    phases: dict[str, float] = {}
    for _ in range(iterations):  # the same iterations again, each phase waited for and timed
        state, _, secs = trainer.fns.timed_iteration(state)
        for k, v in secs.items():
            phases[k] = phases.get(k, 0.0) + v / iterations
    steps = cfg.ppo.steps_per_iteration
    row = {
        **compiled,
        "first_iteration_s": round(t_first, 2),
        "iteration_s": round(t_iter, 4),
        "train_steps_per_s": round(steps / t_iter, 1),
        "traces": trainer.fns.trace_count(),
        **{f"phase_{k}": round(v, 4) for k, v in phases.items()},
        "policy_only_s": round(_policy_only(trainer, cfg, state, iterations), 4),
    }
    if workers:  # the env-only baseline would trace the whole multi-env here: bench_env has it
        return row
    print("phases " + ", ".join(f"{k} {v:.2f} s" for k, v in phases.items())
          + "; the env alone next (compiles its rollout)", flush=True)
    env_run = _env_only(trainer.env, cfg.ppo.unroll_length)
    env_state = jax.jit(trainer.env.reset)(jax.random.PRNGKey(1))
    env_state = jax.block_until_ready(env_run(env_state))
    t0 = time.perf_counter()
    for _ in range(iterations):
        env_state = env_run(env_state)
    jax.block_until_ready(env_state)
    t_env = (time.perf_counter() - t0) / iterations
    return {**row, "env_steps_per_s": round(steps / t_env, 1),
            "ratio_to_env": round(t_env / t_iter, 3)}


def main(argv=None) -> int:
    xla_env.configure()  # before jax starts its backends
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--exp", default="multi_osc")
    p.add_argument("--num-envs", default="1200,4800",
                   help="comma-separated world counts (multiples of the experiment's groups)")
    p.add_argument("--iterations", type=int, default=5,
                   help="timed iterations after the first; 0: compile and init only")
    p.add_argument("--out", default="bench_train")
    p.add_argument("--fused", action="store_true",
                   help="one program per iteration (default: per-group rollouts + update, "
                        "compiled at once)")
    args, overrides = p.parse_known_args(argv)
    if args.iterations < 0:
        print(f"bench_train: --iterations must be >= 0, got {args.iterations}", file=sys.stderr)
        return 2
    try:
        base = config.apply_overrides(config.get_experiment(args.exp), overrides)
        base = config.apply_overrides(base, ["--run.eval-episodes", "0"])
        # Every count is checked before anything is built.
        cfgs = [config.apply_overrides(base, ["--ppo.num-envs", x]) for x in args.num_envs.split(",")]
    except (config.ConfigError, ValueError) as e:
        print(f"bench_train: {e}", file=sys.stderr)
        return 2
    device = jax.devices()[0]
    rows = []
    for cfg in cfgs:
        n = cfg.ppo.num_envs
        rows.append(bench(cfg, args.iterations, args.fused))
        r = rows[-1]
        if args.iterations == 0:
            print(f"{args.exp} B={n}: compile {r['compile_s']:.1f} s ({r['trace_workers']} trace "
                  f"workers, {r['compile_cpu_s']:.0f} CPU s here, {r['compile_cores']:.1f} cores busy), "
                  f"init {r['init_s']:.2f} s", flush=True)
            continue
        env_part = (f"{r['env_steps_per_s']:,.0f} env-only steps/s, ratio {r['ratio_to_env']:.2f}, "
                    if "env_steps_per_s" in r else "")
        phase_part = (f"rollouts {r['phase_rollout_s']:.3f} s (policy alone {r['policy_only_s']:.3f} s) + "
                      f"update {r['phase_update_s']:.3f} s per iteration, " if "phase_rollout_s" in r else "")
        print(f"{args.exp} B={n}: {r['train_steps_per_s']:,.0f} train steps/s, {env_part}"
              f"{phase_part}compile {r['compile_s']:.1f} s ({r['trace_workers']} trace workers), "
              f"first iteration {r['first_iteration_s']:.1f} s", flush=True)
    meta = {
        "command": " ".join([Path(sys.argv[0]).name] + (argv if argv is not None else sys.argv[1:])),
        "experiment": args.exp,
        "device": f"{device.platform} {getattr(device, 'device_kind', '')} x{len(jax.devices())}",
        "machine": logging_utils.machine_id(),
        "jax": jax.__version__,
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
        "python": platform.python_version(),
        "groups": [g.name for g in base.env.groups],
        "net": type(base.net).__name__,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(f"{args.out}.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=2) + "\n")
    cols = ["num_envs", "programs", "trace_workers", "microbatches", "reset_pool", "compile_s",
            "compile_cpu_s", "compile_cores", "init_s", "train_steps_per_s",
            "env_steps_per_s", "ratio_to_env", "iteration_s", "phase_rollout_s", "policy_only_s",
            "phase_update_s", "first_iteration_s"]
    md = [f"# bench_train: {args.exp} on {meta['device']} (jax {meta['jax']})", "",
          f"`{meta['command']}`", "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(str(r.get(c, "-")) for c in cols) + " |" for r in rows]
    Path(f"{args.out}.md").write_text("\n".join(md) + "\n")
    print("\n".join(md[4:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
