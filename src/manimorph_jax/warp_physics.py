"""The envs' physics under MJX's Warp implementation (`EnvConfig.impl = "warp"`).

MJX 3.17 runs MuJoCo Warp's kernels behind XLA FFI calls (`mjx.put_model(m, impl="warp")`):
a vmapped `mjx.step` becomes one FFI call over every world of the batch instead of MJX's
traced JAX stages (on an H100: 3.6-7.4M physics steps/s at 16384 worlds for the ten scenes
measured, against at most 1.07M; BENCHMARKS.md, "Pure physics", session 25). What the envs need
from it beyond `mjx.step`:

- Warp's contact arrays (`contact__geom`, `contact__dist`, ... and `contact__worldid`) are
  shared by all worlds of the batch: `naconmax` slots in all, filled in any order, `nacon` of
  them used. Inside the envs' vmapped per-world functions those arrays are not batched, so a
  world's own contacts are found by `per_world`, a custom vmap rule that reduces over the slots
  by their world id (one scatter over the slots, not a pass over all slots per world).
  The data's size therefore depends on the batch: `make_data(..., batch)`, and the Env keeps
  one copy per batch size (`Env.for_batch`). Nested vmaps of a warp env are not supported.
- The controller reads the state's kinematics and dynamics (site frames, Jacobian, mass
  matrix, bias forces) before the torques are set. MJX wraps Warp's `forward` and `step` but
  not its stages, so `split_step` rebuilds MJX's step call around MuJoCo Warp's `step1` and
  `step2`, and the substep runs step1, the controller, step2 (EnvConfig.warp_substep "split",
  the default); "forward" runs `mjx.forward` of a second model with the constraint stage
  disabled (`mjDSBL_CONSTRAINT`: no collision, constraint rows or solver) for the
  controller's inputs, then `mjx.step` of the full model with the new ctrl
  (controllers.physics_substep_warp).
- The contact cap (scenes.with_contact_cap) and manimorph_jax.mjx_solver are JAX-implementation
  code: under Warp, `EnvConfig.max_contact_points` sizes the shared contact arrays instead
  (`naconmax` = batch x max_contact_points) and the solver is Warp's own (Newton, the same
  iteration caps and tolerance).

warp-lang is an optional dependency (the `warp` extra of pyproject.toml); importing this
module does not need it, building a warp env does (`require`).
"""

from __future__ import annotations

import copy
import functools
import importlib.util
import types
import warnings
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from manimorph_jax.config import WARP_GRAPH_MODES, WARP_SUBSTEPS

IMPLS = ("jax", "warp")
"""EnvConfig.impl choices: MJX's JAX implementation (default) or its Warp implementation."""


class WarpUnavailable(RuntimeError):
    """warp-lang is not installed (the envs' impl="warp" needs it)."""


def require() -> None:
    """Raises WarpUnavailable with the fix when warp-lang cannot be imported."""
    if importlib.util.find_spec("warp") is None:
        raise WarpUnavailable(
            "impl 'warp' needs the warp-lang package (MJX's Warp implementation): "
            "pip install 'manimorph_jax[warp]' (make venv installs it), or use impl 'jax'")


def is_warp(data: Any) -> bool:
    """True for an mjx.Data of the Warp implementation (static: decided at trace time)."""
    return hasattr(getattr(data, "_impl", None), "contact__worldid")


def rows_per_world(m: mujoco.MjModel, contacts_per_world: int) -> int:
    """Constraint rows per world (Warp's njmax) for up to `contacts_per_world` contacts: each
    contact's rows (pyramidal cone 2 (condim - 1), elliptic condim; the largest condim of the
    model's geoms) plus a friction-loss and a limit row per dof, up to 6 rows per equality
    constraint and 8 spare."""
    condim = int(np.max(m.geom_condim)) if m.ngeom else 3
    per_contact = condim if m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else 2 * (condim - 1)
    return int(contacts_per_world * max(per_contact, 1) + 2 * m.nv + 6 * m.neq + 8)


