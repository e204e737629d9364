"""MJX's Newton step for elliptic friction cones, without its dense nefc x nefc matrix.

Every exported scene has robosuite's options: the Newton solver with the elliptic cone. For
that cone, MJX 3.17's `solver._update_gradient` builds the constraint Hessian as
`efc_J.T @ cm @ efc_J`, where `cm` is a dense `[nefc, nefc]` matrix: `diag(efc_D * active)` with
each contact's cone Hessian added as a block, one dynamic-update-slice per contact, in every
Newton iteration. Jaco_Door has 452 constraint rows and 140 contacts: the matrix is 0.8 MB per
world (at 16384 worlds 12,770 MiB, of the step's 13,402 MiB of XLA temporaries), and its 140
block updates run in every solver iteration. On an H100 (session 8) the whole step took 7.6 s
at 16384 worlds, about 0.9 s per Newton iteration (1.27 s with one iteration). With this
module (H100, session 9) the same step takes 82.9 ms against 6,337 ms, with 1,076 MiB of
temporaries against 13,402 MiB.

The Hessian is the same sum written without the matrix:

    H = M + J^T diag(D * active) J + sum_c J_c^T H_c J_c

where `J_c` are contact c's `dim` rows of `efc_J` (static addresses: MJX's contact dim and
efc_address are numpy) and `H_c` its cone Hessian (`ctx.h`, already computed by
`_update_constraint`). That is [nv, nv] work per contact instead of [nefc, nefc].

`install()` puts this function in place of `mujoco.mjx._src.solver._update_gradient` (the solver
looks it up by name at trace time, so programs traced afterwards use it); every other solver and
cone goes on to MJX's own function. `manimorph_jax.scenes` installs it on import;
`stock_solver()` is a context manager that traces with MJX's own function again, and
`stock_step` is mjx.step traced that way (benchmarks compare the two in one run, tests check
they agree). The sum is reordered, so results agree to float rounding, not bit for bit.
On the 2-core CPU, Jaco_Door at 64 worlds: 717 -> 1,146 steps/s per step, XLA temporaries
55.3 -> 11.2 MiB (BENCHMARKS.md, session 8).

`linesearch_loop("while")` (a context manager; EnvConfig.ls_loop, the benchmarks' `--ls-loop`)
traces MJX's line search as a `jax.lax.while_loop` instead of its `scan` of `ls_iterations`
conditional steps: under vmap the scan runs every step for every world, the while_loop the
batch's largest count. The same arithmetic (bit for bit on the 2-core CPU). With the envs' solver tolerance
(env.SOLVER_TOLERANCE) most substeps need one Newton iteration and few line-search steps, and
a 16384-world batch is estimated at 0.61-0.65x the scan's line-search steps
(benchmarks/diag_solver_iters.py, BENCHMARKS.md session 16); at MuJoCo's 1e-8 it saved nothing
(session 11). Off by default until a GPU measures it.

`newton_loop("fixed", n)` (EnvConfig.newton_loop, the benchmarks' `--newton-loop`) traces MJX's
Newton loop as n steps of a static-length loop in which converged worlds stay as they are,
instead of its `while_loop`: the same values (bit for bit on the 2-core CPU, tests), every
world doing the cap's n iterations' work. What it is for: on a GPU, XLA runs a while_loop by
reading its condition back to the host after every iteration, while a loop of known trip count
runs without that round trip; with "fixed" (and the default "scan" line search) a rollout holds
no loop that waits on the host. Off by default until a GPU measures it.

This uses MJX's private solver module (`Context`, `_update_gradient`, `support.full_m`), so it
is tied to the pinned mujoco-mjx (pyproject: >= 3.17.0, < 3.18); tests/test_mjx_solver.py
checks it against MJX's own function and fails if the solver's internals change.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx
from mujoco.mjx._src import solver as _mjx_solver
from mujoco.mjx._src import support as _mjx_support
from mujoco.mjx._src.types import ConeType, SolverType

_STOCK = _mjx_solver._update_gradient


def update_gradient(m, d, ctx):
    """Drop-in for MJX's `solver._update_gradient`: grad and Mgrad (= H^-1 grad) for the step.

    Args:
      m: mjx.Model (JAX implementation).
      d: mjx.Data with the constraint rows of this step (efc_J [nefc, nv], efc_D [nefc]).
      ctx: MJX's solver Context after `_update_constraint` (active [nefc], h [ncone, 6, 6]).

    Returns:
      ctx with grad [nv] and Mgrad [nv].
    """
    impl = d._impl
    dim = np.asarray(impl.contact.dim)
    addr = np.asarray(impl.contact.efc_address)
    cone = dim > 1
    if m.opt.solver != SolverType.NEWTON or m.opt.cone != ConeType.ELLIPTIC or (addr[cone] < 0).any():
        return _STOCK(m, d, ctx)
    grad = ctx.Ma - d.qfrc_smooth - ctx.qfrc_constraint
    jac = impl.efc_J
    h = (jac.T * (impl.efc_D * ctx.active)) @ jac
    dim_c, addr_c = dim[cone], addr[cone]
    for c in np.unique(dim_c):
        k = np.flatnonzero(dim_c == c)
        rows = addr_c[k][:, None] + np.arange(c)  # [K, c], static
        jc = jac[rows]  # [K, c, nv]
        h = h + jnp.einsum("kai,kab,kbj->ij", jc, ctx.h[k, :c, :c], jc)
    h = _mjx_support.full_m(m, d) + h
    h = 0.5 * (h + h.T)  # as MJX: symmetric before the Cholesky factorisation
    mgrad = jax.scipy.linalg.cho_solve(jax.scipy.linalg.cho_factor(h), grad)
    return ctx.replace(grad=grad, Mgrad=mgrad)


LS_LOOPS = ("scan", "while")


def while_loop_ls(cond_fun, body_fun, init_val, max_iter):
    """Drop-in for MJX's `solver._while_loop_scan` (the line search's loop): a while_loop that
    stops once `cond_fun` is false or after `max_iter` iterations, as the scan's steps do."""

    def cond(carry):
        i, val = carry
        return (i < max_iter) & cond_fun(val)

    return jax.lax.while_loop(cond, lambda c: (c[0] + 1, body_fun(c[1])), (0, init_val))[1]


