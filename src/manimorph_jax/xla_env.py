"""XLA flags that entry points (CLIs, benchmarks, tests) set before JAX starts its backends,
`network_compiler_options` (per-program options for the programs without physics) and
`compile_all`, which compiles several lowered programs at once (each as soon as it is lowered).

Library modules never call `configure` at import time (STYLE.md); `main()` functions do, first.
"""

from __future__ import annotations

import concurrent.futures
import importlib.metadata
import os
import time
from typing import Any, Iterable, Mapping

CPU_FUSION_FLAG = "--xla_cpu_use_fusion_emitters=false"
"""jaxlib 0.10's XLA:CPU fusion emitters make MJX kinematics of deep chains exponentially slow
(a 7-joint arm's mjx.step: 10-20 s instead of about 3 ms). Newer jaxlib (0.11, the GPU machine's)
no longer knows the flag and aborts on it, so it is added only where it exists."""


CPU_SCHEDULER_FLAG = "--xla_cpu_enable_concurrency_optimized_scheduler=false"
"""XLA:CPU's concurrency-optimised scheduler lets the thunk executor run independent LAPACK
Cholesky calls (MJX's `factor_m` and its Newton solver) side by side on the intra-op pool; each
splits its batch over that same pool and waits for it, so with every worker waiting the program
stops for good at 0 % CPU. Seen on the 2-core VM (jaxlib 0.10.2): a 20-step scan of vmapped
`mjx.step` on Sawyer_Lift with the envs' contact cap hung at 256 worlds (fine at 8-128) and ran
in 1.7 s with this flag (the same qpos). jaxlib 0.11.2 (Python 3.12, same VM) ran the same
program without the flag, so it is added for jaxlib 0.10 only (0.11.2 accepts it too, checked)."""


def _jaxlib_version() -> tuple[int, ...]:
    try:
        v = importlib.metadata.version("jaxlib")
    except importlib.metadata.PackageNotFoundError:
        return ()
    return tuple(int(p) for p in v.split(".")[:2] if p.isdigit())


def configure() -> str:
    """Adds the CPU fusion and scheduler flags to XLA_FLAGS on the jaxlib versions that need
    them, jaxlib 0.10 (a flag already named in XLA_FLAGS is left as set); returns XLA_FLAGS."""
    flags = os.environ.get("XLA_FLAGS", "")
    version = _jaxlib_version()
    wanted = [(CPU_FUSION_FLAG, (0, 0) < version < (0, 11)),
              (CPU_SCHEDULER_FLAG, (0, 10) <= version < (0, 11))]
    for flag, known in wanted:
        name = flag.split("=")[0].lstrip("-")
        if known and name not in flags:
            flags = (flags + " " + flag).strip()
    if flags != os.environ.get("XLA_FLAGS", ""):
        os.environ["XLA_FLAGS"] = flags
    return flags


def network_compiler_options() -> dict[str, Any]:
    """jit compile options for a program with no MJX in it (the PPO update): the fusion
    emitters back on where `configure` turned them off process-wide for MJX's sake (jaxlib
    0.10's CPU backend) and XLA optimises (not under jax_disable_most_optimizations). The smoke
    experiment's update compiled in 17-19 s with them against 45.7 s without (session 24, this
    2-core VM); at -O0 they compile slower (10.7 vs 6.1 s), so none there. Elsewhere: {}."""
    import jax

    flags = os.environ.get("XLA_FLAGS", "").split()
    if (CPU_FUSION_FLAG not in flags or jax.config.read("jax_disable_most_optimizations")
            or jax.default_backend() != "cpu"):
        return {}
    return {CPU_FUSION_FLAG.split("=")[0].lstrip("-"): True}


def compile_all(lowered: Mapping[Any, Any] | Iterable[tuple[Any, Any]], threads: int | None = None
                ) -> tuple[dict[Any, Any], dict[Any, float], float]:
    """Compiles lowered programs (jax.stages.Lowered) `threads` at a time (default: all at
    once) in threads: XLA releases the GIL while it compiles, so they compile concurrently.

    `lowered` is a mapping, or an iterable of (key, Lowered) pairs such as a generator that
    lowers them one by one: each compiles as soon as it is lowered, beside the lowering of the
    next (tracing and lowering hold the GIL, compiling does not), so a program's compile is
    not kept waiting for the others' tracing.

    Returns ({key: compiled}, {key: seconds of its compile, in its own thread}, wall seconds,
    lowering included).
    """
    done, each, wall, _ = compile_as_lowered(lowered, threads)
    return done, each, wall


def compile_as_lowered(lowered: Mapping[Any, Any] | Iterable[tuple[Any, Any]],
                       threads: int | None = None
                       ) -> tuple[dict[Any, Any], dict[Any, float], float, float]:
    """`compile_all`, also returning the seconds this thread spent drawing `lowered` (the
    lowering, where it is a generator that lowers)."""
    def one(key, low):
        t = time.perf_counter()
        return key, low.compile(), time.perf_counter() - t

    items = lowered.items() if isinstance(lowered, Mapping) else lowered
    size = threads or (len(lowered) if isinstance(lowered, Mapping) else 64)
    t = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(max(1, size)) as pool:
        futures = [pool.submit(one, key, low) for key, low in items]
        t_lower = time.perf_counter() - t
        done = [f.result() for f in futures]
    return {k: c for k, c, _ in done}, {k: s for k, _, s in done}, time.perf_counter() - t, t_lower
