"""Session 18's CPU records: one group's env rollout (bench_env's program, 4 worlds, one env step
of 25 substeps, caps 8 / 8): StableHLO ops, trace+lower and XLA compile time, one line per group.
Imported by step_reset_share.py and compact_quat_compile.py after they patch what they compare."""
import re
import sys
import time

sys.path.insert(0, "benchmarks")
import bench_env  # noqa: E402


def measure(variant: str, groups: list[str]) -> None:
    for group in groups:
        t = time.time()
        fn, args = bench_env.group_programs(group, 4, 1, 25, 8, 8, 0)[("env", group)]
        low = fn.lower(*args)
        ops = len(re.findall(r"= \"?stablehlo\.", low.as_text()))
        t1 = time.time()
        low.compile()
        t2 = time.time()
        print(f"{variant:8s} {group:18s} StableHLO ops {ops:6d}  trace+lower {t1 - t:5.1f} s  "
              f"compile {t2 - t1:5.1f} s", flush=True)
