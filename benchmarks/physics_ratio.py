"""Training (or env) throughput as a ratio to the pure physics of the same scenes and batch.

    python benchmarks/physics_ratio.py --train OUT/bench_train.json --physics OUT/physics_groups.json

The issues' targets compare env steps/s (bench_train.py's training, bench_env.py's multi-env) with
the pure-physics throughput of the same scenes at the same batch. The trainer runs its groups one
after another, each with the same share of the worlds (ExperimentConfig.envs_per_group: b =
num_envs // groups), so the physics bound of its G * b worlds is

    G * b / sum_g (b * substeps / physics_steps_per_s_g(b))      env steps/s

with physics_steps_per_s_g from bench_physics.py run at the groups' batch b_g (e.g. `--batches
683` for multi_osc at 8196 worlds). A group whose batch bench_physics did not measure is an error
naming the batches it has, unless one lies within 1 % (then it is used and named in the output).
`--physics` may also be bench_env.py's JSON: its physics rollout steps the same groups back to
back at their batches (with random ctrl, no controller), so its env steps/s is that bound
directly; every group's batch there must equal the trainer's split.
Prints one line per bench_train row and writes `--out` JSON if given.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

SUBSTEPS = 25  # robosuite: 500 Hz physics, 20 Hz control (EnvConfig.n_substeps)


class RatioError(ValueError):
    """Inputs that do not fit together (one line, names what is missing)."""


def group_batches(groups: list[str], num_envs: int) -> list[tuple[str, int]]:
    """(bench_physics scene name, worlds) per group ("Sawyer_lift_osc" -> "Sawyer_Lift"), with
    the trainer's split (ExperimentConfig.envs_per_group)."""
    if num_envs < len(groups):
        raise RatioError(f"{num_envs} worlds for {len(groups)} groups")
    b = num_envs // len(groups)
    return [(f"{g.split('_')[0]}_{g.split('_')[1].capitalize()}", b) for g in groups]


def physics_rate(rows: dict[str, dict], scene: str, batch: int) -> tuple[float, int]:
    """(physics steps/s, the batch it was measured at) for `scene` at `batch` worlds."""
    if scene not in rows:
        raise RatioError(f"bench_physics has no scene {scene}; it has {', '.join(sorted(rows))}")
    have = {int(b): r for b, r in rows[scene]["mjx"].items() if r.get("steps_per_s")}
    if batch in have:
        return float(have[batch]["steps_per_s"]), batch
    near = [b for b in have if abs(b - batch) <= 0.01 * batch]
    if near:
        b = min(near, key=lambda b: abs(b - batch))
        return float(have[b]["steps_per_s"]), b
    raise RatioError(f"bench_physics has no {scene} at {batch} worlds (it has "
                     f"{', '.join(map(str, sorted(have))) or 'none'}); run bench_physics.py "
                     f"--batches {batch}")


def env_bench_bound(env: dict, groups: list[str], num_envs: int, substeps: int = SUBSTEPS) -> float:
    """The physics bound (env steps/s) from bench_env.py's JSON, whose groups, batches and
    substeps must be the trainer's."""
    if int(env.get("substeps", -1)) != substeps:
        raise RatioError(f"bench_env ran {env.get('substeps')} substeps per env step, the trainer "
                         f"{substeps}: run bench_env.py --substeps {substeps}")
    split = group_batches(groups, num_envs)
    have = [(f"{g['robot']}_{g['task'].capitalize()}", int(g["batch"])) for g in env["groups"]]
    if sorted(have) != sorted(split):
        raise RatioError(f"bench_env ran {len(have)} groups at batches "
                         f"{sorted({b for _, b in have})} ({env.get('batch')} worlds); training "
                         f"at {num_envs} worlds needs {len(split)} groups at {split[0][1]}: run "
                         f"bench_env.py --batch {sum(b for _, b in split)}")
    return float(env["physics"]["physics_steps_per_s"])


def is_env_bench(physics: dict) -> bool:
    """bench_env.py's JSON (bench_physics.py's has per-scene "rows")."""
    return "rows" not in physics


