#!/bin/bash
# The GPU benchmarks still missing from BENCHMARKS.md, in priority order, in one command:
#
#   bash benchmarks/gpu_suite.sh [OUTDIR] [STAGE ...]      (DRY=1 prints the commands only)
#
# Stages (default: all, in this order), each under its own time limit (seconds, env vars):
#   physics  bench_physics.py, all 12 task scenes at 1024/4096/16384 worlds, solver caps 8 / 8, no
#            contact cap (the envs' 32: PHYS_ARGS="--max-contact-points 32")        (T_PHYS=900)
#   env      bench_env.py, 12 groups (multi_osc), 8196 worlds (12 x 683, the trainer's split)  (T_ENV=420; session 18, H100: 350 s cold)
#   train    bench_train.py, multi_osc at 8196 worlds (12 x 683), 1 timed iteration (55 s each on an
#            H100), then one phase by phase, then the policy alone; then, where the env stage ran
#            in OUTDIR (or ENV_REF gave it), physics_ratio.py against its physics rollout
#            (T_TRAIN=540; session 19, H100: 433 s cold without the policy-alone timing)
#   physref  bench_env.py --physics-only: the env stage's physics bound alone (the 12 groups' scenes at
#            683 worlds, random ctrl), then physics_ratio.py for a train stage in OUTDIR: the training
#            ratio's baseline on the same machine in about half the env stage's time (not in the
#            default set; PHYSREF_TAG=_x writes physref_x.* and skips the ratio, for variants
#            through ENV_ARGS, e.g. "--newton-loop fixed")                         (T_PHYSREF=360)
#   trainphys bench_physics.py on the 12 scenes at 683 worlds (a group's share), the envs' contact
#            cap, then physics_ratio.py: train's throughput / pure physics       (T_TRAINPHYS=540)
#   eval     bench_eval.py, multi_osc, 1000 episodes per scene of 100 steps              (T_EVAL=540; 250 s cold was too short)
#   lift     sawyer_lift_osc training with --run.time-limit-s $LIFT_S (default 440)      (T_LIFT=560)
#   multi    multi_osc training at 8196 worlds with --run.time-limit-s $MULTI_S (default
#            T_MULTI - 120), 50-step episodes (session 21, H100: compile 101 s with the train
#            stage's cache, 44 s an iteration of 32 steps, 9 iterations in 470 s; session 22:
#            compile 257 s cold, 4 iterations), a metrics row (success per robot x task) every
#            iteration, then the final checkpoint and a 240-episode evaluation, whose time the
#            limit now keeps free (its background compile: few iterations fit a cold machine;
#            MULTI_ARGS="--run.eval-episodes 0" trains instead); the run's metrics.csv, config and
#            eval_summary.json land in multi_run/; MULTI_ARGS adds overrides (not in the default
#            set)                                                                  (T_MULTI=585)
#   compile  bench_train.py --iterations 0 (multi_osc, 8196 worlds: the training's programs compiled,
#            nothing run) once per XLA flag variant in COMPILE_VARIANTS (default "default
#            autotune0"; also par1: --xla_gpu_force_compilation_parallelism=1, ptxas0:
#            --xla_gpu_disable_gpuasm_optimizations=true), each cold (its own empty compile
#            cache), each under T_COMPILE_EACH (default 270) s; bench_compile_<variant>.json/.md
#            (compile s, CPU s, cores busy) (not in the default set)
#   flags    diag_xla_flags.py: XLA flag variants vs compile time and speed (not in the default set) (T_FLAGS=570)
#   streams  diag_streams.py: 3 groups' physics (683 worlds each) one after the other vs on several
#            GPU streams (compute_on "gpu_stream:i"), each variant in its own process; STREAMS_ARGS
#            replaces the default flags (e.g. "--single", "--scenes ...") (not in the default set)
#                                                                                          (T_STREAMS=560)
#   profile  diag_profile.py: one group's physics rollout under jax.profiler, Sawyer_Lift and
#            IIWA_Door at 1 and 683 worlds: kernels per control step, their mean length, the GPU's
#            busy share, device-to-host copies; PROFILE_ARGS replaces the defaults (not in the
#            default set)                                                         (T_PROFILE=400)
#   fusion   diag_step_fusion.py: Jaco_Door's mjx.step with MJX's own elliptic-cone Hessian
#            (stock) vs mjx_solver's (fused), at 16384/4096/1024 worlds (not in the default set)
#                                                                                          (T_FUSION=500)
# Compiled programs go to JAX's persistent cache (JAX_COMPILATION_CACHE_DIR, default
# .cache/xla here): a stage run again on the same machine skips the compiles it finished.
# Extra flags: PHYS_ARGS (e.g. "--stage-barriers --max-contact-points 32"), PHYS_STEPS (timed scan
# length, default 25), PHYS_SCENES (default the 12 task scenes), ENV_ARGS (bench_env.py flags,
# e.g. "--stage-barriers"), TRAIN_ARGS (bench_train.py overrides, e.g. "--net.dtype bfloat16", with
# TRAIN_TAG a suffix for its output names, e.g. _bf16), FUSION_ARGS (diag_step_fusion.py flags in place of the default
# "--batches 16384 4096 1024 --variants stock fused --check-steps 2 --repeats 3"), FLAGS_ARGS (diag_xla_flags.py flags, e.g. "--scene Jaco_Door").
# Between machines: CACHE_IN=<tar> unpacks a cache packed by an earlier run before the stages;
# CACHE_OUT=<tar> packs the newest cache entries, up to CACHE_MB (default 15) MiB, after them
# (a device call's files come back at 16 MiB each; carry the tar to the next machine of the same
# card and software: the cache keys hold the program, the device kind and the jax version).
# A stage killed at its limit keeps what it wrote (bench_physics writes after every scene).
# Tracing and compiling take most of a stage's time (BENCHMARKS.md): give physics and env >= 540 s.
# Results land in OUTDIR (default benchmarks/results/gpu_<UTC date>), with one log per stage.
set -u
OUT_DIR=${1:-benchmarks/results/gpu_$(date -u +%Y%m%d)}
shift || true
STAGES=${*:-physics env train eval lift}
mkdir -p "$OUT_DIR"
export PYTHONUNBUFFERED=1
export JAX_COMPILATION_CACHE_DIR=${JAX_COMPILATION_CACHE_DIR:-$PWD/.cache/xla}
run() {  # run NAME LIMIT CMD...
    local name=$1 limit=$2; shift 2
    echo "== $name (limit ${limit} s): $*" | tee -a "$OUT_DIR/suite.log"
    [ -n "${DRY:-}" ] && return 0
    local t0=$SECONDS
    timeout "$limit" "$@" > "$OUT_DIR/$name.log" 2>&1
    local rc=$?
    echo "   rc $rc after $((SECONDS - t0)) s; tail:" | tee -a "$OUT_DIR/suite.log"
    grep -v -i -E "warp|deprecat" "$OUT_DIR/$name.log" | tail -8 | tee -a "$OUT_DIR/suite.log"
}
PY=${PY:-python3}
if [ -n "${CACHE_IN:-}" ] && [ -f "$CACHE_IN" ]; then
    mkdir -p "$JAX_COMPILATION_CACHE_DIR"
    tar -C "$JAX_COMPILATION_CACHE_DIR" -xf "$CACHE_IN" \
        && echo "cache: unpacked $(tar -tf "$CACHE_IN" | wc -l) entries from $CACHE_IN" | tee -a "$OUT_DIR/suite.log"