@contextlib.contextmanager
def linesearch_loop(kind: str = "scan") -> Iterator[None]:
    """Trace MJX's line search inside the block as a while_loop ("while"), or as it is
    ("scan": MJX's scan, or whatever a benchmark has patched in); the solver looks the loop up
    by name at trace time."""
    if kind not in LS_LOOPS:
        raise ValueError(f"unknown line-search loop {kind!r}; valid: {', '.join(LS_LOOPS)}")
    if kind == "scan":
        yield
        return
    before = _mjx_solver._while_loop_scan
    _mjx_solver._while_loop_scan = while_loop_ls
    try:
        yield
    finally:
        _mjx_solver._while_loop_scan = before


NEWTON_LOOPS = ("while", "fixed")


def fixed_while_loop(iterations: int):
    """A stand-in for `jax.lax.while_loop` that runs `iterations` times and leaves the carry as
    it is once `cond_fun` is false: the same values as the while_loop wherever `cond_fun`
    turns false within `iterations` (MJX's Newton condition does, at `m.opt.iterations`). A
    loop of static length (a scan) instead of one that stops on a value computed on the device."""

    def while_loop(cond_fun, body_fun, init_val):
        def step(_, val):
            go = cond_fun(val)
            return jax.tree.map(lambda new, old: jnp.where(go, new, old), body_fun(val), val)

        return jax.lax.fori_loop(0, iterations, step, init_val)

    return while_loop


class _Namespace:
    """A module seen through `overrides` (attribute lookups not overridden go to `module`)."""

    def __init__(self, module, **overrides):
        self._module = module
        self.__dict__.update(overrides)

    def __getattr__(self, name):
        return getattr(self._module, name)


@contextlib.contextmanager
def newton_loop(kind: str = "while", iterations: int | None = None) -> Iterator[None]:
    """Trace MJX's Newton loop inside the block as it is ("while": `jax.lax.while_loop`, which
    stops once every world of the batch has converged, on a value the host reads back from the
    device each iteration on a GPU) or as `iterations` steps of a static-length loop ("fixed":
    fixed_while_loop; worlds that have converged stay as they are, so the result is the same).
    Only the solver module's own `jax.lax.while_loop` is replaced (its one use is that loop)."""
    if kind not in NEWTON_LOOPS:
        raise ValueError(f"unknown Newton loop {kind!r}; valid: {', '.join(NEWTON_LOOPS)}")
    if kind == "while":
        yield
        return
    if iterations is None or iterations < 1:
        raise ValueError(f"a fixed Newton loop needs iterations >= 1, got {iterations}")
    before = _mjx_solver.jax
    _mjx_solver.jax = _Namespace(jax, lax=_Namespace(jax.lax, while_loop=fixed_while_loop(iterations)))
    try:
        yield
    finally:
        _mjx_solver.jax = before


def _check_loops(ls_loop: str, newton: str) -> None:
    if ls_loop not in LS_LOOPS:
        raise ValueError(f"unknown ls_loop {ls_loop!r}; valid: {', '.join(LS_LOOPS)}")
    if newton not in NEWTON_LOOPS:
        raise ValueError(f"unknown newton_loop {newton!r}; valid: {', '.join(NEWTON_LOOPS)}")


def solve(m, d, ls_loop: str = "scan", newton: str = "while"):
    """mjx.solve with the line search traced as `ls_loop` (see linesearch_loop) and the Newton
    loop as `newton` (see newton_loop; "fixed" runs m.opt.iterations steps)."""
    with linesearch_loop(ls_loop), newton_loop(newton, int(m.opt.iterations)):
        return mjx.solve(m, d)


def step_with_ls_loop(ls_loop: str = "scan", newton: str = "while"):
    """mjx.step with the line search traced as `ls_loop` (see linesearch_loop) and the Newton
    loop as `newton` (see newton_loop)."""
    _check_loops(ls_loop, newton)
    if ls_loop == "scan" and newton == "while":
        return mjx.step

    def step(m, d):
        with linesearch_loop(ls_loop), newton_loop(newton, int(m.opt.iterations)):
            return mjx.step(m, d)

    return step


def install() -> None:
    """Use `update_gradient` in MJX's solver for programs traced from now on (idempotent)."""
    _mjx_solver._update_gradient = update_gradient


def installed() -> bool:
    """Whether MJX's solver uses `update_gradient` now."""
    return _mjx_solver._update_gradient is update_gradient


def stock_step(m, d):
    """mjx.step traced with MJX's own `_update_gradient` (the same-run baseline of benchmarks)."""
    with stock_solver():
        return mjx.step(m, d)


@contextlib.contextmanager
def stock_solver() -> Iterator[None]:
    """Trace with MJX's own `_update_gradient` inside the block."""
    before = _mjx_solver._update_gradient
    _mjx_solver._update_gradient = _STOCK
    try:
        yield
    finally:
        _mjx_solver._update_gradient = before
