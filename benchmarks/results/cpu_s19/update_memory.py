"""Session 19's CPU record: XLA's buffer sizes for one minibatch gradient of multi_osc's networks
(ManiMorph, [12 groups, m] shared-morphology minibatches, as the update at 8196 worlds runs it),
in one pass and split into microbatches (ppo.microbatch_grads). Compiled for the CPU from
abstract shapes (nothing is allocated); the GPU's compiler fuses and rematerialises differently,
so the bytes are an estimate of the GPU's, which reported 63.3 GB for the one-pass update.

    .venv/bin/python benchmarks/results/cpu_s19/update_memory.py
"""
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from manimorph_jax import config, graph, layout, ppo  # noqa: E402
from manimorph_jax.networks import make_networks  # noqa: E402

cfg = config.get_experiment("multi_osc")
nets = make_networks(cfg.net, f_obs=graph.F_OBS, f_ctx=graph.F_CTX, num_tasks=len(layout.TASKS))
G = len(cfg.env.groups)


def batch(m):
    s = lambda *shape, dt=jnp.float32: jax.ShapeDtypeStruct((G, m) + shape, dt)
    obs = layout.Obs(tokens=s(layout.N_MAX, graph.F_OBS), context=s(layout.N_MAX, graph.F_CTX),
                     node_mask=s(layout.N_MAX, dt=jnp.bool_), act_mask=s(layout.N_MAX, layout.A_SLOT, dt=jnp.bool_),
                     task_id=s(dt=jnp.int32), robot_id=s(dt=jnp.int32))
    return ppo.Batch(obs=obs, action=s(layout.N_MAX, layout.A_SLOT), log_prob=s(), advantage=s(),
                     target=s(), value=s())


def one_obs():
    z = lambda *shape, dt=jnp.float32: jnp.zeros((1, 1) + shape, dt)
    return layout.Obs(tokens=z(layout.N_MAX, graph.F_OBS), context=z(layout.N_MAX, graph.F_CTX),
                      node_mask=jnp.ones((1, 1, layout.N_MAX), bool),
                      act_mask=jnp.ones((1, 1, layout.N_MAX, layout.A_SLOT), bool),
                      task_id=jnp.zeros((1, 1), jnp.int32), robot_id=jnp.zeros((1, 1), jnp.int32))


params = jax.eval_shape(lambda: nets.init(jax.random.PRNGKey(0), one_obs()))
normalizer = ppo.init_normalizer(graph.F_OBS)
print(f"multi_osc networks: {sum(x.size for x in jax.tree.leaves(params)) / 1e6:.2f} M parameters; "
      f"{jax.devices()[0].platform}, jax {jax.__version__}")
print("| worlds | samples/minibatch | microbatches | temp GB | per sample | compile s |")
print("|---|---|---|---|---|---|")
for worlds in (3072, 8196):
    m = worlds * cfg.ppo.unroll_length // cfg.ppo.num_minibatches // G
    for k in sorted({1, ppo.microbatch_count(m, G, cfg.ppo.max_microbatch)}):
        fn = jax.jit(lambda p, b, k=k: ppo.microbatch_grads(p, nets, normalizer, b, cfg.ppo, G, k)
                     if k > 1 else jax.grad(ppo.ppo_loss, has_aux=True)(p, nets, normalizer, b, cfg.ppo, True))
        t = time.time()
        mem = fn.lower(params, batch(m)).compile().memory_analysis()
        gb = mem.temp_size_in_bytes / 1e9
        print(f"| {worlds} | {G * m} | {k} | {gb:.1f} | {gb * 1e3 / (G * m / k):.2f} MB | {time.time() - t:.1f} |",
              flush=True)
