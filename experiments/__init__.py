"""The registry of named experiments: one table, `EXPERIMENTS[name] -> ExperimentConfig`.

`python -m manimorph_jax.train --exp NAME` (or `make train EXP=NAME`) looks names up here
through `manimorph_jax.config.get_experiment`. Rows:
  smoke                         CPU/CI sized: one reacher world group, tiny ManiMorph, ~1 min
  multi_osc, multi_jnt          ManiMorph, 4 robots x Lift/Door/Wipe (the paper's Table I)
  <robot>_<task>_<control>      single robot, single task (24 rows, e.g. sawyer_lift_osc)
  allnodes_*, metamorph_*, modumorph_*, latefusion_*   baselines / ablations on the multi setting
"""

from __future__ import annotations

import dataclasses

from manimorph_jax import layout
from manimorph_jax.config import EnvConfig, ExperimentConfig, GroupConfig, PPOConfig, RunConfig
from manimorph_jax.networks import ManiMorphConfig, MetaMorphConfig, ModuMorphConfig

MULTI_PPO = PPOConfig(
    num_envs=3072,  # 256 worlds per group x 12 groups.
    num_timesteps=100_000_000,
    unroll_length=32,
    num_minibatches=8,
    num_epochs=4,
    learning_rate=3e-4,
    lr_schedule="linear",
    max_grad_norm=0.5,
    gamma=0.99,
    gae_lambda=0.95,
    clip_eps=0.2,
)
SINGLE_PPO = dataclasses.replace(MULTI_PPO, num_envs=2048, num_timesteps=20_000_000)
# 20 deterministic eval episodes per group at the end of multi runs (12 groups), 32 for singles.
MULTI_RUN = RunConfig(checkpoint_every=50, keep_checkpoints=3, eval_episodes=240, log_every=5)
SINGLE_RUN = dataclasses.replace(MULTI_RUN, eval_episodes=32)


def _groups(control: str, robots=layout.ROBOTS, tasks=layout.TASKS) -> tuple[GroupConfig, ...]:
    return tuple(GroupConfig(robot=r, task=t, control=c) for r in robots for t in tasks for c in (control,))


def _multi(name: str, control: str, net) -> ExperimentConfig:
    return ExperimentConfig(
        name=name,
        env=EnvConfig(kind="mjx", groups=_groups(control), episode_length=500),
        ppo=MULTI_PPO,
        net=net,
        run=MULTI_RUN,
    )


SMOKE = ExperimentConfig(
    name="smoke",
    env=EnvConfig(
        kind="reacher",
        groups=(GroupConfig(robot="Sawyer", task="lift", control="osc"),),
        episode_length=50,
    ),
    ppo=PPOConfig(
        num_envs=64,
        num_timesteps=64 * 16 * 30,  # 30 iterations
        unroll_length=16,
        num_minibatches=2,
        num_epochs=2,
        learning_rate=3e-3,
        lr_schedule="constant",
        entropy_coef=0.0,
        gamma=0.95,
    ),
    net=ManiMorphConfig(
        d_model=32, num_layers=1, num_heads=2, ff_dim=64, context_dim=32, task_embed_dim=16,
        film_hidden=(32,), init_log_std=-0.5,
    ),
    run=RunConfig(checkpoint_every=10, keep_checkpoints=2, eval_episodes=64, log_every=5),
)

# name -> config. Multi-robot rows first, then baselines/ablations, then the 24 single rows.
_ROWS: list[ExperimentConfig] = [SMOKE]
for _c in layout.CONTROLS:
    _ROWS += [
        _multi(f"multi_{_c}", _c, ManiMorphConfig()),
        _multi(f"allnodes_{_c}", _c, ManiMorphConfig(variant="all_nodes")),
        _multi(f"metamorph_{_c}", _c, MetaMorphConfig()),
        _multi(f"modumorph_{_c}", _c, ModuMorphConfig()),
        _multi(f"latefusion_{_c}", _c, ManiMorphConfig(late_fusion=True)),
    ]
for _r in layout.ROBOTS:
    for _t in layout.TASKS:
        for _c in layout.CONTROLS:
            _ROWS.append(
                ExperimentConfig(
                    name=f"{_r.lower()}_{_t}_{_c}",
                    env=EnvConfig(kind="mjx", groups=_groups(_c, (_r,), (_t,)), episode_length=500),
                    ppo=SINGLE_PPO,
                    net=ManiMorphConfig(),
                    run=SINGLE_RUN,
                )
            )

EXPERIMENTS: dict[str, ExperimentConfig] = {row.name: row for row in _ROWS}
