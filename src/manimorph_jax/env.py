"""Single-group environment: one (robot, task, control) scene, pure reset/step.

    env = Env(scene, task, EnvConfig(control="osc"))
    state = env.reset(key)                    # one world; jax.vmap(env.reset) for a batch
    state = env.step(state, action)           # action: [N_MAX, A_SLOT] in the padded node layout

A step is robosuite's env.step(): the controller's goal is set from the action once, then
`n_substeps` physics substeps of 2 ms run with the torques recomputed from the state at every
substep (controllers.control_step), then the task updates its state and the reward terms,
success and termination are read from the resulting data (like robosuite, without an extra
forward pass: kinematics are those of the last substep). Worlds that terminate, reach the
horizon or go non-finite (NaN guard) are reset inside `step`; the returned State then holds the
new episode's first observation, and `info["final_obs"]` the finished episode's last one.

`step(state, action, fresh)` takes the reset state from `fresh` (a reset drawn beforehand, e.g.
by the trainer's separately compiled reset program once per rollout: ppo's reset pool) instead
of computing one inside the step: the same result where `fresh` is the reset `step` would draw,
and a step program without a copy of the reset (29-36 % of one group's env step: BENCHMARKS.md,
session 20). A step is `advance` (everything up to the auto-reset) then `finish` (the reset's
picks). `batch_step` without `fresh` (MultiEnv.step's) computes a group's resets only on the
steps where one of its worlds ends (a batch-level lax.cond), instead of one for every world at
every step as Env.step under a vmap does, with the same result.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax import graph as graph_lib
from manimorph_jax import warp_physics
from manimorph_jax.layout import A_SLOT, GRIPPER_SLOT, JOINT_SLOT, N_MAX, ROBOTS, TASKS, Obs
from manimorph_jax.mjx_solver import LS_LOOPS, NEWTON_LOOPS

SOLVER_CAPS = (8, 8)
"""Default (Newton, line-search) iteration caps of the constraint solver in the envs.

