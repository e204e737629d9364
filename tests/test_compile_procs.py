"""compile_procs: programs traced in worker processes, compiled and run here."""

from __future__ import annotations

from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from manimorph_jax import compile_procs

BUILDERS = str(Path(__file__).resolve().parent / "remote_parts.py")


def test_worker_programs_run_here_and_arrive_per_job():
    arrived = []
    progs, info = compile_procs.compile_in_processes(
        BUILDERS + ":square", [{"n": 1, "batch": 3}, {"n": 5, "batch": 3}], workers=2,
        on_done=lambda i, programs, secs: arrived.append((i, sorted(programs), sorted(secs))))
    assert sorted(progs) == [("square", 1), ("square", 5)]
    x = jnp.arange(3.0, dtype=jnp.float32)
    np.testing.assert_array_equal(progs["square", 5](x)["y"], [5.0, 6.0, 9.0])
    np.testing.assert_array_equal(progs["square", 1](x)["y"], [1.0, 2.0, 5.0])
    assert sorted(i for i, _, _ in arrived) == [0, 1]
    assert all(p == s for _, p, s in arrived)
    assert len(info["jobs"]) == 2 and all(j["trace_s"] >= 0 for j in info["jobs"])
    assert progs["square", 1].out_shapes["y"].shape == (3,)


def test_failed_job_is_one_line_error_naming_it():
    with pytest.raises(RuntimeError, match=r"trace job 0 .*broken.* ValueError: this builder "
                                           r"always fails"):
        compile_procs.compile_in_processes(BUILDERS + ":broken", [{}])
    with pytest.raises(ValueError, match="bad builder"):
        compile_procs._load_builder("no_colon")
