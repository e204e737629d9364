# manimorph_jax: every target bootstraps the environment it needs.
#   make train [EXP=smoke] [ARGS="--ppo.num-envs 64"] [RESUME=runs/<exp>/<run>] [DEVICES=all|N]
#   make test
#   make export CKPT=runs/<exp>/<run> [OUT=policy.pt] [GROUP=Robot:task:control]
#   make robosuite-eval [POLICY=policy.pt] [EPISODES=20] [ARGS="--seed 1 --stochastic"]
#   make eval CKPT=<run dir> [EPISODES=N] | eval-generalize CKPT=... | plots RUNS="..." |
#   make video [CKPT=...] [ROBOT=Sawyer TASK=lift] | report RUNS="..."   (docs/EVALUATION.md)
SHELL := /bin/bash
PYTHON ?= python3
ROBOSUITE_PYTHON ?= python3.11
VENV := .venv
RS_VENV := .venv-robosuite
PY := $(VENV)/bin/python
RS_PY := $(RS_VENV)/bin/python
EXP ?= smoke
ARGS ?=
RESUME ?=
# DEVICES=all (every visible GPU, the default) or a count: the worlds are sharded over them.
DEVICES ?=
ROBOTS ?=
CKPT ?=
OUT ?=
GROUP ?=
POLICY ?= policy.pt
EPISODES ?=
RUNS ?=
ROBOT ?= Sawyer
TASK ?= lift
TASKS ?=
# A persistent XLA cache outside the repo makes repeated runs on one machine cheap.
export JAX_COMPILATION_CACHE_DIR ?= $(HOME)/.cache/manimorph_jax/jax
export MANIMORPH_ROBOSUITE_PYTHON := $(abspath $(RS_PY))
export PYTHONUNBUFFERED := 1
# MJX on CPU with jaxlib 0.10 needs XLA_FLAGS=--xla_cpu_use_fusion_emitters=false (a 7-joint
# arm's mjx.step: 10-20 s without it, about 3 ms with); newer jaxlib rejects the flag. The entry
# points add it themselves where it exists (manimorph_jax/xla_env.py).

.PHONY: help venv venv-robosuite venvs test train export robosuite-eval eval eval-generalize plots video report bench-eval gl-libs assets bench-physics bench-env bench-nets bench-train clean

help:
	@echo "make train EXP=<name> [ARGS=...] [RESUME=<run dir>] [DEVICES=all|N]  train (default EXP=smoke, CPU-sized)"
	@echo "make test                                            run the test suite (CPU)"
	@echo "make export CKPT=<run dir> [OUT=policy.pt] [GROUP=R:T:C]   Torch export (docs/EXPORT.md)"
	@echo "make robosuite-eval [POLICY=policy.pt] [EPISODES=20]      success rate in robosuite itself"
	@echo "make eval CKPT=<run dir> [EPISODES=N]                 per robot x task success (CI), return; Table I"
	@echo "make eval-generalize CKPT=<run dir>                   Lift objects x density/friction/scale grid"
	@echo "make plots RUNS=\"<run dir> ...\"  |  make report RUNS=\"...\"   learning curves / Table I mean +- std"
	@echo "make video [CKPT=<run dir>] [ROBOT=Sawyer] [TASK=lift]  rollout video (scripted policy without CKPT)"
	@echo "make assets [ROBOTS=...] [TASKS=...]                 re-export robosuite scenes into assets/"
	@echo "make bench-physics | bench-env | bench-nets | bench-train   GPU benchmarks (BENCHMARKS.md)"

$(VENV)/.stamp: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -e ".[dev,export,warp]"
	touch $@

$(RS_VENV)/.stamp: tools/requirements-robosuite.txt
	$(ROBOSUITE_PYTHON) -m venv $(RS_VENV)
	$(RS_VENV)/bin/pip install -q --upgrade pip
	$(RS_VENV)/bin/pip install -q -r tools/requirements-robosuite.txt
	touch $@

venv: $(VENV)/.stamp
venv-robosuite: $(RS_VENV)/.stamp
# Both at once where both are missing (pip mostly waits on downloads and unpacking: a fresh
# 2-core machine built them in 1:57 at once against about 3:10 one after the other).
venvs:
	@$(MAKE) --no-print-directory -j2 $(VENV)/.stamp $(RS_VENV)/.stamp