fi
pack_cache() {  # the newest entries that fit CACHE_MB
    [ -z "${CACHE_OUT:-}" ] || [ -n "${DRY:-}" ] || [ ! -d "$JAX_COMPILATION_CACHE_DIR" ] && return 0
    local list; list=$(mktemp)
    (cd "$JAX_COMPILATION_CACHE_DIR" && ls -t | while read -r f; do
        [ -f "$f" ] && echo "$(stat -c %s "$f") $f"; done \
        | awk -v max=$(( ${CACHE_MB:-15} * 1024 * 1024 )) '{s += $1; if (s <= max) print $2}') > "$list"
    tar -C "$JAX_COMPILATION_CACHE_DIR" -cf "$CACHE_OUT" -T "$list" \
        && echo "cache: packed $(wc -l < "$list") of $(ls "$JAX_COMPILATION_CACHE_DIR" | wc -l) entries into $CACHE_OUT" | tee -a "$OUT_DIR/suite.log"
    rm -f "$list"
}
trap pack_cache EXIT
train_ratios() {  # bench_train$1.json against each physics bound in OUT_DIR (env stage, physref stage)
    local tr="$OUT_DIR/bench_train$1.json" ref
    [ -f "$tr" ] || return 0
    for ref in bench_env physref; do
        [ -f "$OUT_DIR/$ref.json" ] && $PY benchmarks/physics_ratio.py --train "$tr" \
            --physics "$OUT_DIR/$ref.json" --out "$OUT_DIR/train_ratio_${ref#bench_}$1.json" | tee -a "$OUT_DIR/suite.log"
    done
    return 0
}
for s in $STAGES; do
    case $s in
    physics) run physics "${T_PHYS:-900}" $PY benchmarks/bench_physics.py --batches 1024 4096 16384 --steps "${PHYS_STEPS:-25}" --compile-threads 16 ${PHYS_ARGS:-} \
                 --c-steps 1000 --out "$OUT_DIR/physics" \
                 --scenes ${PHYS_SCENES:-Jaco_Lift Jaco_Door Jaco_Wipe IIWA_Lift IIWA_Door IIWA_Wipe \
                 Kinova3_Lift Kinova3_Door Kinova3_Wipe Sawyer_Lift Sawyer_Door Sawyer_Wipe} ;;
    env)     run env "${T_ENV:-420}" $PY benchmarks/bench_env.py --batch 8196 --steps 20 ${ENV_ARGS:-} --out "$OUT_DIR/bench_env" ;;
    train)   run "train${TRAIN_TAG:-}" "${T_TRAIN:-540}" $PY benchmarks/bench_train.py --exp multi_osc --num-envs 8196 \
                 --iterations 1 ${TRAIN_ARGS:-} --out "$OUT_DIR/bench_train${TRAIN_TAG:-}"
             train_ratios "${TRAIN_TAG:-}" ;;
    physref) run "physref${PHYSREF_TAG:-}" "${T_PHYSREF:-360}" $PY benchmarks/bench_env.py --batch 8196 --steps 20 \
                 --physics-only ${ENV_ARGS:-} --out "$OUT_DIR/physref${PHYSREF_TAG:-}"
             [ -z "${PHYSREF_TAG:-}" ] && train_ratios "${TRAIN_TAG:-}" ;;
    trainphys) run trainphys "${T_TRAINPHYS:-540}" $PY benchmarks/bench_physics.py --batches 683 --steps 25 \
                 --compile-threads 16 --max-contact-points 32 --c-steps 200 --out "$OUT_DIR/physics_groups" \
                 --scenes Jaco_Lift Jaco_Door Jaco_Wipe IIWA_Lift IIWA_Door IIWA_Wipe \
                 Kinova3_Lift Kinova3_Door Kinova3_Wipe Sawyer_Lift Sawyer_Door Sawyer_Wipe
             [ -f "$OUT_DIR/bench_train.json" ] && $PY benchmarks/physics_ratio.py --train "$OUT_DIR/bench_train.json" \
                 --physics "$OUT_DIR/physics_groups.json" --out "$OUT_DIR/train_ratio.json" | tee -a "$OUT_DIR/suite.log" ;;
    eval)    run eval "${T_EVAL:-540}" $PY benchmarks/bench_eval.py --exp multi_osc --episodes 1000 \
                 --episode-length 100 --out "$OUT_DIR/bench_eval" ;;
    lift)    run lift "${T_LIFT:-560}" $PY -m manimorph_jax.train --exp sawyer_lift_osc --name gpu_suite \
                 --run.out-dir "$OUT_DIR/runs" --run.tensorboard false --run.time-limit-s "${LIFT_S:-440}" \
                 --run.eval-episodes 64 --run.log-every 5 --run.checkpoint-every 20 --ppo.num-envs 4096 \
                 --ppo.unroll-length 16 --ppo.num-timesteps 400000000 --ppo.lr-schedule constant \
                 --env.episode-length 200 ;;
    multi)   # The run's directory stays on the machine (its checkpoints nest deeper than a device
             # call returns); its metrics, config and evaluation are copied into multi_run/.
             T_MULTI=${T_MULTI:-585}
             MULTI_RUNS=${MULTI_RUNS:-$(mktemp -d /tmp/gpu_suite_runs.XXXX)}
             run multi "$T_MULTI" $PY -m manimorph_jax.train --exp multi_osc --name gpu_suite \
                 --run.out-dir "$MULTI_RUNS" --run.tensorboard false \
                 --run.time-limit-s "${MULTI_S:-$((T_MULTI - 120))}" \
                 --run.log-every 1 --run.checkpoint-every 1000 --ppo.num-envs 8196 \
                 --env.episode-length 50 ${MULTI_ARGS:-}
             if [ -z "${DRY:-}" ]; then
                 mkdir -p "$OUT_DIR/multi_run"
                 cp "$MULTI_RUNS"/multi_osc/gpu_suite/*.json "$MULTI_RUNS"/multi_osc/gpu_suite/*.csv \
                     "$OUT_DIR/multi_run/" 2>/dev/null
                 ls "$OUT_DIR/multi_run" | tr '\n' ' ' | sed 's/^/   multi_run: /' | tee -a "$OUT_DIR/suite.log"
                 echo | tee -a "$OUT_DIR/suite.log"
             fi ;;
    fusion)  run fusion "${T_FUSION:-500}" $PY benchmarks/diag_step_fusion.py --scene Jaco_Door \
                 ${FUSION_ARGS:---batches 16384 4096 1024 --variants stock fused --check-steps 2 --repeats 3} \
                 --out "$OUT_DIR/step_fusion.json" ;;
    streams) run streams "${T_STREAMS:-560}" $PY benchmarks/diag_streams.py ${STREAMS_ARGS:-} --timeout 200 \
                 --out "$OUT_DIR/streams" ;;
    profile) run profile "${T_PROFILE:-400}" $PY benchmarks/diag_profile.py ${PROFILE_ARGS:-} \
                 --out "$OUT_DIR/profile" ;;
    compile) for v in ${COMPILE_VARIANTS:-default autotune0}; do
                 case $v in
                 default)   f="" ;;
                 autotune0) f="--xla_gpu_autotune_level=0" ;;
                 par1)      f="--xla_gpu_force_compilation_parallelism=1" ;;
                 ptxas0)    f="--xla_gpu_disable_gpuasm_optimizations=true" ;;
                 *) echo "unknown compile variant '$v'; valid: default autotune0 par1 ptxas0" >&2; exit 2 ;;
                 esac
                 cold=$(mktemp -d)
                 # (no padding space: XLA reads an XLA_FLAGS that does not start with -- as a file name)
                 XLA_FLAGS=$(echo ${XLA_FLAGS:-} $f) JAX_COMPILATION_CACHE_DIR=$cold run "compile_$v" "${T_COMPILE_EACH:-270}" \
                     $PY benchmarks/bench_train.py --exp multi_osc --num-envs 8196 --iterations 0 \
                     ${TRAIN_ARGS:-} --out "$OUT_DIR/bench_compile_$v"
                 rm -rf "$cold"
             done ;;
    flags)   run flags "${T_FLAGS:-570}" $PY benchmarks/diag_xla_flags.py ${FLAGS_ARGS:-} --out "$OUT_DIR/xla_flags" ;;
    *) echo "unknown stage '$s'; valid: physics env physref train trainphys eval lift multi compile flags streams profile fusion" >&2; exit 2 ;;
    esac
done
