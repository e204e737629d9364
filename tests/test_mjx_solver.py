"""manimorph_jax.mjx_solver (MJX's elliptic-cone Newton Hessian without the dense nefc x nefc
matrix) against MJX's own `_update_gradient`, on a tiny elliptic-cone scene: a box (condim 3)
and a ball (condim 4) sliding on the floor, and a hinge arm against its joint limit."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx
from mujoco.mjx._src import solver as mjx_solver_src

from manimorph_jax import mjx_solver, scenes  # noqa: F401  (scenes installs mjx_solver)

XML = """
<mujoco>
  <option timestep="0.002" cone="elliptic" impratio="20" iterations="{it}" ls_iterations="{it}"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1" friction="1 0.005 0.0001"/>
    <body name="link" pos="0 0.5 0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-10 10" limited="true" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
    </body>
    <body name="box" pos="0 0 0.049">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05" mass="0.5" condim="3"/>
    </body>
    <body name="ball" pos="0.5 0 0.039">
      <freejoint/>
      <geom type="sphere" size="0.04" mass="0.3" condim="4"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" gear="1"/></actuator>
</mujoco>
"""


def _worlds(iterations: int):
    m = mujoco.MjModel.from_xml_string(XML.format(it=iterations))
    mx = mjx.put_model(m)
    # Box and ball slide along x at 0.3-1.0 m/s, the ball spins about z; the arm swings.
    speed = jnp.array([0.3, 0.6, 1.0])

    def make(v):
        qvel = jnp.zeros(m.nv).at[0].set(-20.0 * v).at[1].set(v).at[7].set(-v).at[12].set(5 * v)
        return mjx.make_data(mx).replace(qvel=qvel, ctrl=jnp.ones(m.nu))

    return m, mx, jax.vmap(make)(speed)


def _no_cone_blocks(m, d, ctx):  # a wrong Hessian: the check below must tell it apart
    return mjx_solver.update_gradient(m, d, ctx.replace(h=jnp.zeros_like(ctx.h)))


def test_scenes_installs_it():
    assert mjx_solver.installed()
    with mjx_solver.stock_solver():
        assert not mjx_solver.installed()
        assert mjx_solver_src._update_gradient is mjx_solver._STOCK
    assert mjx_solver.installed()


def test_hessian_matches_mjx():
    """Mgrad (H^-1 grad) from the same solver context: equal to MJX's to float rounding, with
    sliding contacts in the cone's middle zone (non-zero cone Hessians) of both condims."""
    m, mx, d = _worlds(8)

    @jax.jit
    @jax.vmap
    def grads(d):
        d = mjx.forward(mx, d)
        ctx = mjx_solver_src.Context.create(mx, d.replace(qacc=d.qacc_smooth))
        return (ctx.h, mjx_solver._STOCK(mx, d, ctx).Mgrad, mjx_solver.update_gradient(mx, d, ctx).Mgrad,
                _no_cone_blocks(mx, d, ctx).Mgrad, d._impl.contact.dim)

    h, stock, ours, wrong, dim = (np.asarray(x) for x in grads(d))
    cone = dim[0] > 1
    active = np.abs(h).reshape(*h.shape[:2], -1).max(-1) > 0  # [worlds, cones]
    assert {3, 4} <= set(dim[0][cone][active.any(0)].tolist()), "no middle-zone contact: weak test"
    scale = np.abs(stock).max()
    np.testing.assert_allclose(ours, stock, rtol=1e-5, atol=1e-5 * scale)
    assert np.abs(wrong - stock).max() > 1e-2 * scale  # the cone blocks matter here


@pytest.mark.parametrize("iterations,steps", [(1, 1), (8, 20)])
def test_step_matches_mjx(iterations, steps):
    """Whole steps. With one Newton iteration (where the Hessian sets the step) only the first
    step is compared: unconverged, rounding differences grow about 10x per step (measured:
    qpos 2e-14, 4e-9, 9e-9, 1e-7, 2e-6 ...). With eight iterations, 20 steps stay within 1e-4
    (measured 5e-6 to 2.5e-5)."""
    m, mx, d = _worlds(iterations)
    with mjx_solver.stock_solver():
        ref = jax.jit(jax.vmap(lambda d: mjx.step(mx, d))).lower(d).compile()
    ours = jax.jit(jax.vmap(lambda d: mjx.step(mx, d))).lower(d).compile()
    a, b = d, d
    for _ in range(steps):
        a, b = ref(a), ours(b)
    assert np.isfinite(np.asarray(b.qpos)).all()
    if steps == 1:  # measured: 3e-7 of |qacc| up to 1600
        np.testing.assert_allclose(b.qacc, a.qacc, atol=1e-6 * np.abs(np.asarray(a.qacc)).max())
    # measured over the 20 steps: qvel within 3e-3 (2.7e-4 relative; |qvel| up to 20), qpos
    # 5e-6 to 2.5e-5 (the spinning ball's quaternion; it depends on XLA's CPU flags)
    np.testing.assert_allclose(b.qvel, a.qvel, rtol=1e-3, atol=1e-4 * np.abs(np.asarray(a.qvel)).max())
    np.testing.assert_allclose(b.qpos, a.qpos, atol=1e-4 if steps > 1 else 1e-6)
    assert not np.allclose(np.asarray(a.qpos), np.asarray(d.qpos))  # the worlds moved