# Two pytest workers (the suite is bound by single-threaded XLA compiles); whole files per
# worker so that module fixtures still compile once, packed by tests/conftest.py into one
# xdist group per worker of about equal expected time (--dist loadgroup; with --dist loadfile
# xdist hands files out by test count). PYTEST_ARGS="-k ..." narrows it.
PYTEST_ARGS ?= -n 2 --dist loadgroup --durations=15
# pytest's exit code 5 (no tests collected) must fail, not pass silently.
test: venvs gl-libs
	@start=$$(date +%s); \
	$(PY) -m pytest $(PYTEST_ARGS); rc=$$?; \
	echo "make test: pytest exit $$rc after $$(( $$(date +%s) - start )) s"; \
	if [ $$rc -eq 5 ]; then echo "make test: no tests were collected"; exit 1; fi; \
	exit $$rc

train: $(VENV)/.stamp
	$(PY) -m manimorph_jax.train $(if $(RESUME),--resume $(RESUME),--exp $(EXP)) \
	  $(if $(DEVICES),--run.num-devices $(if $(filter all,$(DEVICES)),0,$(DEVICES))) $(ARGS)

# A checkpoint -> policy.pt (torch.export program), policy.state_dict.pt, policy.json.
export: $(VENV)/.stamp
	@if [ -z "$(CKPT)" ]; then echo "make export: give CKPT=runs/<exp>/<run> (or <run>/checkpoints/<step>)"; exit 2; fi
	$(PY) -m manimorph_jax.export --ckpt $(CKPT) --out $(or $(OUT),policy.pt) $(if $(GROUP),--group $(GROUP))

# The exported policy in robosuite itself (robosuite venv + CPU torch, no jax).
robosuite-eval: $(RS_VENV)/.stamp
	$(RS_PY) examples/robosuite_adapter.py --policy $(POLICY) --episodes $(or $(EPISODES),20) $(ARGS)

# Offscreen OpenGL for rendering (Mesa's EGL on a CPU machine; the GPU machine has NVIDIA's).
gl-libs:
	@ldconfig -p | grep -q -E 'libEGL_(mesa|nvidia)|libOSMesa' || { echo "installing Mesa EGL (apt-get)"; \
	  apt-get install -y -q --no-install-recommends libegl1 libegl-mesa0 libgl1-mesa-dri; }

eval: $(VENV)/.stamp
	@test -n "$(CKPT)" || { echo "make eval: give CKPT=<run dir or checkpoint step dir>"; exit 2; }
	$(PY) -m manimorph_jax.evaluate $(CKPT) $(if $(EPISODES),--episodes $(EPISODES)) $(ARGS)

eval-generalize: $(VENV)/.stamp
	@test -n "$(CKPT)" || { echo "make eval-generalize: give CKPT=<run dir or checkpoint step dir>"; exit 2; }
	$(PY) -m manimorph_jax.generalize $(CKPT) $(if $(EPISODES),--episodes $(EPISODES)) $(ARGS)

plots: $(VENV)/.stamp
	@test -n "$(RUNS)" || { echo 'make plots: give RUNS="<run dir> ..."'; exit 2; }
	$(PY) -m manimorph_jax.plots $(RUNS) $(if $(OUT),--out $(OUT)) $(ARGS)

video: $(VENV)/.stamp gl-libs
	$(PY) -m manimorph_jax.render $(if $(CKPT),$(CKPT),--policy scripted) --robot $(ROBOT) --task $(TASK) $(if $(OUT),--out $(OUT)) $(ARGS)

report: $(VENV)/.stamp
	@test -n "$(RUNS)" || { echo 'make report: give RUNS="<run dir> ..."'; exit 2; }
	$(PY) -m manimorph_jax.report $(RUNS) $(if $(OUT),--out $(OUT)) $(ARGS)

bench-eval: $(VENV)/.stamp
	$(PY) benchmarks/bench_eval.py $(ARGS)

assets: $(RS_VENV)/.stamp
	$(RS_PY) tools/export_assets.py $(if $(ROBOTS),--robots $(ROBOTS)) $(if $(TASKS),--tasks $(TASKS)) --out assets

bench-physics: $(VENV)/.stamp
	$(PY) benchmarks/bench_physics.py $(ARGS)

bench-env: $(VENV)/.stamp
	$(PY) benchmarks/bench_env.py $(ARGS)

bench-nets: $(VENV)/.stamp
	$(PY) benchmarks/bench_networks.py $(ARGS)

bench-train: $(VENV)/.stamp
	$(PY) benchmarks/bench_train.py $(ARGS)

clean:
	rm -rf $(VENV) $(RS_VENV) .pytest_cache
