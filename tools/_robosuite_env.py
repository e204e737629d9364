"""One place that builds robosuite envs for the robosuite-venv tools (the oracles).

Runs in .venv-robosuite only. The tools are run as scripts (`python tools/<tool>.py`, so tools/
is sys.path[0]) or loaded by path (examples/robosuite_adapter.py loads oracle_controllers.py);
each tool puts its own directory on sys.path before `import _robosuite_env`.
"""

from __future__ import annotations

from typing import Any

HORIZON = 500
"""Episode length of the paper's setup (robosuite's own default is 1000)."""

CONTROL_FREQ = 20
"""Policy rate in Hz (robosuite's default; 25 physics substeps of 2 ms)."""


def make_env(task: str, robot: str, *, controller_configs: dict | None = None,
             seed: int | None = None, **overrides: Any):
    """robosuite.make with the arguments every tool shares; `overrides` add or replace any.

    Shared: no renderer, no offscreen renderer, no camera observations (the tools read the sim
    directly); `ignore_done=True` (episode ends are the caller's business); shaped reward at
    scale 1.0 (what the MJX tasks port; 1.0 is robosuite's default); horizon HORIZON at
    CONTROL_FREQ Hz.

    Args:
      task: robosuite env name, e.g. "Lift", "Door", "Wipe".
      robot: robosuite robot name, e.g. "Sawyer".
      controller_configs: composite controller config; None loads the robot's default
        (OSC_POSE arm + its gripper, robosuite.load_composite_controller_config).
      seed: robosuite's env seed (placement samplers); None leaves it unseeded.
      **overrides: further robosuite.make keyword arguments (e.g. hard_reset=False), or
        replacements for the shared ones (e.g. horizon=1000).

    Returns:
      The robosuite env, not yet reset.
    """
    import robosuite

    if controller_configs is None:
        controller_configs = robosuite.load_composite_controller_config(controller=None, robot=robot)
    kwargs = dict(
        robots=robot,
        controller_configs=controller_configs,
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        ignore_done=True,
        reward_shaping=True,
        reward_scale=1.0,
        horizon=HORIZON,
        control_freq=CONTROL_FREQ,
        seed=seed,
    )
    kwargs.update(overrides)
    return robosuite.make(task, **kwargs)
