"""XLA flags that entry points (CLIs, benchmarks, tests) set before JAX starts its backends.

Library modules never call this at import time (STYLE.md); `main()` functions do, first.
"""

from __future__ import annotations

import importlib.metadata
import os

CPU_FUSION_FLAG = "--xla_cpu_use_fusion_emitters=false"
"""jaxlib 0.10's XLA:CPU fusion emitters make MJX kinematics of deep chains exponentially slow
(a 7-joint arm's mjx.step: 10-20 s instead of about 3 ms). Newer jaxlib (0.11, the GPU machine's)
no longer knows the flag and aborts on it, so it is added only where it exists."""


def _jaxlib_version() -> tuple[int, ...]:
    try:
        v = importlib.metadata.version("jaxlib")
    except importlib.metadata.PackageNotFoundError:
        return ()
    return tuple(int(p) for p in v.split(".")[:2] if p.isdigit())


def configure() -> str:
    """Adds the CPU fusion flag to XLA_FLAGS where this jaxlib has it; returns XLA_FLAGS."""
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_cpu_use_fusion_emitters" not in flags and (0, 0) < _jaxlib_version() < (0, 11):
        flags = (flags + " " + CPU_FUSION_FLAG).strip()
        os.environ["XLA_FLAGS"] = flags
    return flags
