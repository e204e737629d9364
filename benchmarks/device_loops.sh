#!/bin/bash
# The solver-loop comparison in one device call (carry .whl): the same groups' pure physics with
# MJX's Newton while_loop and with its static-length stand-in (EnvConfig.newton_loop "fixed"),
# one after the other on one machine, each group timed again alone after the compiles, then
# both side by side (compare_physref.py; $OUT/res/loops.md):
#
#   bash benchmarks/device_loops.sh
#
# LOOP_GROUPS (default osc:Sawyer_lift,IIWA_door,Jaco_wipe, one scene per task), LOOP_BATCH
# (default 2049: 683 worlds per group, as multi_osc's at 8196), T_LOOP (seconds per variant,
# default 280), LOOP_VARIANTS (default "while fixed"), LOOP_ARGS (more bench_env flags for all).
set -u
cd "$(dirname "$0")/.."
G=${LOOP_GROUPS:-osc:Sawyer_lift,IIWA_door,Jaco_wipe}
B=${LOOP_BATCH:-2049}
RES=${OUT:-/tmp/out}/res
files=()
for v in ${LOOP_VARIANTS:-while fixed}; do
    ENV_ARGS="--groups $G --batch $B --newton-loop $v --retime-groups ${LOOP_ARGS:-}" \
        PHYSREF_TAG="_$v" T_PHYSREF="${T_LOOP:-280}" bash benchmarks/device_run.sh physref > /dev/null
    grep -A3 "== physref_$v" "$RES/suite.log" | tail -4
    [ -f "$RES/physref_$v.json" ] && files+=("$RES/physref_$v.json")
done
[ ${#files[@]} -gt 0 ] && PYTHONPATH=/tmp/site:$PWD/src python3 benchmarks/compare_physref.py \
    "${files[@]}" --out "$RES/loops.md"
