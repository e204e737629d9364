"""controllers.staged_step (mjx.step's stages behind optimization barriers) against mjx.step,
on a tiny scene with a hinge arm and a free box resting on the floor (contacts active)."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from manimorph_jax import config, controllers

XML = """
<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="link" pos="0 0 0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
    </body>
    <body name="box" pos="0.2 0 0.05">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05" mass="0.5"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" gear="1"/></actuator>
</mujoco>
"""


@pytest.fixture(scope="module")
def worlds():
    m = mujoco.MjModel.from_xml_string(XML)
    mx = mjx.put_model(m)
    qv = 0.3 * jax.random.normal(jax.random.PRNGKey(0), (3, m.nv))
    d = jax.vmap(lambda v: mjx.make_data(mx).replace(qvel=v, ctrl=jnp.ones(m.nu)))(qv)
    return mx, d


def _run(step, mx, d, n=10):
    f = jax.jit(jax.vmap(lambda x: step(mx, x)))
    for _ in range(n):
        d = f(d)
    return jax.block_until_ready(d)


def test_staged_step_equals_mjx_step(worlds):
    mx, d = worlds
    ref = _run(mjx.step, mx, d)
    assert int((np.asarray(ref._impl.contact.dist) < 0).sum()) > 0, "no active contact: weak test"
    same = _run(lambda m, x: controllers.staged_step(m, x, barriers=False), mx, d)
    staged = _run(controllers.staged_step, mx, d)
    for name in ("qpos", "qvel", "qacc"):
        np.testing.assert_array_equal(getattr(same, name), getattr(ref, name), err_msg=name)
        np.testing.assert_allclose(getattr(staged, name), getattr(ref, name), rtol=1e-5,
                                   atol=1e-6, err_msg=name)
    assert not np.array_equal(np.asarray(ref.qpos), np.asarray(d.qpos))  # the worlds moved


def test_staged_step_rejects_other_integrators():
    m = mujoco.MjModel.from_xml_string(XML.replace('timestep="0.002"',
                                                   'timestep="0.002" integrator="RK4"'))
    mx = mjx.put_model(m)
    with pytest.raises(ValueError, match="Euler"):
        controllers.staged_step(mx, mjx.make_data(mx))


def test_stage_barriers_override():
    cfg = config.apply_overrides(config.get_experiment("sawyer_lift_osc"),
                                 ["--env.stage-barriers", "true"])
    assert cfg.env.stage_barriers is True
    assert config.get_experiment("sawyer_lift_osc").env.stage_barriers is False
    with pytest.raises(config.ConfigError):
        config.apply_overrides(config.get_experiment("sawyer_lift_osc"),
                               ["--env.stage-barriers", "maybe"])
