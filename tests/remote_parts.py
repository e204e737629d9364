"""Builders that worker processes import by path (compile_procs): the toy MJX multi-env of
test_env with test_ppo's TinyNets, rebuilt from JSON arguments alone."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

B_GROUP = 3
CFG = dict(num_envs=2 * B_GROUP, unroll_length=3, num_minibatches=2, num_epochs=2,
           num_timesteps=10**6)


def small_arm_xml() -> str:
    """test_env's toy arm cut to its first 3 joints (the hand moved onto link 3)."""
    import xml.etree.ElementTree as ET

    from test_env import ARM_XML

    root = ET.fromstring(ARM_XML)
    l3 = root.find(".//body[@name='robot0_l3']")
    hand = root.find(".//body[@name='robot0_right_hand']")
    l3.remove(l3.find("body[@name='robot0_l4']"))
    hand.set("pos", "0 0 0.15")
    l3.append(hand)
    act = root.find("actuator")
    for m in act.findall("motor"):
        if m.get("name") not in ("robot0_m1", "robot0_m2", "robot0_m3"):
            act.remove(m)
    return ET.tostring(root, encoding="unicode")


def small_scene():
    """The 3-joint toy arm (a smaller compile than test_env's 7 joints)."""
    import mujoco
    from mujoco import mjx
    from test_env import ToyScene

    from manimorph_jax import controllers as ctl

    m = mujoco.MjModel.from_xml_string(small_arm_xml())
    spec = ctl.ArmSpec.from_mj_model(m, "toy3", gripper_type="RethinkGripper",
                                     init_qpos=(0.0, 0.5, 1.0))
    return ToyScene(m, mjx.put_model(m), spec)


def toy_env(only_group: int | None = None, metric_names=None, sizes=None, batch: int = B_GROUP):
    """Two toy groups on a 3-joint arm (joint-velocity reaching; joint-velocity reaching with
    termination), `batch` worlds each, as train.MjxEnv; `only_group`: that group alone with the
    whole env's metric names.

    Both groups are joint-velocity controlled: under OSC, a 3-joint arm's 6x6 task-space matrix
    is singular, and its worlds went NaN on every step, reset by the NaN guard (`env/nan_reset`
    1; session 24). tests/test_ppo.py checks that no world of this env is reset so."""
    from test_env import N_SUB, ReachTask

    from manimorph_jax import env as env_lib
    from manimorph_jax import multi_env as menv
    from manimorph_jax.train import MjxEnv

    scene = small_scene()
    groups = [
        menv.Group(env_lib.Env(scene, ReachTask(scene, task_id=0),
                               env_lib.EnvConfig(control="jnt", n_substeps=N_SUB, horizon=5)), batch),
        menv.Group(env_lib.Env(scene, ReachTask(scene, terminate_at=3, task_id=2),
                               env_lib.EnvConfig(control="jnt", n_substeps=N_SUB, horizon=6)), batch),
    ]
    if only_group is not None:
        groups = groups[only_group:only_group + 1]
    me = menv.MultiEnv(groups, metric_names)
    return MjxEnv(me, _sizes=tuple(sizes) if sizes else None)


def ppo_config():
    from manimorph_jax.config import PPOConfig

    return PPOConfig(**CFG)


def toy_parts(part: int, metric_names: list[str], sizes: list[int]) -> dict:
    """compile_procs builder: ppo.part_programs of toy group `part`."""
    from test_ppo import TinyNets

    from manimorph_jax import ppo

    env = toy_env(part, tuple(metric_names), sizes)
    return ppo.part_programs(env, TinyNets(), ppo_config(), part, part * B_GROUP)


def toy_eval_parts(experiment: dict, part: int, metric_names: list[str], sizes: list[int],
                   per_group: int) -> dict:
    """compile_procs builder in train.compile_remote_evaluate's job format (the experiment is
    not used): ppo.part_eval_programs of toy group `part` with `per_group` worlds."""
    from test_ppo import TinyNets

    from manimorph_jax import ppo

    env = toy_env(part, tuple(metric_names), sizes, batch=per_group)
    return ppo.part_eval_programs(env, TinyNets(), ppo_config(), part, 2, EVAL_LENGTH)


def square(n: int, batch: int) -> dict:
    """compile_procs builder: x -> x * x + n over [batch] (n is baked into the program)."""
    import jax
    import jax.numpy as jnp

    return {("square", n): (jax.jit(lambda x: {"y": x * x + n}),
                            (jax.ShapeDtypeStruct((batch,), jnp.float32),))}


def broken() -> dict:
    raise ValueError("this builder always fails")


EPISODE_LENGTH = 4
EVAL_LENGTH = 7  # the toy JNT group terminates at step 3 and its horizon is 6: both end inside
REACHER_GROUPS = (("Sawyer", "lift", "osc", 4), ("Jaco", "door", "jnt", 4))


def reacher_eval_parts(part: int) -> dict:
    """compile_procs builder: group `part`'s evaluation program (evaluate.RolloutFn's) of a
    two-group planar reacher with TinyNets."""
    from test_ppo import TinyNets

    from manimorph_jax import evaluate
    from manimorph_jax.reacher import Reacher

    env = Reacher(groups=REACHER_GROUPS[part:part + 1], episode_length=EPISODE_LENGTH)
    return evaluate.part_episode_programs(env, TinyNets(), ppo_config(), EPISODE_LENGTH, part)
