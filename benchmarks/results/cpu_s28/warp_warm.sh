#!/bin/bash
# Does warp_warm.py leave nothing for the env to compile? On the CPU (Warp's CPU kernels, one .o
# per module): warm Sawyer Lift and IIWA Door at 4 worlds (2 each) into an empty kernel cache,
# then run bench_env on the same groups at 4 worlds (expect no new module), then at 8 (4 each).
#   bash benchmarks/results/cpu_s28/warp_warm.sh > benchmarks/results/cpu_s28/warp_warm.log 2>&1
set -u
export WARP_CACHE_PATH=$(mktemp -d) JAX_COMPILATION_CACHE_DIR=
PY=${PY:-.venv/bin/python}
G=osc:Sawyer_lift,IIWA_door
count() { find "$WARP_CACHE_PATH" -name "*.o" | sort > "$WARP_CACHE_PATH/$1.txt"; echo "$1: $(wc -l < "$WARP_CACHE_PATH/$1.txt") modules in the cache"; }
t0=$SECONDS; $PY benchmarks/warp_warm.py --groups $G --batch 4 | grep "^warp_warm"; echo "warm: $((SECONDS - t0)) s"
count warm
for b in 4 8; do
    t0=$SECONDS
    $PY benchmarks/bench_env.py --impl warp --workers 0 --groups $G --batch $b --steps 2 --substeps 5 \
        --out "$WARP_CACHE_PATH/bench_$b" 2>&1 | grep -e "^compiled" -e "^env steps"
    echo "bench_env at $b worlds: $((SECONDS - t0)) s"
    count "env$b"
    diff "$WARP_CACHE_PATH/warm.txt" "$WARP_CACHE_PATH/env$b.txt" > /dev/null && echo "env at $b worlds: no module compiled" \
        || echo "env at $b worlds: compiled $(comm -13 "$WARP_CACHE_PATH/warm.txt" "$WARP_CACHE_PATH/env$b.txt" | xargs -n1 basename | tr '\n' ' ')"
done
rm -rf "$WARP_CACHE_PATH"
