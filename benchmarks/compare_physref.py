"""Two or more bench_env physics records side by side (e.g. the Newton loop's variants from
benchmarks/device_loops.sh): per group the physics rate and the time per substep, then the
whole set's rate and its physics-rollout compile.

    python benchmarks/compare_physref.py A.json B.json [...] [--out table.md]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys


def _load(path: str) -> dict:
    try:
        rec = json.loads(pathlib.Path(path).read_text())
    except (OSError, ValueError) as e:
        raise SystemExit(f"error: cannot read bench_env record {path}: {e}") from None
    if "physics" not in rec or "per_group" not in rec:
        raise SystemExit(f"error: {path} is not a bench_env record with per-group physics "
                         f"(run bench_env.py with trace workers)")
    return rec


def _rate(group: dict | None) -> tuple[float | None, bool]:
    """(physics env steps/s, whether timed while others compiled): the --retime-groups figure
    where there is one."""
    if group is None:
        return None, False
    again = (group.get("after_compile") or {}).get("physics_steps_per_s")
    if again:
        return again, False
    return group.get("physics_steps_per_s"), bool(group.get("timed_during_compile"))


def _label(rec: dict, path: str) -> str:
    return (f"{pathlib.Path(path).stem} (newton {rec.get('newton_loop', 'while')}, "
            f"ls {rec.get('ls_loop', 'scan')})")


def table(paths: list[str]) -> str:
    recs = [_load(p) for p in paths]
    machines = {r.get("machine") for r in recs}
    head = ["group", "worlds"] + [f"{_label(r, p)}: env steps/s, ms per substep"
                                   for r, p in zip(recs, paths)]
    if len(recs) > 1:
        head.append(f"rate, {pathlib.Path(paths[-1]).stem} / {pathlib.Path(paths[0]).stem}")
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    by_group = [{g["group"]: g for g in r["per_group"]} for r in recs]
    for name in by_group[0]:
        gs = [b.get(name) for b in by_group]
        cells = [name, str(gs[0]["batch"])]
        rates = [_rate(g) for g in gs]
        for g, r, (rate, during) in zip(gs, recs, rates):
            if not rate:
                cells.append("-")
                continue
            ms = 1e3 * g["batch"] / rate / r["substeps"]
            cells.append(f"{rate:,.0f}, {ms:.2f}" + (" *" if during else ""))
        if len(recs) > 1:
            (a, _), (b, _) = rates[0], rates[-1]
            cells.append(f"{b / a:.2f}" if a and b else "-")
        rows.append("| " + " | ".join(cells) + " |")
    total = ["all groups, back to back", str(recs[0]["batch"])]
    for r in recs:
        ph = r["physics"]
        total.append(f"{ph['physics_steps_per_s']:,.0f} (compile {ph.get('compile_rollout_s', 0):.1f} s)")
    if len(recs) > 1:
        total.append(f"{recs[-1]['physics']['physics_steps_per_s'] / recs[0]['physics']['physics_steps_per_s']:.2f}")
    rows.append("| " + " | ".join(total) + " |")
    notes = [f"devices: {', '.join(sorted({r.get('device', '?') for r in recs}))}; "
             f"{'one machine' if len(machines) == 1 and None not in machines else 'machines: ' + ', '.join(map(str, machines))}"
             "; * timed while other groups still compiled on the host"]
    return "\n".join(rows + [""] + notes) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("records", nargs="+", help="bench_env JSON records (physics-only or full)")
    p.add_argument("--out", default=None, help="also write the table here")
    args = p.parse_args(argv)
    text = table(args.records)
    print(text, end="")
    if args.out:
        pathlib.Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