def card(device: str | None) -> str | None:
    """The device kind in bench_train's ("gpu NVIDIA H100 80GB HBM3 x1") or bench_env's and
    bench_physics' ("gpu:NVIDIA H100 80GB HBM3") device strings; None where unknown."""
    if not device:
        return None
    kind = device.split(":", 1)[1] if ":" in device else device.partition(" ")[2]
    return re.sub(r" x\d+$", "", kind).strip() or None


def ratios(train: dict, physics: dict, substeps: int = SUBSTEPS) -> list[dict]:
    """One dict per bench_train row: the physics bound in env steps/s and the ratio to it."""
    groups = train["meta"]["groups"]
    t_card = card(train["meta"].get("device"))
    p_meta = physics if is_env_bench(physics) else physics.get("meta", {})
    p_card = card(p_meta.get("device"))
    if t_card and p_card and t_card != p_card:
        raise RatioError(f"training ran on {t_card}, the physics on {p_card}: take both on one "
                         f"kind of card")
    t_host = train["meta"].get("machine")
    p_host = p_meta.get("machine")
    same = None if not (t_host and p_host) else t_host == p_host
    if is_env_bench(physics):
        out = []
        for row in train["rows"]:
            bound = env_bench_bound(physics, groups, int(row["num_envs"]), substeps)
            rate = row["train_steps_per_s"]
            out.append({"num_envs": row["num_envs"], "worlds": int(physics["batch"]),
                        "train_steps_per_s": rate, "physics_env_steps_per_s": bound,
                        "ratio_to_physics": rate / bound,
                        "source": "bench_env physics rollout"
                                  + (" (--physics-only)" if physics.get("physics_only") else ""),
                        "same_machine": same})
        return out
    rows = {r["scene"]: r for r in physics["rows"]}
    out = []
    for row in train["rows"]:
        t, used = 0.0, []
        split = group_batches(groups, int(row["num_envs"]))
        n = sum(b for _, b in split)
        for scene, b in split:
            sps, measured_at = physics_rate(rows, scene, b)
            t += b * substeps / sps
            used.append({"scene": scene, "worlds": b, "physics_batch": measured_at,
                         "physics_steps_per_s": sps})
        bound = n / t
        rate = row["train_steps_per_s"]
        out.append({"num_envs": row["num_envs"], "worlds": n, "train_steps_per_s": rate,
                    "physics_env_steps_per_s": bound,
                    "ratio_to_physics": rate / bound, "groups": used, "same_machine": same})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--train", required=True, help="bench_train.py's JSON")
    p.add_argument("--physics", required=True,
                   help="bench_physics.py's JSON at the groups' batch, or bench_env.py's JSON")
    p.add_argument("--substeps", type=int, default=SUBSTEPS)
    p.add_argument("--out", default=None, help="JSON results file")
    args = p.parse_args(argv)
    try:
        train, physics = (json.loads(Path(f).read_text()) for f in (args.train, args.physics))
        res = ratios(train, physics, args.substeps)
    except (OSError, json.JSONDecodeError, KeyError, RatioError) as e:
        print(f"physics_ratio: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    pm = {k: physics.get(k) for k in (
        "device", "batch", "steps", "iterations", "ls_iterations", "tolerance", "max_contact_points")
    } if is_env_bench(physics) else physics.get("meta", {})
    print(f"physics: {pm.get('device', '?')}, solver caps {pm.get('iterations', 'default')} / "
          f"{pm.get('ls_iterations', 'default')}, tolerance {pm.get('tolerance', 'default')}, "
          f"contact cap {pm.get('max_contact_points')}")
    for r in res:
        print(f"{r['num_envs']} worlds: training {r['train_steps_per_s']:,.0f} env steps/s, pure "
              f"physics {r['physics_env_steps_per_s']:,.0f} env steps/s ({args.substeps} substeps), "
              f"ratio {r['ratio_to_physics']:.3f}; "
              + {True: "both measured on one machine", False: "measured on two machines (the "
                 "standard is one: rerun the physics on the training's machine)",
                 None: "machine not recorded"}[r["same_machine"]])
    if args.out:
        Path(args.out).write_text(json.dumps({"physics_meta": pm, "rows": res}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
