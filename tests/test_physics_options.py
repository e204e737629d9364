"""Physics options against plain mjx.step, on a tiny scene with a hinge arm and a free box
resting on the floor (4 active contacts): controllers.staged_step (mjx.step's stages behind
optimization barriers, EnvConfig.stage_barriers) and MJX's contact cap
(scenes.with_contact_cap, EnvConfig.max_contact_points)."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from manimorph_jax import config, controllers, scenes

XML = """
<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="link" pos="0 0 0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1"/>
    </body>
    <body name="box" pos="0.2 0 0.049">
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
    # The arm swings (a different speed per world); the box sits 1 mm into the floor.
    qv = jnp.zeros((3, m.nv)).at[:, 0].set(jax.random.normal(jax.random.PRNGKey(0), (3,)))
    d = jax.vmap(lambda v: mjx.make_data(mx).replace(qvel=v, ctrl=jnp.ones(m.nu)))(qv)
    return mx, d


@pytest.fixture(scope="module")
def reference(worlds):
    mx, d = worlds
    return _run(mjx.step, mx, d)


_JITTED = {}


def _run(step, mx, d, n=10):
    """n vmapped steps; one jitted function per step function (the model is an argument, so
    models of one structure share a compile)."""
    f = _JITTED.setdefault(step, jax.jit(jax.vmap(step, in_axes=(None, 0))))
    for _ in range(n):
        d = f(mx, d)
    return jax.block_until_ready(d)


def _staged_plain(m, d):
    return controllers.staged_step(m, d, barriers=False)


def test_staged_step_equals_mjx_step(worlds, reference):
    mx, d = worlds
    ref = reference
    assert int((np.asarray(ref._impl.contact.dist) < 0).sum()) > 0, "no active contact: weak test"
    same = _run(_staged_plain, mx, d)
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


def test_contact_cap_keeps_the_deepest_contacts(worlds):
    """Cap 4: the 4 box-floor contacts are the deepest of the 8 slots, so a step's
    accelerations are the plain step's (to rounding: the solver sees the rows in another
    order). A dropped box contact would leave the box's weight unbalanced (~g)."""
    from mujoco.mjx._src import collision_driver

    mx, d = worlds
    m = mujoco.MjModel.from_xml_string(XML)
    capped = scenes.contact_capped_model(XML, 4)
    assert len(collision_driver.make_condim(m)) == 8
    assert len(collision_driver.make_condim(capped)) == 4
    mc = mjx.put_model(capped)
    dc = jax.vmap(lambda v: mjx.make_data(mc).replace(qvel=v, ctrl=jnp.ones(m.nu)))(d.qvel)
    ref, out = _run(mjx.step, mx, d, n=1), _run(mjx.step, mc, dc, n=1)
    assert out._impl.contact.dist.shape[-1] == 4
    assert ((np.asarray(out._impl.contact.dist) < 0).sum(-1) == 4).all()
    np.testing.assert_allclose(out.qacc, ref.qacc, atol=1e-3)  # |qacc| up to ~50
    np.testing.assert_allclose(out.qpos, ref.qpos, atol=1e-6)
    with pytest.raises(scenes.SceneError, match=">= 1"):
        scenes.with_contact_cap(scenes.load_scene("IIWA", "lift"), 0)
    assert scenes.with_contact_cap(scenes.load_scene("IIWA", "lift"), None) is scenes.load_scene(
        "IIWA", "lift")


def test_stage_barriers_override():
    cfg = config.apply_overrides(config.get_experiment("sawyer_lift_osc"),
                                 ["--env.stage-barriers", "true", "--env.max-contact-points", "24"])
    assert cfg.env.stage_barriers is True and cfg.env.max_contact_points == 24
    assert config.get_experiment("sawyer_lift_osc").env.stage_barriers is False
    with pytest.raises(config.ConfigError):
        config.apply_overrides(config.get_experiment("sawyer_lift_osc"),
                               ["--env.stage-barriers", "maybe"])
    with pytest.raises(config.ConfigError, match="max_contact_points"):
        config.apply_overrides(config.get_experiment("sawyer_lift_osc"),
                               ["--env.max-contact-points", "0"])