GRAPH_MODES = WARP_GRAPH_MODES
"""warp.JaxCallableGraphMode names (EnvConfig.warp_graph_mode)."""

GRAPH_MODE = "WARP"
"""How MJX's Warp calls use CUDA graphs on a GPU (warp.JaxCallableGraphMode; on a CPU, MJX's
default, no graph). WARP (MJX's default) captures a graph per set of buffer addresses and keeps
the last 32 per call site: a call whose buffers moved captures again. WARP_STAGED captures one
graph per call site and copies every input and output through staging buffers at each call.
Measured on one H100 (BENCHMARKS.md, session 29), WARP against WARP_STAGED: the multi_osc env
at 8196 worlds 12,169 against 8,419 env steps/s, its pure physics 24,342 against 16,459, the
evaluation of 12 x 1000 100-step episodes 33.0 against 65.0 s, and one group's mjx.step 12.7-26.5
against 24.7-41.0 ms per control step. Training under WARP is not measured yet."""


class _StreamRegistry:
    """Reference counts for warp-lang's registration of external CUDA streams (XLA's).

    Every Warp FFI call that launches or captures work wraps XLA's stream in a `warp.Stream`,
    whose constructor registers the stream's address with Warp's runtime and whose destructor
    unregisters it. warp-lang 1.20.1 keeps one entry per address, not a count: when a wrapper
    held by one call site's graph (or a cyclic garbage collection of one) is freed, the stream is
    unregistered under the wrappers still in use, and the next capture on it fails with "Warp
    error: unknown stream" (session 25 on an H200 under MJX's default graph mode and session 27
    on an H100 under the staged one: the multi-env rollout's first call). Installed by
    `put_models`, this registers an address at its first wrapper and unregisters it after its
    last."""

    def __init__(self, register, unregister):
        import threading

        self._register, self._unregister = register, unregister
        self._lock = threading.Lock()
        self.counts: dict[int, int] = {}

    @staticmethod
    def _key(stream: Any) -> int:
        return int(getattr(stream, "value", stream) or 0)

    def register(self, context: Any, stream: Any) -> None:
        with self._lock:
            key = self._key(stream)
            n = self.counts.get(key, 0)
            if n == 0:
                self._register(context, stream)
            self.counts[key] = n + 1

    def unregister(self, context: Any, stream: Any) -> None:
        with self._lock:
            key = self._key(stream)
            n = self.counts.get(key, 0)
            if n > 1:
                self.counts[key] = n - 1
                return
            self.counts.pop(key, None)
            self._unregister(context, stream)


def count_stream_registrations(core: Any) -> _StreamRegistry:
    """Replaces `core`'s (warp's runtime.core) wp_cuda_stream_register / _unregister by counted
    ones (_StreamRegistry), once; returns the registry."""
    registry = getattr(core, "_manimorph_stream_registry", None)
    if registry is None:
        registry = _StreamRegistry(core.wp_cuda_stream_register, core.wp_cuda_stream_unregister)
        core.wp_cuda_stream_register = registry.register
        core.wp_cuda_stream_unregister = registry.unregister
        core._manimorph_stream_registry = registry
    return registry