The scenes keep MuJoCo's 50 / 50 from robosuite. On them C MuJoCo itself needs 1.0-1.8 Newton
iterations per step on average and at most 7 (line search: 2-5 evaluations per iteration,
at most 29; diag_mjx_stages.py's C counter, 300 steps per scene). Under vmap MJX's line
search runs every one of its iterations and the Newton loop runs to the slowest
world, so 50 / 50 costs a batch many times what the worlds need. At 8 / 8 the scripted Sawyer
Lift grasp lifts the cube at the same steps as at 50 / 50 (27-38, returns within 0.6), and the
reaching trajectories of tests/test_env.py are unchanged to 1e-3 mm; at 4 / 4 the grasp
already differs (lift 10 steps earlier, returns 40 % lower).
"""

SOLVER_TOLERANCE = 1e-6
"""Default tolerance of the constraint solver in the envs (EnvConfig.solver_tolerance).

The scenes keep MuJoCo's 1e-8 from robosuite, a float64 figure: MJX's Newton loop stops when
the rescaled gradient or the last iteration's improvement falls below it, and in float32 the
gradient after a converged Newton step stays above 1e-8 (below 1e-6 in most substeps: the
counts below). Every substep then runs a
second Newton iteration (Hessian, factorisation and a line search that finds no lower cost,
often to its cap) that changes nothing. At 1e-6, 81 % of the substeps of a Sawyer Lift OSC run
stop after the first iteration instead of 0.3 % (16 worlds x 521 substeps; IIWA Door 72 %, Jaco
Wipe 96 %, against 0 %: benchmarks/diag_solver_iters.py), the scripted
Sawyer Lift grasp lifts the cube in the same 16 of 16 worlds with returns within 0.3 (37.65
against 37.87), and its trajectories move less from 1e-8's than a rounding-only change does
(MJX's own Hessian instead of mjx_solver's: largest qpos difference 3.8e-5 against 7.6e-5
after 15 steps; BENCHMARKS.md, session 16).
"""


CONTACT_CAP = 32
"""Default contact cap of the envs (EnvConfig.max_contact_points; scenes.with_contact_cap).

MJX gives every contact each geom pair could make a constraint-row slot, touching or not
(Lift 44-64, Door 96-140, Wipe 32-41 slots), and the solver pays for every slot. With the cap,
MJX keeps the `CONTACT_CAP` most penetrating contacts: physics is unchanged, to float rounding
(the dropped slots are inactive rows), while no more touch at once. The most seen touching at once: 20 (MJX, Sawyer's scripted Lift grasp), 16 (Door
handle pressed); C MuJoCo's grasp 14-25 (BENCHMARKS.md, session 7). H100, 16384 worlds
(session 9): Jaco_Door 432k physics steps/s without a cap, 919k at 32, 1.07M at 24; Jaco_Lift
743k without, 1.07M at 24. A world whose contacts fill every slot is counted by the metric
"env/contact_cap_full" (the cap may then have dropped a contact).
"""


@dataclasses.dataclass(frozen=True, kw_only=True)
class EnvConfig:
    """Env settings.

    Attributes:
      control: "osc" (OSC_POSE) or "jnt" (JOINT_VELOCITY).
      n_substeps: physics substeps per control step (robosuite: 25 x 2 ms = 20 Hz).
      horizon: control steps per episode; None takes the task's (500).
      init_noise: std of robosuite's gaussian arm-pose noise at reset (rad).
      randomize_model: re-sample the task's model fields at every reset, as robosuite does
        (Lift: cube half-sizes U[0.020, 0.022] with mass/inertia; Door: door placement). Each
        world then carries its own copy of those fields (State.info["model"]); tasks and
        objects without such a sampler (Wipe, Lift's ball and cylinder) ignore it.
      solver_iterations, ls_iterations: the constraint solver's Newton and line-search
        iteration caps (default SOLVER_CAPS, 8 and 8; None keeps the scene's exported 50 and 50).
        Vmapped worlds run the Newton loop until the slowest world of the batch stops, and MJX's
        line search executes all of its iterations under vmap, so the caps bound the batched
        step's cost (see SOLVER_CAPS and BENCHMARKS.md).
      solver_tolerance: the solver's tolerance (default SOLVER_TOLERANCE, 1e-6; None keeps the
        scene's exported 1e-8, which float32 never reaches: see SOLVER_TOLERANCE).
      ls_loop: the solver's line-search loop: "scan" (MJX's, the default: under vmap every
        line-search step runs for every world) or "while" (a while_loop, the batch's largest
        count of steps; the same arithmetic: mjx_solver.linesearch_loop).
      newton_loop: the solver's Newton loop: "while" (MJX's while_loop, the default: it stops
        when the batch's slowest world has converged) or "fixed" (solver_iterations steps of a
        static-length loop, converged worlds left as they are: the same values, and on a GPU no
        condition read back to the host per iteration: mjx_solver.newton_loop).
      stage_barriers: optimization barriers between the physics stages of every substep
        (controllers.physics_substep), so that XLA fuses no kernel across them. Off by default;
        on the H200 the fused vmapped mjx.step of the Door scenes ran 10-50x slower than its
        stages at some batch sizes (BENCHMARKS.md, session 7); whether the barriers remove that
        in the env is still to be measured (`bench_env.py --stage-barriers`).
      max_contact_points: MJX's contact cap (scenes.with_contact_cap): at most this many
        contacts per world, the most penetrating, instead of a slot for every contact each
        geom pair could make (Lift 44-64, Door 96-140, Wipe 32-41 slots, 3 constraint rows
        each). Default CONTACT_CAP (32); None: no cap, every slot. Under impl "warp": the
        batch's shared contact slots per world (naconmax = batch x this; None: the scene's
        slot count), the batch's contacts not capped per world.
      impl: MJX's implementation of the physics: "jax" (every stage traced into XLA, the
        default) or "warp" (MuJoCo Warp's kernels behind FFI calls; needs warp-lang; see
        manimorph_jax.warp_physics). Under "warp" the solver is Warp's own: ls_loop,
        newton_loop and stage_barriers keep their defaults.
      warp_graph_mode: under impl "warp" on a GPU, how MJX's Warp calls use CUDA graphs (one
        of warp_physics.GRAPH_MODES; None: warp_physics.GRAPH_MODE). Ignored on a CPU.
      warp_substep: under impl "warp", the substep (warp_physics.SUBSTEPS): "split" (default)
        runs mujoco_warp's step1, the controller on its state, then step2 (one pass of every
        stage; warp_physics.split_step); "forward" runs a constraint-free `mjx.forward` for the
        controller, then a whole `mjx.step` (the smooth stages twice). Same result.
    """

    control: str = "osc"
    n_substeps: int = 25
    horizon: int | None = None
    init_noise: float = ctl.INIT_NOISE
    randomize_model: bool = True
    solver_iterations: int | None = SOLVER_CAPS[0]
    ls_iterations: int | None = SOLVER_CAPS[1]
    solver_tolerance: float | None = SOLVER_TOLERANCE
    ls_loop: str = "scan"
    newton_loop: str = "while"
    stage_barriers: bool = False
    max_contact_points: int | None = CONTACT_CAP
    impl: str = "jax"
    warp_graph_mode: str | None = None
    warp_substep: str = "split"

    def __post_init__(self):
        if self.control not in ctl.CONTROLS:
            raise ValueError(f"unknown control {self.control!r}; valid: {', '.join(ctl.CONTROLS)}")
        if self.n_substeps < 1:
            raise ValueError(f"n_substeps must be >= 1, got {self.n_substeps}")
        if self.horizon is not None and self.horizon < 1:
            raise ValueError(f"horizon must be >= 1 or None, got {self.horizon}")
        for name in ("solver_iterations", "ls_iterations", "max_contact_points"):
            v = getattr(self, name)
            if v is not None and v < 1:
                raise ValueError(f"{name} must be >= 1 or None, got {v}")
        if self.solver_tolerance is not None and not self.solver_tolerance > 0:
            raise ValueError(f"solver_tolerance must be > 0 or None, got {self.solver_tolerance}")
        if self.ls_loop not in LS_LOOPS:
            raise ValueError(f"unknown ls_loop {self.ls_loop!r}; valid: {', '.join(LS_LOOPS)}")
        if self.ls_loop != "scan" and self.stage_barriers:
            raise ValueError("ls_loop 'while' and stage_barriers: choose one")
        if self.newton_loop not in NEWTON_LOOPS:
            raise ValueError(f"unknown newton_loop {self.newton_loop!r}; valid: "
                             f"{', '.join(NEWTON_LOOPS)}")
        if self.newton_loop != "while" and self.stage_barriers:
            raise ValueError("newton_loop 'fixed' and stage_barriers: choose one")
        if self.impl not in warp_physics.IMPLS:
            raise ValueError(f"unknown impl {self.impl!r}; valid: {', '.join(warp_physics.IMPLS)}")
        if self.warp_substep not in warp_physics.SUBSTEPS:
            raise ValueError(f"unknown warp_substep {self.warp_substep!r}; valid: "
                             f"{', '.join(warp_physics.SUBSTEPS)}")
        if self.warp_graph_mode is not None and self.warp_graph_mode not in warp_physics.GRAPH_MODES:
            raise ValueError(f"unknown warp_graph_mode {self.warp_graph_mode!r}; valid: "
                             f"{', '.join(warp_physics.GRAPH_MODES)}")
        if self.impl == "warp" and (self.ls_loop != "scan" or self.newton_loop != "while"
                                    or self.stage_barriers):
            raise ValueError("impl 'warp' runs Warp's own solver: ls_loop, newton_loop and "
                             "stage_barriers apply to impl 'jax' only")


@flax.struct.dataclass
class State:
    """Env state of one world (a leading [B] when batched).

    Attributes:
      data: mjx.Data.
      obs: Obs in the padded node layout.
      reward: [] float32.
      done: [] bool, termination (no bootstrap).
      truncation: [] bool, horizon reached (bootstrap from info["final_obs"]).
      metrics: "reward/<term>" raw task terms, "env/success", "env/nan_reset",
        "env/contact_cap_full" (Env.contact_cap_full, after the step's last substep).
      info: "steps" [] int32 steps in the current episode, "key" PRNG key for the next reset,
        "tstate" task state, "ctrl" controllers.ControllerState, "final_obs" Obs before an
        auto-reset (equals obs otherwise), "episode_return" [] running return, "model" the
        world's own mjx.Model fields (name -> array; empty without model randomisation).
    """

    data: mjx.Data
    obs: Obs
    reward: jax.Array
    done: jax.Array
    truncation: jax.Array
    metrics: dict[str, jax.Array]
    info: dict[str, Any]


class Env:
    """One (robot, task, control) group. Static; `reset` and `step` are pure and jit/vmap-able."""

    def __init__(self, scene: Any, task: Any, cfg: EnvConfig = EnvConfig(), *,
                 robot: str | None = None):
        """Binds a scene and a task.

        Args:
          scene: scenes.Scene, or any object with `mj_model` and `mjx_model` (tests use a
            small inline MJCF; then `robot` names its robosuite robot or a test gripper/init
            pose must be set by the scene: see controllers.ArmSpec.from_mj_model).
          task: the task object (manimorph_jax.tasks.make_task(...)).
          cfg: EnvConfig.
          robot: robot name when the scene has no `spec`.
        """
        self.scene = scene
        self.task = task
        self.cfg = cfg
        m = scene.mj_model
        sp = getattr(scene, "spec", None)
        if sp is not None and hasattr(sp, "arm_qpos_adr"):
            self.arm = ctl.ArmSpec.from_scene(scene)
            self.robot = sp.robot
            init_qpos = np.asarray(sp.init_qpos, np.float64)
        else:
            self.arm = getattr(scene, "arm_spec", None) or ctl.ArmSpec.from_mj_model(m, robot)
            self.robot = robot or "test"
            init_qpos = np.array(m.qpos0, np.float64)
        init_qpos[self.arm.arm_qpos] = self.arm.init_qpos
        if self.arm.grip_qpos.shape[0]:
            init_qpos[self.arm.grip_qpos] = self.arm.grip_init_qpos
        self._init_qpos = init_qpos
        from manimorph_jax.scenes import contact_slots, with_contact_cap

        self.batch = 1
        self._for_batch: dict[int, Env] = {1: self}  # shared by the copies (for_batch)
        if cfg.impl == "warp":
            self.mjx_model, self.free_model = warp_physics.put_models(m, {
                "iterations": cfg.solver_iterations, "ls_iterations": cfg.ls_iterations,
                "tolerance": cfg.solver_tolerance}, graph_mode=cfg.warp_graph_mode)
            self.capped = False
            self.warp_contacts = int(cfg.max_contact_points or
                                     max(sum(contact_slots(m).values()), 1))
        else:
            # None: the scene itself, any kind.
            capped = with_contact_cap(scene, cfg.max_contact_points)
            # True where the cap cut slots (a scene with no more slots than the cap is as is).
            self.capped = capped is not scene
            self.mjx_model = with_solver_caps(capped.mjx_model, cfg.solver_iterations,
                                              cfg.ls_iterations, cfg.solver_tolerance)
            self.free_model = None
        self.model_fields: tuple[str, ...] = (
            tuple(getattr(task, "model_fields", ())) if cfg.randomize_model else ())
        obj_ctx = task.object_context(scene)
        self.graph = graph_lib.build_graph(m, self.arm, obj_ctx)
        self.act_mask = self.graph.act_mask(cfg.control)
        self.horizon = int(cfg.horizon if cfg.horizon is not None else task.horizon)
        self.task_id = int(getattr(task, "task_id", _task_id(task)))
        self.robot_id = ROBOTS.index(self.robot) if self.robot in ROBOTS else -1
        self._data0 = self._make_data0()

    def _make_data0(self):
        if self.cfg.impl == "warp":
            return warp_physics.make_data(self.scene.mj_model, self.batch, self.warp_contacts)
        return mjx.make_data(self.mjx_model)

    def for_batch(self, batch: int) -> "Env":
        """This env for a vmapped batch of `batch` worlds (env.batch_reset and batch_step use it).

        The JAX implementation's env is the same for every batch (returned as is). Under impl
        "warp" the data's contact arrays are shared by the batch's worlds and sized by it
        (warp_physics), so each batch size has its own copy of the env, cached here.
        """
        if self.cfg.impl != "warp" or batch == self.batch:
            return self
        if batch < 1:
            raise ValueError(f"batch must be >= 1, got {batch}")
        if batch not in self._for_batch:
            e = copy.copy(self)
            e.batch = int(batch)
            e._for_batch = self._for_batch
            e._data0 = e._make_data0()
            self._for_batch[batch] = e
        return self._for_batch[batch]

    # ------------------------------------------------------------------ actions
    def split_action(self, action: jax.Array) -> tuple[jax.Array, jax.Array]:
        """[N_MAX, A_SLOT] padded action -> (arm action [6] or [7], gripper action [])."""
        g = self.graph
        if self.cfg.control == "osc":
            arm = action[g.hand_node, 0:6]
        else:
            arm = action[g.joint_nodes, JOINT_SLOT]
        grip = action[g.hand_node, GRIPPER_SLOT] if g.has_gripper else jnp.zeros((), action.dtype)
        return arm, grip

    def native_to_padded(self, native: jax.Array) -> jax.Array:
        """robosuite's flat action ([6 or 7] arm + [1] gripper) -> [N_MAX, A_SLOT]."""
        g = self.graph
        out = jnp.zeros((N_MAX, A_SLOT), native.dtype)
        n = 6 if self.cfg.control == "osc" else self.arm.n_arm
        if self.cfg.control == "osc":
            out = out.at[g.hand_node, 0:6].set(native[:6])
        else:
            out = out.at[g.joint_nodes, JOINT_SLOT].set(native[:n])
        if g.has_gripper:
            out = out.at[g.hand_node, GRIPPER_SLOT].set(native[n])
        return out

    # ------------------------------------------------------------------ obs
    def model(self, fields: dict[str, jax.Array]):
        """The world's mjx.Model: the scene's with its randomised fields (State.info["model"])."""
        return self.mjx_model.replace(**fields) if fields else self.mjx_model

    def substep_models(self, fields: dict[str, jax.Array]):
        """(m, m_free) of a world's substeps: its model (`model`) and, under impl warp with the
        "forward" substep, the controller's constraint-free model with the same fields (else
        None: controllers.control_step's other substeps)."""
        m_free = (self.free_model if self.cfg.impl == "warp" and self.cfg.warp_substep == "forward"
                  else None)
        if m_free is not None and fields:
            m_free = m_free.replace(**fields)
        return self.model(fields), m_free

    def sample_model(self, key: jax.Array) -> dict[str, jax.Array]:
        """The task's model sampler for one world: field name -> array ({} when not randomised)."""
        if not self.model_fields:
            return {}
        m = self.task.randomize_model(key, self.mjx_model)
        return {f: getattr(m, f) for f in self.model_fields}

    def observe(self, d: mjx.Data, cs: ctl.ControllerState, tstate: Any, m=None) -> Obs:
        """Obs of one world from its data, controller memory, task state and model."""
        m = self.mjx_model if m is None else m
        feats = self.task.object_features(m, d, tstate)
        tokens = graph_lib.node_tokens(self.graph, self.arm, m, d, cs, feats)
        context = jnp.asarray(self.graph.context)
        if self.model_fields and getattr(self.task, "model_changes_context", False):
            # e.g. the cube's sampled size and mass: the object node's context is per world.
            oc = jnp.asarray(self.task.object_context(self.scene, m), jnp.float32)
            start = graph_lib.CTX_OBJ_COLS.start
            context = context.at[self.graph.object_node, start:start + oc.shape[0]].set(oc)
        return Obs(
            tokens=tokens.astype(jnp.float32),
            context=context,
            node_mask=jnp.asarray(self.graph.node_mask),
            act_mask=jnp.asarray(self.act_mask),
            task_id=jnp.asarray(self.task_id, jnp.int32),
            robot_id=jnp.asarray(self.robot_id, jnp.int32),
        )

    def _metrics(self, terms, success, nan, cap_full=False) -> dict[str, jax.Array]:
        out = {f"reward/{k}": jnp.asarray(v, jnp.float32) for k, v in terms.items()}
        out["env/success"] = jnp.asarray(success, jnp.float32)
        out["env/nan_reset"] = jnp.asarray(nan, jnp.float32)
        out["env/contact_cap_full"] = jnp.asarray(cap_full, jnp.float32)
        return out

    def contact_cap_full(self, d: mjx.Data) -> jax.Array:
        """[] bool: the contact cap is on and every one of its slots holds a touching contact
        (dist below the margin), so a contact may have been dropped (CONTACT_CAP)."""
        if warp_physics.is_warp(d):
            return warp_physics.contact_overflow(d)
        if not self.capped:
            return jnp.zeros((), bool)
        c = d._impl.contact
        return jnp.all(c.dist < c.includemargin)

    # ------------------------------------------------------------------ reset / step
    def observed_stages(self, m, d: mjx.Data) -> mjx.Data:
        """The stages of mjx.forward a fresh episode's observation reads: kinematics and CoM
        frames, plus collision where the task observes contacts (Lift's grasp flag;
        `observes_contacts`, default True).

        The dynamics stages (composite inertia, RNE, constraints, the solver, sensors) are not
        run at a reset: every physics substep recomputes them from qpos and qvel before reading
        them (controllers.physics_substep), so the trajectory is the same as after a full
        mjx.forward, and `step`, which computes a fresh reset for every world at every step
        (vmapped auto-reset), does not carry a second copy of the physics step (18-27 % of one
        group's env-rollout program: BENCHMARKS.md, session 17). A reset State's data
        holds those fields unset (make_data's zeros) until its first step.
        """
        d = mjx.com_pos(m, mjx.kinematics(m, d))
        if getattr(self.task, "observes_contacts", True):
            d = warp_physics.collision(m, d) if self.cfg.impl == "warp" else mjx.collision(m, d)
        return d

    def reset(self, key: jax.Array) -> State:
        """A fresh episode: robosuite's noisy arm init pose, gripper init, task placement."""
        k_noise, k_task, k_next, k_model = jax.random.split(key, 4)
        fields = self.sample_model(k_model)
        m = self.model(fields)
        d = self._data0
        dtype = d.qpos.dtype
        q_arm = jnp.asarray(self.arm.init_qpos, dtype) + self.cfg.init_noise * jax.random.normal(
            k_noise, (self.arm.n_arm,), dtype)
        qpos = jnp.asarray(self._init_qpos, dtype).at[self.arm.arm_qpos].set(q_arm)
        d = d.replace(qpos=qpos, qvel=jnp.zeros_like(d.qvel), ctrl=jnp.zeros_like(d.ctrl),
                      act=jnp.zeros_like(d.act))
        d, tstate = self.task.reset(k_task, m, d)
        d = self.observed_stages(m, d)
        cs = ctl.init_controller_state(self.arm, q_arm)
        obs = self.observe(d, cs, tstate, m)
        terms = self.task.reward_terms(m, d, tstate)
        zero_terms = {k: jnp.zeros_like(jnp.asarray(v, jnp.float32)) for k, v in terms.items()}
        return State(
            data=d,
            obs=obs,
            reward=jnp.zeros((), jnp.float32),
            done=jnp.zeros((), bool),
            truncation=jnp.zeros((), bool),
            metrics=self._metrics(zero_terms, False, False),
            info={
                "steps": jnp.zeros((), jnp.int32),
                "key": k_next,
                "tstate": tstate,
                "ctrl": cs,
                "final_obs": obs,
                "episode_return": jnp.zeros((), jnp.float32),
                "model": fields,
            },
        )

    def step(self, state: State, action: jax.Array, fresh: State | None = None) -> State:
        """One 20 Hz control step with auto-reset.

        Args:
          state: the world's State.
          action: [N_MAX, A_SLOT] in [-1, 1]; slots outside act_mask are ignored.
          fresh: the State a reset starts from (None: `reset` of the key that `state` carries,
            `fresh_key(state)`, computed here).
        Returns:
          The next State (after an auto-reset where done | truncation).
        """
        parts = self.advance(state, action)
        if fresh is None:
            fresh = self.reset(fresh_key(state))
        return self.finish(state, parts, fresh)

    def advance(self, state: State, action: jax.Array) -> dict[str, Any]:
        """`step` up to its auto-reset: the control step, task update, reward, termination and
        observation of the world (the parts `finish` takes; "ends": whether it resets)."""
        warp = self.cfg.impl == "warp"
        m, m_free = self.substep_models(state.info["model"])
        arm_a, grip_a = self.split_action(jnp.asarray(action, state.data.qpos.dtype))
        d, cs = ctl.control_step(self.cfg.control, m, self.arm, state.data, state.info["ctrl"],
                                 arm_a, grip_a, self.cfg.n_substeps, self.cfg.stage_barriers,
                                 self.cfg.ls_loop, self.cfg.newton_loop, m_free, warp)
        tstate = self.task.after_step(m, d, state.info["tstate"])
        terms = self.task.reward_terms(m, d, tstate)
        reward = jnp.asarray(self.task.reward(terms), jnp.float32)
        success = self.task.success(m, d, tstate)
        terminated = jnp.asarray(self.task.terminated(m, d, tstate), bool)
        steps = state.info["steps"] + 1

        nan = ~(jnp.all(jnp.isfinite(d.qpos)) & jnp.all(jnp.isfinite(d.qvel))
                & jnp.isfinite(reward))
        reward = jnp.where(nan, 0.0, reward)
        terms = {k: jnp.where(nan, 0.0, jnp.asarray(v, jnp.float32)) for k, v in terms.items()}
        success = jnp.where(nan, False, success)
        terminated = terminated | nan
        truncation = (steps >= self.horizon) & ~terminated
        obs = self.observe(d, cs, tstate, m)
        obs = obs.replace(tokens=jnp.where(nan, 0.0, obs.tokens))
        return {"data": d, "ctrl": cs, "tstate": tstate, "terms": terms, "reward": reward,
                "success": success, "nan": nan, "terminated": terminated,
                "truncation": truncation, "steps": steps, "obs": obs,
                "episode_return": state.info["episode_return"] + reward,
                "cap_full": self.contact_cap_full(d), "ends": terminated | truncation}

    def finish(self, state: State, parts: dict[str, Any], fresh: State) -> State:
        """`step`'s auto-reset: the next State from `advance`'s parts, taken from `fresh` where
        the world ends (fresh is not read where it does not)."""
        reset = parts["ends"]
        k_next = jax.random.split(state.info["key"])[1]

        def pick(a, b):
            return jax.tree_util.tree_map(lambda x, y: jnp.where(reset, x, y), a, b)

        info = {
            "steps": jnp.where(reset, 0, parts["steps"]),
            "key": jnp.where(reset, fresh.info["key"], k_next),
            "tstate": pick(fresh.info["tstate"], parts["tstate"]),
            "ctrl": pick(fresh.info["ctrl"], parts["ctrl"]),
            "final_obs": parts["obs"],
            "episode_return": jnp.where(reset, 0.0, parts["episode_return"]),
            "model": pick(fresh.info["model"], state.info["model"]),
        }
        return State(
            # Data.where: under impl "warp" the batch's shared contact arrays stay d's.
            data=parts["data"].where(reset, fresh.data),
            obs=pick(fresh.obs, parts["obs"]),
            reward=parts["reward"],
            done=parts["terminated"],
            truncation=parts["truncation"],
            metrics=self._metrics(parts["terms"], parts["success"], parts["nan"], parts["cap_full"]),
            info=info,
        )


def parse_cap(text: str) -> int | None:
    """A solver or contact cap given on a command line: an integer >= 1, or "scene"/"none"
    (the scene's own: 50 solver iterations, every contact slot)."""
    if text.lower() in ("scene", "none"):
        return None
    if not text.isdigit() or int(text) < 1:
        raise ValueError(f"bad cap {text!r}: expected an integer >= 1, 'scene' or 'none'")
    return int(text)


def parse_tolerance(text: str) -> float | None:
    """A solver tolerance from the command line: a number > 0, or 'scene' / 'none' (the scene's
    own, MuJoCo's 1e-8)."""
    if text.lower() in ("scene", "none"):
        return None
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not v > 0:
        raise ValueError(f"bad tolerance {text!r}: expected a number > 0, 'scene' or 'none'")
    return v


def with_solver_caps(mjx_model, iterations: int | None, ls_iterations: int | None,
                     tolerance: float | None = None):
    """The model with its solver iteration caps (and tolerance) replaced (None keeps the scene's)."""
    opt = {k: v for k, v in (("iterations", iterations), ("ls_iterations", ls_iterations),
                             ("tolerance", tolerance)) if v is not None}
    return mjx_model.replace(opt=mjx_model.opt.replace(**opt)) if opt else mjx_model


def _task_id(task: Any) -> int:
    name = type(task).__name__.lower()
    return TASKS.index(name) if name in TASKS else -1


def make_env(robot: str, task: str, cfg: EnvConfig = EnvConfig(), *, variant: str | None = None,
             task_cfg: Any = None) -> Env:
    """Env for an exported scene: scenes.load_scene + tasks.make_task."""
    from manimorph_jax.scenes import load_scene
    from manimorph_jax.tasks import make_task

    scene = load_scene(robot, task, variant)
    return Env(scene, make_task(task, scene, task_cfg), cfg)


def batch_reset(env: Env, key: jax.Array, batch: int) -> State:
    """[batch] worlds: vmap of env.reset over split keys (see batch_step on the inner jit)."""
    return jax.vmap(jax.jit(env.for_batch(batch).reset))(jax.random.split(key, batch))


def fresh_key(state: State) -> jax.Array:
    """The key of the reset that `Env.step(state, ...)` computes for a world when it is given no
    `fresh` state (one world; vmap for a batch)."""
    return jax.random.split(state.info["key"])[0]


def batch_step(env: Env, state: State, action: jax.Array, fresh: State | None = None) -> State:
    """vmap of env.step. action: [B, N_MAX, A_SLOT]; fresh: [B] reset states, or None: the
    resets of `Env.step` (fresh_key), computed only on a step where a world of the batch ends.

    The inner jit makes tracing cheaper: the one-world step is traced once into a jaxpr, which
    vmap then batches equation by equation, instead of running MJX's Python under the batching
    tracer (Sawyer Lift OSC on a 2-core CPU: 9.6 s instead of 13.2 s). The compiled program is
    the same, as XLA inlines the inner call.
    """
    env = env.for_batch(action.shape[0])
    if fresh is not None:
        return jax.vmap(jax.jit(env.step))(state, action, fresh)
    # No fresh states given: the resets are computed only when a world of the batch ends. The
    # predicate is the batch's (outside the vmap), so lax.cond is a real branch, and a step
    # where no world ends runs no reset (Env.step inside a vmap computes one for every world
    # at every step). The result is Env.step's: `finish` reads `fresh` only where a world ends,
    # and there it is the reset of fresh_key(state), as in Env.step.
    parts = jax.vmap(jax.jit(env.advance))(state, action)

    def resets(s):
        return jax.vmap(jax.jit(env.reset))(jax.vmap(fresh_key)(s))

    fresh = jax.lax.cond(jnp.any(parts["ends"]), resets, lambda s: s, state)
    return jax.vmap(jax.jit(env.finish))(state, parts, fresh)
