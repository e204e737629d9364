"""Shared pytest setup: CPU only, x64 off, a persistent compilation cache when the Makefile sets
one, unoptimised XLA codegen except for tests marked `optimized`, and (under `--dist
loadgroup`, as `make test` runs) one balanced group of whole test files per xdist worker."""

import os

import pytest

# Before jax starts its CPU backend: without the fusion flag (jaxlib 0.10), MJX steps of deep
# kinematic chains take seconds on CPU (manimorph_jax/xla_env.py).
from manimorph_jax import xla_env  # noqa: E402  (imports no jax)

xla_env.configure()

import jax  # noqa: E402

# Tests are CPU tests by contract; a GPU on the machine must not change their numbers.
jax.config.update("jax_platforms", "cpu")
if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)

# The suite's programs run a few steps each, so XLA compiles are most of its time: tests compile
# with jax_disable_most_optimizations (XLA:CPU's LLVM backend at -O0 without its expensive
# passes; about a third less CPU over the suite), and so do the processes they start (the env
# var). Tests marked `optimized` (long-running programs: the training loops) get XLA's defaults.
_NO_OPT = "JAX_DISABLE_MOST_OPTIMIZATIONS"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Setup (module fixtures compile in their first test's), call and teardown of each test
    under its optimisation setting."""
    fast = item.get_closest_marker("optimized") is None
    before = os.environ.get(_NO_OPT)
    os.environ[_NO_OPT] = "1" if fast else "0"
    jax.config.update("jax_disable_most_optimizations", fast)
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(_NO_OPT, None)
        else:
            os.environ[_NO_OPT] = before


# Seconds per test file in `make test` (2-core CPU, cold XLA cache, 2 workers: the sums of
# pytest --durations=0 on fresh clones in session 22, adjusted for the tests moved since). The
# suite is bound by XLA compiles of a few heavy tests, and xdist's own order (files by test
# count, handed out before the running ones end) left one worker idle for a minute or more;
# these weights split it evenly. A file not listed weighs 2 s per test. Only the split depends
# on them.
FILE_SECONDS = {
    "test_ppo.py": 210,
    "test_env.py": 190,
    "test_evaluate.py": 180,
    "test_train.py": 125,
    "test_physics_options.py": 115,
    "test_export.py": 91,
    "test_tasks.py": 90,
    "test_warp_physics.py": 175,  # Warp's CPU kernels compile into an empty cache (session 25)
    "test_networks.py": 75,
    "test_distributed.py": 70,
    "test_controllers.py": 60,
    "test_scenes.py": 56,
    "test_mjx_solver.py": 55,
    "test_xla_env.py": 50,  # one fresh process compiling a 256-world mjx.step loop
    "test_robosuite_adapter.py": 25,  # after test_export's Sawyer export (45 s without it)
    "test_compile_procs.py": 6,
    "test_graph.py": 3,
    "test_render.py": 2,
}
# Files that share in-process work go to one worker: test_robosuite_adapter reuses the Sawyer
# export that test_export makes once per process.
TOGETHER = (("test_export.py", "test_robosuite_adapter.py"),)


def pytest_collection_modifyitems(config, items):
    """Under `--dist loadgroup`: whole files (module fixtures compile once; TOGETHER as one
    unit) packed into one xdist group per worker, heaviest first onto the least loaded
    (deterministic, so that every worker computes the same groups)."""
    workerinput = getattr(config, "workerinput", None)
    # xdist workers run with dist "no"; `loadgroup` tells what the controller was given.
    if workerinput is None or not getattr(config.option, "loadgroup", False):
        return
    n = max(1, int(workerinput.get("workercount", 1)))
    lead = {name: names[0] for names in TOGETHER for name in names}
    file_of = lambda item: item.nodeid.split("::", 1)[0]
    unit_of = lambda path: lead.get(os.path.basename(path), os.path.basename(path))
    counts: dict[str, int] = {}
    for item in items:
        counts[file_of(item)] = counts.get(file_of(item), 0) + 1
    weight: dict[str, float] = {}
    for path, c in counts.items():
        weight[unit_of(path)] = weight.get(unit_of(path), 0.0) + FILE_SECONDS.get(
            os.path.basename(path), 2.0 * c)
    load, group = [0.0] * n, {}
    for unit in sorted(weight, key=lambda u: (-weight[u], u)):
        i = min(range(n), key=lambda k: (load[k], k))
        group[unit] = f"worker{i}"
        load[i] += weight[unit]
    for item in items:
        item.add_marker(pytest.mark.xdist_group(group[unit_of(file_of(item))]))


def _warp_test_options() -> None:
    """Warp's CPU kernels (MJX's Warp implementation, tests/test_warp_physics.py) compile into
    an empty kernel cache on a fresh machine: at -O0 and without the backward passes (never
    used here), as XLA's programs compile at -O0 above."""
    import importlib.util

    if importlib.util.find_spec("warp") is None:
        return
    import warp

    warp.config.optimization_level = 0
    warp.config.enable_backward = False


_warp_test_options()
