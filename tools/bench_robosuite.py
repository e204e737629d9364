"""robosuite's own speed on this CPU: env.step() and raw sim.step() per scene (robosuite venv).

env.step() is one 20 Hz control step (OSC_POSE + GRIP, 25 physics substeps, observations,
reward) with uniform random actions; sim.step() is one raw MuJoCo step of robosuite's
unsimplified scene (all its meshes and ~300-700 collision pairs). The first env.step()s (numba
compile) are excluded.

    .venv-robosuite/bin/python tools/bench_robosuite.py [--robots ...] [--tasks ...]
        [--env-steps 200] [--sim-steps 2000] [--out benchmarks/results/robosuite_cpu.json]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import export_assets  # noqa: E402  (same env construction as the exporter)


def bench(robot: str, task: str, variant: str | None, env_steps: int, sim_steps: int,
          seed: int) -> dict:
    env, _ = export_assets.make_env(robot, task, variant)
    rng = np.random.default_rng(seed)
    lo, hi = env.action_spec
    env.reset()
    for _ in range(5):  # numba / first-step compile
        env.step(rng.uniform(lo, hi))
    t0 = time.perf_counter()
    for _ in range(env_steps):
        env.step(rng.uniform(lo, hi))
    env_s = time.perf_counter() - t0
    sim = env.sim
    t0 = time.perf_counter()
    for _ in range(sim_steps):
        sim.step()
    sim_s = time.perf_counter() - t0
    m = sim.model._model
    out = {"scene": export_assets.scene_name(robot, task, variant),
           "env_steps_per_s": env_steps / env_s, "sim_steps_per_s": sim_steps / sim_s,
           "env_steps": env_steps, "sim_steps": sim_steps, "nq": int(m.nq), "ngeom": int(m.ngeom),
           "colliding_geoms": int(np.sum((m.geom_contype | m.geom_conaffinity) > 0))}
    env.close()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", nargs="+", default=list(export_assets.ROBOTS))
    p.add_argument("--tasks", nargs="+", default=list(export_assets.TASKS))
    p.add_argument("--env-steps", type=int, default=200)
    p.add_argument("--sim-steps", type=int, default=2000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="benchmarks/results/robosuite_cpu.json")
    a = p.parse_args(argv)
    import mujoco
    import robosuite

    rows = []
    load0 = os.getloadavg()[0]
    for robot in a.robots:
        for task in a.tasks:
            r = bench(robot, task, None, a.env_steps, a.sim_steps, a.seed)
            rows.append(r)
            print(f"{r['scene']:16s} env.step {r['env_steps_per_s']:7.1f}/s   "
                  f"sim.step {r['sim_steps_per_s']:8.0f}/s", flush=True)
    meta = {"machine": f"{platform.node()} {platform.processor() or platform.machine()}",
            "cpu_count": os.cpu_count(), "load_avg_1min": [load0, os.getloadavg()[0]],
            "note": "shared CPU: other processes were running; numbers are per single process",
            "when": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "robosuite": robosuite.__version__, "mujoco": mujoco.__version__,
            "command": " ".join([sys.executable] + sys.argv)}
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    with open(a.out, "w") as f:
        json.dump({"meta": meta, "rows": rows}, f, indent=1)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