def put_models(m: mujoco.MjModel, opt: dict[str, Any],
               graph_mode: str | None = None) -> tuple[Any, Any]:
    """(full model, constraint-free model for the controller's forward), both impl="warp".

    Args:
      m: the scene's MjModel (not modified).
      opt: solver options to set first (iterations, ls_iterations, tolerance; None values are
        left at the scene's).
      graph_mode: a warp.JaxCallableGraphMode name (GRAPH_MODES; None: GRAPH_MODE). Used on a
        GPU only: on a CPU, MJX's default (the CPU FFI calls refuse any other).
    """
    if jax.default_backend() != "gpu":
        graph_mode = None  # the CPU FFI calls refuse one
    elif graph_mode is None:
        graph_mode = GRAPH_MODE
    require()
    import warp

    warp.config.quiet = True  # no line per kernel module loaded or compiled
    warp.init()
    count_stream_registrations(warp._src.context.runtime.core)
    full = copy.deepcopy(m)
    for k, v in opt.items():
        if v is not None:
            setattr(full.opt, k, v)
    free = copy.deepcopy(full)
    free.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    with warnings.catch_warnings():
        # MuJoCo Warp warns of every geom with zero sliding friction: robosuite's Sawyer gripper
        # fingers have it (exported as they are; a contact takes the larger of its two geoms').
        warnings.filterwarnings("ignore", message=r"geom \d+: friction\[0\]")
        kw = {} if graph_mode is None else {
            "graph_mode": getattr(warp.JaxCallableGraphMode, graph_mode)}
        return tuple(_quiet_solver_caps(mjx.put_model(x, impl="warp", **kw)) for x in (full, free))


def _quiet_solver_caps(mx: Any) -> Any:
    """`mx` without MuJoCo Warp's device-side warnings of solver and line-search iteration
    limits reached (its `opt.warn_overflow` bits ITERATIONS and LS_ITERATIONS). The envs cap
    both on purpose (env.SOLVER_CAPS), so most steps reach them, and every world that does
    printed a line from inside the kernels (28,464 lines in bench_env's multi-env stage, session
    27 on an H100). The other overflow warnings (contact and constraint arrays, CCD) stay on."""
    from mujoco.mjx.third_party.mujoco_warp._src.types import OverflowType

    impl = mx.opt._impl
    warn = int(impl.warn_overflow) & ~int(OverflowType.ITERATIONS | OverflowType.LS_ITERATIONS)
    return mx.replace(opt=mx.opt.replace(_impl=impl.replace(warn_overflow=warn)))


SUBSTEPS = WARP_SUBSTEPS
"""EnvConfig.warp_substep choices: "split" (mujoco_warp's step1, the controller, step2) or
"forward" (a constraint-free forward for the controller, then a full step)."""


@functools.lru_cache(maxsize=None)
def split_step() -> tuple[Any, Any]:
    """(step1, step2): MJX's Warp `mjx.step` as two calls, `step1(m, d)` running MuJoCo Warp's
    position and velocity stages (kinematics, collision, constraint rows, mass matrix and its
    factor, bias forces, their sensors) and `step2(m, d)` the rest (actuation, acceleration,
    solver, Euler), as C MuJoCo's mj_step1 / mj_step2, so that the controller can set ctrl
    between them from the state being integrated without a second pass of the smooth stages.

    MJX 3.17 wraps only Warp's whole `forward` and `step`. These are its own `step` call with
    the mujoco_warp function it calls swapped: its generated shim (whose only use of mujoco_warp
    is the final `step(_m, _d)`) and its FFI wrapper are rebuilt from their code objects, so
    every Data field and option is passed and returned as MJX's step does (all 168 outputs are
    in-out buffers: what a stage does not write passes through). step2(step1(d) with ctrl) equals
    mjx.step(d with ctrl) bit for bit on this CPU (tests/test_warp_physics.py).
    """
    from mujoco.mjx.warp import ffi as mjx_ffi
    from mujoco.mjx.warp import forward as mjx_forward

    raw_shim = mjx_forward._step_shim.__wrapped__
    raw_impl = mjx_forward._step_jax_impl
    stages = raw_shim.__globals__["mjwarp"]

    def build(stage):
        shim = types.FunctionType(
            raw_shim.__code__, dict(raw_shim.__globals__, mjwarp=types.SimpleNamespace(step=stage)),
            f"_{stage.__name__}_shim", raw_shim.__defaults__, raw_shim.__closure__)
        shim.__annotations__ = dict(raw_shim.__annotations__)
        shim = mjx_ffi.format_args_for_warp(shim)
        impl = types.FunctionType(raw_impl.__code__, dict(raw_impl.__globals__, _step_shim=shim),
                                  f"_{stage.__name__}_jax_impl")

        @jax.custom_batching.custom_vmap
        @mjx_ffi.marshal_jax_warp_callable
        def call(m, d):
            return impl(m, d)

        @call.def_vmap
        @mjx_ffi.marshal_custom_vmap
        def _call_vmap(axis_size, is_batched, m, d):
            return call(m, d), is_batched[1]

        return call

    return build(stages.step1), build(stages.step2)