def test_contact_cap_full_metric_and_the_envs_default_cap(worlds):
    """Env.contact_cap_full: True only where the cap cut slots and every kept slot touches."""
    import types

    from mujoco.mjx._src import collision_driver

    from manimorph_jax import env as env_lib
    from manimorph_jax.tasks import make_task

    mx, d = worlds
    mc = mjx.put_model(scenes.contact_capped_model(XML, 4))
    dc = jax.vmap(lambda v: mjx.make_data(mc).replace(qvel=v))(d.qvel)
    full = jax.vmap(env_lib.Env.contact_cap_full, in_axes=(None, 0))
    on, off = types.SimpleNamespace(capped=True), types.SimpleNamespace(capped=False)
    assert full(on, _run(mjx.step, mc, dc, n=1)).tolist() == [True] * 3  # 4 box contacts, 4 slots
    assert full(on, _run(mjx.step, mx, d, n=1)).tolist() == [False] * 3  # 4 of 8 slots touch
    assert full(off, _run(mjx.step, mc, dc, n=1)).tolist() == [False] * 3
    # The envs' default: a real scene with more slots than the cap is capped, a tiny one is not.
    lift = scenes.load_scene("Sawyer", "lift")
    assert scenes.contact_slots(lift.mj_model) == {3: 44}
    e = env_lib.Env(lift, make_task("lift", lift))
    assert e.capped and len(collision_driver.make_condim(e.mjx_model)) == env_lib.CONTACT_CAP
    tiny = types.SimpleNamespace(mj_model=mujoco.MjModel.from_xml_string(XML), mjx_model=mx)
    assert scenes.with_contact_cap(tiny, env_lib.CONTACT_CAP) is tiny
    with pytest.raises(scenes.SceneError, match="exported scene file"):
        scenes.with_contact_cap(tiny, 4)


def _newton_iterations(models, d, steps: int) -> list[list[int]]:
    """Per model (one structure; the model is the program's argument, so one compile): the
    Newton iterations of each of `steps` mjx.steps of one world, counted at run time (a host
    callback in each call of MJX's line search, one per Newton iteration); unbatched, so the
    loop runs only what this world needs."""
    from mujoco.mjx._src import solver as mjx_solver_mod

    calls = []
    orig = mjx_solver_mod._linesearch

    def counted(m, dd, ctx):
        jax.debug.callback(lambda: calls.append(1))
        return orig(m, dd, ctx)

    mjx_solver_mod._linesearch = counted
    try:
        step = jax.jit(mjx.step).lower(models[0], d).compile()  # traced with the counter, here
    finally:
        mjx_solver_mod._linesearch = orig
    out = []
    for mx in models:
        counts, dd = [], d
        for _ in range(steps):
            before = len(calls)
            dd = jax.block_until_ready(step(mx, dd))
            jax.effects_barrier()
            counts.append(len(calls) - before)
        out.append(counts)
    return out


def test_float32_tolerance_ends_the_newton_loop_sooner_with_the_same_physics(worlds, reference):
    """env.SOLVER_TOLERANCE (1e-6) against the scene's 1e-8: the same 10 steps to float32
    rounding, and fewer Newton iterations (at 1e-8 float32 keeps a second iteration that finds
    no lower cost)."""
    from manimorph_jax import env as env_lib

    mx, d = worlds
    assert float(mx.opt.tolerance) == pytest.approx(1e-8)  # MuJoCo's default, as the scenes
    mx6 = env_lib.with_solver_caps(mx, None, None, env_lib.SOLVER_TOLERANCE)
    assert float(mx6.opt.tolerance) == pytest.approx(env_lib.SOLVER_TOLERANCE)
    out = _run(mjx.step, mx6, d)
    for a, b in ((out.qpos, reference.qpos), (out.qvel, reference.qvel)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-5)
    one = jax.tree_util.tree_map(lambda x: x[0], d)
    same_type = mx6.replace(opt=mx6.opt.replace(tolerance=jnp.asarray(
        env_lib.SOLVER_TOLERANCE, mx.opt.tolerance.dtype)))  # the compiled program's argument type
    n8, n6 = _newton_iterations([mx, same_type], one, 6)
    assert min(n8) >= 2, n8
    assert sum(n6) < sum(n8), (n6, n8)


