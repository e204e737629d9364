"""xla_env.configure: the CPU flags it adds, and the CPU deadlock its scheduler flag prevents."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from manimorph_jax import xla_env

REPO = Path(__file__).resolve().parents[1]

# 5 steps of vmapped mjx.step, 256 worlds of Sawyer_Lift with the envs' contact cap: on the
# 2-core VM (jaxlib 0.10.2) 20 such steps stopped for good at 0 % CPU under XLA:CPU's
# concurrency-optimised scheduler (xla_env.CPU_SCHEDULER_FLAG off: killed at 200 s) and ran in
# under 2 s with the flag. Session 22, same VM: without the flag it also hangs with the suite's
# unoptimised codegen and at 5 steps (killed at 240 s and 150 s, 37-41 s of CPU), and with the
# flag the process takes 45 s at -O0 and 5 steps against 66 s at XLA's defaults and 20.
_HANG_CHECK = """
from manimorph_jax import xla_env
xla_env.configure()
import jax, jax.numpy as jnp
from mujoco import mjx
from manimorph_jax import env, scenes
sc = scenes.with_contact_cap(scenes.load_scene("Sawyer", "lift"), env.CONTACT_CAP)
mx = env.with_solver_caps(mjx.put_model(sc.mj_model), *env.SOLVER_CAPS)
d0 = mjx.make_data(mx).replace(qpos=jnp.asarray(sc.mj_model.key_qpos[0]))
k1, k2 = jax.random.split(jax.random.PRNGKey(0))
db = jax.vmap(lambda v: d0.replace(qvel=v))(0.05 * jax.random.normal(k1, (256, mx.nv)))
lo, hi = mx.actuator_ctrlrange[:, 0], mx.actuator_ctrlrange[:, 1]
db = db.replace(ctrl=jax.random.uniform(k2, (256, mx.nu), minval=lo, maxval=hi))
step = jax.vmap(mjx.step, (None, 0))
out = jax.jit(lambda d: jax.lax.fori_loop(0, 5, lambda _, x: step(mx, x), d))(db)
print("finite", bool(jnp.isfinite(out.qpos).all()))
"""


def test_configure_adds_the_cpu_flags_on_jaxlib_0_10(monkeypatch):
    monkeypatch.setattr(xla_env, "_jaxlib_version", lambda: (0, 10))
    monkeypatch.setenv("XLA_FLAGS", "--xla_dump_to=/tmp/x")
    flags = xla_env.configure().split()
    assert flags == ["--xla_dump_to=/tmp/x", xla_env.CPU_FUSION_FLAG, xla_env.CPU_SCHEDULER_FLAG]
    assert os.environ["XLA_FLAGS"] == " ".join(flags)
    # idempotent, and a flag the user set is left as set
    assert xla_env.configure().split() == flags
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_enable_concurrency_optimized_scheduler=true")
    assert "--xla_cpu_enable_concurrency_optimized_scheduler=true" in xla_env.configure().split()
    assert xla_env.CPU_SCHEDULER_FLAG not in os.environ["XLA_FLAGS"].split()


@pytest.mark.parametrize("version", [(0, 11), (0, 13), ()])
def test_other_jaxlibs_get_no_flags(monkeypatch, version):
    """jaxlib 0.11 aborts on the fusion flag and does not deadlock without the scheduler flag."""
    monkeypatch.setattr(xla_env, "_jaxlib_version", lambda: version)
    monkeypatch.delenv("XLA_FLAGS", raising=False)
    assert xla_env.configure() == ""
    assert "XLA_FLAGS" not in os.environ


def test_network_programs_get_the_fusion_emitters_back(monkeypatch):
    """Only where configure turned the emitters off process-wide and XLA optimises, on CPU."""
    import jax

    monkeypatch.setenv("XLA_FLAGS", f"--xla_dump_to=/tmp/x {xla_env.CPU_FUSION_FLAG}")
    monkeypatch.setattr(jax.config, "read", lambda name: False)
    assert xla_env.network_compiler_options() == {"xla_cpu_use_fusion_emitters": True}
    monkeypatch.setattr(jax.config, "read", lambda name: name == "jax_disable_most_optimizations")
    assert xla_env.network_compiler_options() == {}  # -O0: the emitters compile slower
    monkeypatch.setattr(jax.config, "read", lambda name: False)
    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")
    assert xla_env.network_compiler_options() == {}
    monkeypatch.setattr(jax, "default_backend", lambda: "cpu")
    monkeypatch.setenv("XLA_FLAGS", "--xla_dump_to=/tmp/x")
    assert xla_env.network_compiler_options() == {}


def test_batched_mjx_step_does_not_deadlock_on_cpu():
    """The user's XLA flags (none set: xla_env.configure adds its own), in a fresh process,
    with the suite's unoptimised codegen, under which the deadlock shows too (above)."""
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    env["JAX_PLATFORMS"] = "cpu"
    env["JAX_DISABLE_MOST_OPTIMIZATIONS"] = "1"
    try:
        res = subprocess.run([sys.executable, "-c", _HANG_CHECK], cwd=REPO, env=env,
                             capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        pytest.fail("256 batched mjx.step worlds did not finish in 300 s (the XLA:CPU deadlock)")
    assert res.returncode == 0, res.stderr[-2000:]
    assert "finite True" in res.stdout


def test_compile_all_compiles_each_program_as_it_is_lowered():
    """Given a generator, compile_all starts a program's compile before the next is lowered
    (the training's and evaluation's tracing then overlaps their compiles); a mapping compiles
    as before. Real programs: their results are checked."""
    import threading

    import jax
    import jax.numpy as jnp

    started = threading.Event()

    class Watched:
        def __init__(self, low):
            self.low = low

        def compile(self):
            started.set()
            return self.low.compile()

    x = jnp.arange(3.0)

    def lowered():
        yield "double", Watched(jax.jit(lambda v: 2 * v).lower(x))
        # Lowering the next one waits for the first compile to have begun.
        assert started.wait(30), "the first program's compile had not started"
        yield "square", jax.jit(lambda v: v * v).lower(x)

    done, each, wall, t_lower = xla_env.compile_as_lowered(lowered())
    assert set(done) == set(each) == {"double", "square"} and wall >= t_lower >= 0
    assert list(done["double"](x)) == [0, 2, 4] and list(done["square"](x)) == [0, 1, 4]
    done, _, _ = xla_env.compile_all({"neg": jax.jit(lambda v: -v).lower(x)})
    assert list(done["neg"](x)) == [0, -1, -2]
