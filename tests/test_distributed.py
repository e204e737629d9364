"""Multi-host training through jax.distributed, on CPU: two processes of one device each train
the same tiny experiment as one process, over loopback (gloo collectives).

The two-process run shards the worlds over 2 devices of 2 hosts, averages gradients and
normaliser statistics across them, writes its checkpoint once (Orbax's multi-process save) and
its metrics from process 0 only; its parameters match a one-device run of the same global batch
and seed up to float reassociation.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import jax
import numpy as np
import pytest

from manimorph_jax import checkpoint, config, train
from manimorph_jax.config import ConfigError

ROOT = Path(__file__).resolve().parents[1]
# No evaluation: each process would compile it too (the CPU test budget is small).
TINY = ["--ppo.num-envs", "8", "--ppo.num-timesteps", str(8 * 16 * 3), "--run.eval-episodes", "0",
        "--run.tensorboard", "false", "--run.log-every", "1", "--run.checkpoint-every", "3"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _params(run_dir: Path, cfg: config.ExperimentConfig) -> list[np.ndarray]:
    state, _ = checkpoint.restore(run_dir / "checkpoints", train.build(cfg).fns.abstract_state())
    return [np.asarray(x) for x in jax.tree.leaves(state.params)]


@pytest.mark.slow
def test_two_processes_match_one_process(tmp_path):
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    env.update(JAX_PLATFORMS="cpu", XLA_FLAGS=os.environ.get("XLA_FLAGS", ""),
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), str(ROOT)]))
    base = [sys.executable, "-m", "manimorph_jax.train", "--exp", "smoke", "--name", "two",
            "--run.out-dir", str(tmp_path), *TINY, "--coordinator", f"127.0.0.1:{port}",
            "--num-processes", "2"]
    procs = [subprocess.Popen(base + ["--process-id", str(i)], cwd=ROOT, env=env, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for i in range(2)]
    try:
        outs = [p.communicate(timeout=400) for p in procs]
    except subprocess.TimeoutExpired:
        for p in procs:
            p.kill()
        tails = [p.communicate()[1][-1500:] for p in procs]
        pytest.fail("the two-process run did not finish in 400 s; stderr tails:\n" + "\n---\n".join(tails))
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0, err[-3000:]
    assert "2 device(s)" in outs[0][0], outs[0][0]  # process 0 reports the global mesh
    progress = ("run ", "it ", "eval:")
    assert any(line.startswith("it ") for line in outs[0][0].splitlines())
    assert not any(line.startswith(progress) for line in outs[1][0].splitlines()), \
        "only process 0 prints progress"
    two_dir = tmp_path / "smoke" / "two"
    assert len((two_dir / "metrics.csv").read_text().splitlines()) == 1 + 3  # header + 3 iterations
    assert checkpoint.latest_step(two_dir / "checkpoints") == 3

    cfg = config.apply_overrides(config.get_experiment("smoke"), TINY + ["--run.out-dir", str(tmp_path)])
    cfg = config.apply_overrides(cfg, ["--run.name", "one"])
    train.train(cfg, quiet=True)
    one = _params(tmp_path / "smoke" / "one", cfg)
    two = _params(two_dir, cfg)  # the 2-host checkpoint restores on one device
    diff = max(float(np.abs(a - b).max()) for a, b in zip(one, two))
    assert diff < 1e-4, diff
    assert max(float(np.abs(a).max()) for a in one) > 0


def test_incomplete_multi_host_setup_is_one_line_error(monkeypatch):
    for k in ("MANIMORPH_COORDINATOR", "MANIMORPH_NUM_PROCESSES", "MANIMORPH_PROCESS_ID"):
        monkeypatch.delenv(k, raising=False)
    train.init_distributed(None, None, None)  # single process: nothing happens
    with pytest.raises(ConfigError, match="needs all of"):
        train.init_distributed("127.0.0.1:1234", 2, None)
    with pytest.raises(ConfigError, match="bad multi-host setup"):
        train.init_distributed("127.0.0.1:1234", 2, 5)
    with pytest.raises(ConfigError, match="must be integers"):
        train.init_distributed("127.0.0.1:1234", "two", "0")