def make_data(m: mujoco.MjModel, batch: int, contacts_per_world: int) -> Any:
    """A warp mjx.Data whose shared contact arrays hold `batch x contacts_per_world` slots."""
    require()
    # Concrete arrays even when first asked for inside a trace (Env.for_batch under jit).
    with jax.ensure_compile_time_eval():
        return mjx.make_data(m, impl="warp", naconmax=int(batch) * int(contacts_per_world),
                             njmax=rows_per_world(m, contacts_per_world))


def collision(m: Any, d: Any) -> Any:
    """Warp's collision stage (mjx.collision dispatches to the JAX implementation only)."""
    from mujoco.mjx.warp import collision_driver

    return collision_driver.collision(m, d)


def full_m(m: Any, d: Any) -> jax.Array:
    """[nv, nv] dense mass matrix of a warp mjx.Data.

    Warp keeps it as MuJoCo's sparse lower triangle (`M`, rows by M_rownnz / M_colind, the
    static index arrays of the mjx.Model); mjx.full_m would return those values as they are.
    """
    rows = np.repeat(np.arange(m.nv), np.asarray(m.M_rownnz))
    cols = np.asarray(m.M_colind)
    low = jnp.zeros((m.nv, m.nv), d._impl.M.dtype).at[rows, cols].set(d._impl.M)
    return low + jnp.tril(low, -1).T


# ----------------------------------------------------------------------------- per-world reduce


@jax.custom_batching.custom_vmap
def _reduce(token: jax.Array, values: jax.Array, world: jax.Array) -> jax.Array:
    # One world (no vmap): every used slot is world 0's.
    del token
    return jnp.sum(jnp.where(world == 0, values, 0))


@_reduce.def_vmap
def _reduce_vmap(axis_size, in_batched, token, values, world):
    del token
    if in_batched[1] or in_batched[2]:
        raise NotImplementedError(
            "warp_physics.per_world: the contact values must be the batch's shared arrays "
            "(not batched); nested vmaps of a warp env are not supported")
    seg = jnp.where((world >= 0) & (world < axis_size), world, axis_size)
    out = jnp.zeros((axis_size + 1,), values.dtype).at[seg].add(values)
    return out[:axis_size], True


def per_world(data: Any, values: jax.Array) -> jax.Array:
    """[] this world's sum of `values` over the shared contact slots (Warp's layout).

    Args:
      data: warp mjx.Data (one world inside the envs' vmap; the shared contact arrays).
      values: [naconmax] int or float per contact slot, computed from the shared arrays (so not
        batched); slots beyond `nacon` are ignored.
    Returns:
      [] the sum over this world's used slots (batched to [B] by the enclosing vmap).
    """
    impl = data._impl
    used = jnp.arange(values.shape[0]) < impl.nacon[0]
    world = jnp.where(used, impl.contact__worldid, -1)
    # qpos is batched under the envs' vmap: it hands the rule the batch size.
    return _reduce(data.qpos[:1], values, world)


def contact_overflow(data: Any) -> jax.Array:
    """[] bool: the batch's contacts filled every shared slot (Warp drops the rest)."""
    impl = data._impl
    return impl.nacon[0] >= impl.contact__worldid.shape[0]
