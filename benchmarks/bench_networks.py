"""Policy/value network throughput: forward pass and PPO-loss gradient, per model family.

    make bench-nets                                   # GPU: 8196 worlds (12 groups) x N_MAX nodes
    make bench-nets ARGS="--dtype bfloat16"           # bf16 matmuls
    .venv/bin/python benchmarks/bench_networks.py --tiny --batch 8 --groups 2 --iters 1   # CPU smoke

For each family it times (after compiling and `--warmup` calls) the jitted forward of policy and
value together, the policy alone with and without its morphology cache (a rollout step), and
the jitted value-and-grad of a PPO-like loss (clipped surrogate + value loss - entropy bonus)
over one batch; it reports worlds/s, nodes/s, compile seconds and parameter counts, prints a
table and writes <out>/bench_networks.json and .md. The batch is `--groups` groups of one
morphology each (a multi_osc minibatch: every world of a group has the same context except the
object node's row), and the policy and the grad are timed a second time with the networks'
`shared=True` (hypernetworks once per group, what PPO runs) on the same batch seen as
[groups, worlds].
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
import time
from typing import Any

import jax

from manimorph_jax import xla_env
import jax.numpy as jnp
import numpy as np

from manimorph_jax.layout import A_SLOT, N_MAX, Obs
from manimorph_jax.networks import ManiMorphConfig, MetaMorphConfig, ModuMorphConfig, make_networks
from manimorph_jax.networks import distributions

FAMILIES = {
    "manimorph": lambda **kw: ManiMorphConfig(variant="mean", **kw),
    "all_nodes": lambda **kw: ManiMorphConfig(variant="all_nodes", **kw),
    "manimorph_late": lambda **kw: ManiMorphConfig(variant="mean", late_fusion=True, **kw),
    "modumorph": lambda **kw: ModuMorphConfig(**kw),
    "metamorph": lambda **kw: MetaMorphConfig(**kw),
}
DEFAULT_FAMILIES = ("manimorph", "all_nodes", "modumorph", "metamorph")
TINY = dict(
    d_model=16, num_layers=1, num_heads=2, ff_dim=32, context_dim=16, task_embed_dim=8,
    film_hidden=(16,),
)
# graph.F_OBS / graph.F_CTX of the env (not imported: this script needs no mujoco).
DEFAULT_F_OBS, DEFAULT_F_CTX = 50, 36
NUM_TASKS = 3


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--batch", type=int, default=8196, help="worlds per call (default 8196)")
    p.add_argument("--groups", type=int, default=12,
                   help="morphology groups in the batch (default 12, as multi_osc; must divide --batch)")
    p.add_argument("--iters", type=int, default=20, help="timed calls per measurement")
    p.add_argument("--warmup", type=int, default=2, help="untimed calls after compiling")
    p.add_argument("--out", default="runs/bench_networks", help="directory for the JSON and md")
    p.add_argument(
        "--families",
        default=",".join(DEFAULT_FAMILIES),
        help=f"comma-separated, from {', '.join(FAMILIES)}",
    )
    p.add_argument("--dtype", default="float32", choices=("float32", "bfloat16"))
    p.add_argument("--n-max", type=int, default=N_MAX, help="node slots per world")
    p.add_argument("--f-obs", type=int, default=DEFAULT_F_OBS)
    p.add_argument("--f-ctx", type=int, default=DEFAULT_F_CTX)
    p.add_argument("--tiny", action="store_true", help="tiny configs (CPU smoke test)")
    args = p.parse_args(argv)
    names = tuple(f for f in args.families.split(",") if f)
    bad = [f for f in names if f not in FAMILIES]
    if bad or not names:
        which = bad[0] if bad else "(none)"
        p.error(f"unknown family {which}; valid choices: {', '.join(FAMILIES)}")
    if args.batch <= 0 or args.iters <= 0 or args.warmup < 0:
        p.error("--batch and --iters must be positive, --warmup >= 0")
    if args.groups <= 0 or args.batch % args.groups:
        p.error(f"--groups must be positive and divide --batch={args.batch}, got {args.groups}")
    args.families = names
    return args


def make_batch(key: jax.Array, b: int, n_max: int, f_obs: int, f_ctx: int, groups: int = 1) -> Obs:
    """Random worlds in the padded layout: base, 7 joints, hand, object, then padding.

    `groups` contiguous groups of worlds share context and task (the object node's context row
    is each world's own). Half the worlds use JNT action slots (joint slot 0 + gripper), half
    OSC (hand 0..6).
    """
    real = min(10, n_max)
    k_tok, k_ctx, k_task = jax.random.split(key, 3)
    node = jnp.arange(n_max)
    node_mask = jnp.broadcast_to(node < real, (b, n_max))
    types = jnp.select([node == 0, node < real - 2, node == real - 2], [0, 1, 2], 3)
    one_hot = jax.nn.one_hot(types, 4)
    ctx = jax.random.normal(k_ctx, (b, n_max, f_ctx))
    first = jnp.repeat(ctx.reshape((groups, b // groups) + ctx.shape[1:])[:, 0], b // groups, axis=0)
    ctx = jnp.where((node == real - 1)[:, None], ctx, first).at[..., :4].set(one_hot)
    keep = node_mask[..., None]
    jnt = (node[:, None] >= 1) & (node[:, None] < real - 2) & (jnp.arange(A_SLOT) == 0)
    jnt = jnt | ((node[:, None] == real - 2) & (jnp.arange(A_SLOT) == A_SLOT - 1))
    osc = (node[:, None] == real - 2) & (jnp.arange(A_SLOT) >= 0)
    use_jnt = (jnp.arange(b) % 2 == 0)[:, None, None]
    return Obs(
        tokens=jnp.where(keep, jax.random.normal(k_tok, (b, n_max, f_obs)), 0.0),
        context=jnp.where(keep, ctx, 0.0),
        node_mask=node_mask,
        act_mask=jnp.where(use_jnt, jnt, osc),
        task_id=jnp.repeat(jax.random.randint(k_task, (groups,), 0, NUM_TASKS), b // groups),
        robot_id=jnp.arange(b, dtype=jnp.int32) % 4,
    )


def in_groups(tree: Any, groups: int) -> Any:
    """Leaves [B, ...] as [groups, B / groups, ...] (the networks' shared=True layout)."""
    return jax.tree_util.tree_map(lambda x: x.reshape((groups, -1) + x.shape[1:]), tree)


def ppo_like_loss(nets, params, obs, action, old_log_prob, advantage, target, groups=0):
    """Clipped surrogate + 0.5 value MSE - 0.01 entropy, as in a PPO minibatch step (groups:
    the networks see the batch as [groups, worlds] with shared=True)."""
    kw = {}
    if groups:
        obs, action, old_log_prob, advantage, target = in_groups(
            (obs, action, old_log_prob, advantage, target), groups)
        kw = {"shared": True}
    mean, log_std = nets.policy_apply(params, obs, **kw)
    lp = distributions.log_prob(mean, log_std, action, obs.act_mask)
    ratio = jnp.exp(lp - old_log_prob)
    surrogate = jnp.minimum(ratio * advantage, jnp.clip(ratio, 0.8, 1.2) * advantage)
    value = nets.value_apply(params, obs, **kw)
    ent = distributions.entropy(log_std, obs.act_mask)
    return -jnp.mean(surrogate) + 0.5 * jnp.mean(jnp.square(value - target)) - 0.01 * jnp.mean(ent)


def _time(fn, args: tuple, iters: int, warmup: int) -> tuple[float, float]:
    """Returns (compile + first call seconds, mean seconds per call)."""
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    first = time.perf_counter() - t0
    for _ in range(warmup):
        jax.block_until_ready(fn(*args))
    t0 = time.perf_counter()
    for _ in range(iters):
        out = fn(*args)
    jax.block_until_ready(out)
    return first, (time.perf_counter() - t0) / iters


def bench_family(name: str, args: argparse.Namespace) -> dict[str, Any]:
    cfg = FAMILIES[name](dtype=args.dtype, max_nodes=args.n_max)
    if args.tiny:
        fields = {f.name for f in dataclasses.fields(cfg)}
        cfg = dataclasses.replace(cfg, **{k: v for k, v in TINY.items() if k in fields})
    nets = make_networks(cfg, f_obs=args.f_obs, f_ctx=args.f_ctx, num_tasks=NUM_TASKS)
    # unsafe_rbg: cheap to compile and to run; the RNG only makes inputs and initial params.
    key_obs, key_init, key_act = jax.random.split(jax.random.key(0, impl="unsafe_rbg"), 3)
    obs = jax.jit(make_batch, static_argnums=(1, 2, 3, 4, 5))(
        key_obs, args.batch, args.n_max, args.f_obs, args.f_ctx, args.groups
    )
    params = jax.jit(nets.init)(key_init, obs)
    counts = nets.param_counts(params)

    forward = jax.jit(lambda p, o: (nets.policy_apply(p, o), nets.value_apply(p, o)))
    fwd_first, fwd_s = _time(forward, (params, obs), args.iters, args.warmup)

    @jax.jit
    def rollout_like(mean, log_std, act_mask, key):
        k_act, k_adv, k_target = jax.random.split(key, 3)
        action = distributions.sample(k_act, mean, log_std)
        old_lp = distributions.log_prob(mean, log_std, action, act_mask) - 0.05
        b = mean.shape[0]
        return action, old_lp, jax.random.normal(k_adv, (b,)), jax.random.normal(k_target, (b,))

    (mean, log_std), _ = forward(params, obs)
    grad = jax.jit(jax.value_and_grad(lambda p, *a: ppo_like_loss(nets, p, *a)))
    grad_args = (params, obs, *rollout_like(mean, log_std, obs.act_mask, key_act))

    grad_first, grad_s = _time(grad, grad_args, args.iters, args.warmup)
    g = args.groups
    grad_shared = jax.jit(jax.value_and_grad(lambda p, *a: ppo_like_loss(nets, p, *a, groups=g)))
    grad_shared_first, grad_shared_s = _time(grad_shared, grad_args, args.iters, args.warmup)
    policy_shared = jax.jit(lambda p, o: nets.policy_apply(p, in_groups(o, g), shared=True))
    _, pol_shared_s = _time(policy_shared, (params, obs), args.iters, args.warmup)
    # A rollout step needs only the policy; with the morphology cache (built once per rollout)
    # it skips the hypernetwork and FiLM work.
    policy = jax.jit(nets.policy_apply)
    _, pol_s = _time(policy, (params, obs), args.iters, args.warmup)
    cache = jax.jit(nets.policy_cache)(params, obs)
    if jax.tree_util.tree_leaves(cache):
        _, pol_cached_s = _time(policy, (params, obs, cache), args.iters, args.warmup)
    else:  # MetaMorph: nothing to cache
        pol_cached_s = pol_s
    leaves = jax.tree_util.tree_leaves(jax.device_get(grad(*grad_args)))
    finite = all(bool(np.isfinite(x).all()) for x in leaves)
    cfg_dict = {k: v for k, v in dataclasses.asdict(cfg).items()}
    return {
        "family": name,
        "config": cfg_dict,
        "params_policy": counts["policy"],
        "params_value": counts["value"],
        "params_total": counts["total"],
        "param_counts": counts,
        "forward_ms": 1e3 * fwd_s,
        "forward_worlds_per_s": args.batch / fwd_s,
        "forward_nodes_per_s": args.batch * args.n_max / fwd_s,
        "forward_compile_s": fwd_first,
        "policy_ms": 1e3 * pol_s,
        "policy_cached_ms": 1e3 * pol_cached_s,
        "grad_ms": 1e3 * grad_s,
        "grad_worlds_per_s": args.batch / grad_s,
        "grad_compile_s": grad_first,
        "grad_finite": finite,
        "policy_shared_ms": 1e3 * pol_shared_s,
        "grad_shared_ms": 1e3 * grad_shared_s,
        "grad_shared_worlds_per_s": args.batch / grad_shared_s,
        "grad_shared_compile_s": grad_shared_first,
    }


def machine() -> dict[str, Any]:
    dev = jax.devices()[0]
    return {
        "backend": jax.default_backend(),
        "device_kind": dev.device_kind,
        "num_devices": jax.device_count(),
        "jax": jax.__version__,
        "python": platform.python_version(),
        "host": platform.node(),
    }


def to_markdown(result: dict[str, Any]) -> str:
    a, m = result["args"], result["machine"]
    lines = [
        "# Network throughput (benchmarks/bench_networks.py)",
        "",
        f"Command: `{result['command']}`",
        f"Machine: {m['backend']} / {m['device_kind']} x{m['num_devices']}, jax {m['jax']}, "
        f"python {m['python']}",
        f"Batch {a['batch']} worlds x {a['n_max']} nodes, F_OBS {a['f_obs']}, F_CTX {a['f_ctx']}, "
        f"dtype {a['dtype']}, {a['iters']} timed iters{' (tiny configs)' if a['tiny'] else ''}.",
        "Forward = policy + value; grad = value_and_grad of a PPO-like loss over the batch.",
        "",
        "Policy = policy_apply alone (a rollout step); cached = with policy_cache built beforehand;",
        f"shared = the batch as [{a['groups']} groups, worlds] with shared=True (what PPO runs).",
        "",
        "| family | params policy | params value | fwd ms | fwd worlds/s | policy ms "
        "| policy cached ms | policy shared ms | grad ms | grad worlds/s | grad shared ms "
        "| grad shared worlds/s | compile fwd s | compile grad s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["results"]:
        lines.append(
            f"| {r['family']} | {r['params_policy']:,} | {r['params_value']:,} "
            f"| {r['forward_ms']:.2f} | {r['forward_worlds_per_s']:,.0f} "
            f"| {r['policy_ms']:.2f} | {r['policy_cached_ms']:.2f} | {r['policy_shared_ms']:.2f} "
            f"| {r['grad_ms']:.2f} | {r['grad_worlds_per_s']:,.0f} "
            f"| {r['grad_shared_ms']:.2f} | {r['grad_shared_worlds_per_s']:,.0f} "
            f"| {r['forward_compile_s']:.1f} | {r['grad_compile_s']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    xla_env.configure()  # before jax starts its backends
    """Runs the benchmark; returns the result dict (also written to --out)."""
    args = parse_args(argv)
    results = []
    for name in args.families:
        r = bench_family(name, args)
        results.append(r)
        print(
            f"{name:15s} params {r['params_total']:>10,}  fwd {r['forward_ms']:9.2f} ms "
            f"({r['forward_worlds_per_s']:>12,.0f} worlds/s)  policy {r['policy_ms']:8.2f}"
            f" / cached {r['policy_cached_ms']:8.2f} / shared {r['policy_shared_ms']:8.2f} ms"
            f"  grad {r['grad_ms']:9.2f} / shared {r['grad_shared_ms']:9.2f} ms "
            f"({r['grad_worlds_per_s']:>12,.0f} / {r['grad_shared_worlds_per_s']:>12,.0f} worlds/s)  compile {r['forward_compile_s']:.1f}/"
            f"{r['grad_compile_s']:.1f} s",
            flush=True,
        )
    result = {
        "command": " ".join(["benchmarks/bench_networks.py", *(sys.argv[1:] if argv is None else argv)]),
        "machine": machine(),
        "args": {k: (list(v) if isinstance(v, tuple) else v) for k, v in vars(args).items()},
        "results": results,
    }
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "bench_networks.json"), "w") as f:
        json.dump(result, f, indent=2)
    md = to_markdown(result)
    with open(os.path.join(args.out, "bench_networks.md"), "w") as f:
        f.write(md)
    print()
    print(md)
    return result


if __name__ == "__main__":
    main()