def test_while_loop_line_search_is_the_same_arithmetic(worlds, reference):
    """EnvConfig.ls_loop "while" (mjx_solver.linesearch_loop): the line search traced as a
    while_loop gives the scan's states after 10 vmapped steps, and it is really traced so
    (more while loops in the program, the scan's conditional gone)."""
    from manimorph_jax import env as env_lib
    from manimorph_jax import mjx_solver

    mx, d = worlds
    step = controllers.step_fn(False, ls_loop="while")
    out = _run(step, mx, d)
    for a, b in ((out.qpos, reference.qpos), (out.qvel, reference.qvel)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-6)
    one = jax.tree_util.tree_map(lambda x: x[0], d)
    plain, looped = (str(jax.make_jaxpr(f)(mx, one)) for f in (mjx.step, step))
    assert looped.count("while[") > plain.count("while["), (plain.count("while["), looped.count("while["))
    assert plain.count("scan[") > looped.count("scan[")
    with pytest.raises(ValueError, match="unknown line-search loop 'for'; valid: scan, while"):
        with mjx_solver.linesearch_loop("for"):
            pass
    with pytest.raises(ValueError, match="unknown ls_loop 'for'; valid: scan, while"):
        env_lib.EnvConfig(ls_loop="for")
    with pytest.raises(ValueError, match="go with the plain step only"):
        controllers.step_fn(True, ls_loop="while")
    with pytest.raises(ValueError, match="ls_loop 'while' and stage_barriers: choose one"):
        env_lib.EnvConfig(ls_loop="while", stage_barriers=True)
    cfg = config.apply_overrides(config.get_experiment("multi_osc"), ["--env.ls-loop", "while"])
    assert cfg.env.ls_loop == "while"
    with pytest.raises(config.ConfigError, match="unknown env.ls_loop 'for'; valid choices: scan, while"):
        config.apply_overrides(config.get_experiment("multi_osc"), ["--env.ls-loop", "for"])


def test_fixed_newton_loop_gives_the_while_loops_states(worlds, reference):
    """EnvConfig.newton_loop "fixed" (mjx_solver.newton_loop): MJX's Newton while_loop traced as
    the cap's iterations of a static-length loop, converged worlds left as they are, gives the
    while_loop's states after 10 vmapped steps, and the step then holds no while_loop (its loops
    all have a static length: nothing for a GPU to read back to the host per iteration)."""
    from manimorph_jax import env as env_lib
    from manimorph_jax import mjx_solver

    mx, d = worlds
    capped = env_lib.with_solver_caps(mx, 8, 8, env_lib.SOLVER_TOLERANCE)
    want = _run(mjx.step, capped, d)
    step = controllers.step_fn(False, newton_loop="fixed")
    out = _run(step, capped, d)
    for a, b in ((out.qpos, want.qpos), (out.qvel, want.qvel), (out.qacc, want.qacc)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-6)
    one = jax.tree_util.tree_map(lambda x: x[0], d)
    plain, fixed = (str(jax.make_jaxpr(f)(capped, one)) for f in (mjx.step, step))
    assert "while[" in plain and "while[" not in fixed, (plain.count("while["), fixed.count("while["))
    # Both loop choices at once, and the Newton loop back as it was after the block.
    both = controllers.step_fn(False, ls_loop="while", newton_loop="fixed")
    assert str(jax.make_jaxpr(both)(capped, one)).count("while[") == plain.count("while[")
    assert mjx_solver._mjx_solver.jax is jax
    with pytest.raises(ValueError, match="unknown Newton loop 'for'; valid: while, fixed"):
        with mjx_solver.newton_loop("for", 8):
            pass
    with pytest.raises(ValueError, match="unknown newton_loop 'for'; valid: while, fixed"):
        env_lib.EnvConfig(newton_loop="for")
    with pytest.raises(ValueError, match="go with the plain step only"):
        controllers.step_fn(False, stock_solver=True, newton_loop="fixed")
    with pytest.raises(ValueError, match="newton_loop 'fixed' and stage_barriers: choose one"):
        env_lib.EnvConfig(newton_loop="fixed", stage_barriers=True)
    cfg = config.apply_overrides(config.get_experiment("multi_osc"), ["--env.newton-loop", "fixed"])
    assert cfg.env.newton_loop == "fixed"
    with pytest.raises(config.ConfigError, match="unknown env.newton_loop 'for'; valid choices: while, fixed"):
        config.apply_overrides(config.get_experiment("multi_osc"), ["--env.newton-loop", "for"])
