"""A planar multi-link reacher in pure JAX that emits the padded node layout.

This is the CPU/CI-sized environment behind the `smoke` experiment and the PPO tests: it
follows the env protocol of docs/ARCHITECTURE.md (pure `reset(key) -> State`,
`step(state, action) -> State`, termination and truncation separate, auto-reset inside
`step` with the finished episode's last observation in `info["final_obs"]`) without MJX, so
that a whole PPO run compiles in seconds. It is not a stand-in for the robosuite tasks.

Each world is a planar arm with `L` revolute joints (its "robot" decides `L`) whose hand must
reach a target point; the target is the object node. Nodes, depth first:
base, joint 1..L, hand, object, then padding up to `layout.N_MAX`.
Reward is robosuite's reaching shape `1 - tanh(REACH_SCALE * d)`; success is `d < SUCCESS_DIST`.
"""

from __future__ import annotations

import dataclasses

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np

from manimorph_jax import layout

F_OBS = 6
"""Per-step features per node (see `_tokens`)."""

F_CTX = 6
"""Static context per node: node-type one-hot (4), link length, normalised joint index."""

LINKS = {"Jaco": 3, "IIWA": 4, "Kinova3": 4, "Sawyer": 2}
"""Joint count of the planar stand-in for each robot (different morphologies, same reach)."""

L_MAX = layout.N_MAX - 3
DT = 0.05  # 20 Hz, like the robosuite tasks.
MAX_JOINT_VEL = 2.0  # rad/s at action 1.
MAX_EEF_VEL = 1.0  # m/s at action 1 (osc).
REACH_SCALE = 2.0
SUCCESS_DIST = 0.05


@flax.struct.dataclass
class ReacherData:
    """Physical state of a batch of reachers.

    Attributes:
      q: [B, L_MAX] joint angles (zero beyond a world's joint count).
      qdot: [B, L_MAX] joint velocities.
      target: [B, 2] target position in the base frame.
    """

    q: jax.Array
    qdot: jax.Array
    target: jax.Array


@flax.struct.dataclass
class State:
    """Env state (the same fields as the MJX env's State).

    Attributes:
      data: ReacherData.
      obs: layout.Obs with leading [B].
      reward: [B] float32.
      done: [B] float32, termination (never set by the reacher).
      truncation: [B] float32, time limit reached.
      metrics: dict of [B] arrays: reward/reach, env/distance, env/success.
      info: dict of [B] arrays: step, rng, final_obs (a layout.Obs).
    """

    data: ReacherData
    obs: layout.Obs
    reward: jax.Array
    done: jax.Array
    truncation: jax.Array
    metrics: dict
    info: dict


@dataclasses.dataclass(frozen=True, kw_only=True)
class Reacher:
    """A batch of planar reachers made of one or more groups (robot, task, control, num_envs).

    Attributes:
      groups: tuple of (robot, task, control, num_envs).
      episode_length: steps before truncation.
    """

    groups: tuple[tuple[str, str, str, int], ...]
    episode_length: int = 50
    groups_share_context = True  # static context per group (ppo.morphology_groups)

    def __post_init__(self):
        for robot, task, control, n in self.groups:
            if robot not in LINKS:
                raise ValueError(f"reacher: unknown robot {robot!r}; valid: {', '.join(LINKS)}")
            if task not in layout.TASKS:
                raise ValueError(f"reacher: unknown task {task!r}; valid: {', '.join(layout.TASKS)}")
            if control not in layout.CONTROLS:
                raise ValueError(
                    f"reacher: unknown control {control!r}; valid: {', '.join(layout.CONTROLS)}"
                )
            if n <= 0:
                raise ValueError(f"reacher: group {robot}/{task}/{control} needs num_envs > 0, got {n}")

    f_obs = F_OBS
    f_ctx = F_CTX
    num_tasks = len(layout.TASKS)

    @property
    def num_envs(self) -> int:
        return sum(g[3] for g in self.groups)

    def parts(self) -> list[tuple["Reacher", int, int]]:
        """(sub-env, offset, size) per group: ppo runs each group's rollout as its own program."""
        out, off = [], 0
        for g in self.groups:
            out.append((Reacher(groups=(g,), episode_length=self.episode_length), off, g[3]))
            off += g[3]
        return out

    def part_state(self, state: State, i: int) -> State:
        """Group i's rows of a State."""
        off = sum(g[3] for g in self.groups[:i])
        return jax.tree.map(lambda x: x[off:off + self.groups[i][3]], state)

    def join(self, states) -> State:
        """The parts' States (in group order) as one State."""
        return jax.tree.map(lambda *xs: jnp.concatenate(xs, axis=0), *states)

    def _world_table(self) -> dict[str, np.ndarray]:
        """Static per-world numpy arrays (links, task id, robot id, control)."""
        links, task, robot, osc = [], [], [], []
        for r, t, c, n in self.groups:
            links += [LINKS[r]] * n
            task += [layout.TASKS.index(t)] * n
            robot += [layout.ROBOTS.index(r)] * n
            osc += [c == "osc"] * n
        return {
            "links": np.asarray(links, np.int32),
            "task_id": np.asarray(task, np.int32),
            "robot_id": np.asarray(robot, np.int32),
            "osc": np.asarray(osc, bool),
        }

    def _static_obs(self) -> dict[str, np.ndarray]:
        """Context, node mask and action mask for every world: [B, N_MAX, ...] numpy."""
        table = self._world_table()
        b = self.num_envs
        context = np.zeros((b, layout.N_MAX, F_CTX), np.float32)
        node_mask = np.zeros((b, layout.N_MAX), bool)
        act_mask = np.zeros((b, layout.N_MAX, layout.A_SLOT), bool)
        for i in range(b):
            n_links = int(table["links"][i])
            hand, obj = n_links + 1, n_links + 2
            node_mask[i, : obj + 1] = True
            context[i, 0, 0] = 1.0
            for j in range(n_links):
                context[i, 1 + j, 1] = 1.0
                context[i, 1 + j, 4] = 1.0 / n_links
                context[i, 1 + j, 5] = (j + 1) / n_links
            context[i, hand, 2] = 1.0
            context[i, obj, 3] = 1.0
            if table["osc"][i]:
                act_mask[i, hand, 0:2] = True
            else:
                act_mask[i, 1 : 1 + n_links, layout.JOINT_SLOT] = True
        return {"context": context, "node_mask": node_mask, "act_mask": act_mask, **table}

    def _kinematics(self, q, links):
        """Hand position and Jacobian of one world. q: [L_MAX]; returns [2], [2, L_MAX]."""
        joint = jnp.arange(L_MAX) < links
        length = jnp.where(joint, 1.0 / links, 0.0)
        angle = jnp.cumsum(jnp.where(joint, q, 0.0))
        seg = length[:, None] * jnp.stack([jnp.cos(angle), jnp.sin(angle)], -1)  # [L, 2]
        eef = seg.sum(0)
        # d eef / d q_j = sum_{k >= j} d seg_k / d angle_k.
        dseg = jnp.stack([-seg[:, 1], seg[:, 0]], -1)
        jac = jnp.flip(jnp.cumsum(jnp.flip(dseg, 0), 0), 0).T * joint[None, :]
        return eef, jac

    def _obs(self, data: ReacherData, static: dict) -> layout.Obs:
        def one(q, qdot, target, links):
            eef, jac = self._kinematics(q, links)
            eef_vel = jac @ qdot
            tok = jnp.zeros((layout.N_MAX, F_OBS), jnp.float32)
            joint_tok = jnp.stack([jnp.cos(q), jnp.sin(q), qdot / MAX_JOINT_VEL], -1)
            joint_tok = jnp.where((jnp.arange(L_MAX) < links)[:, None], joint_tok, 0.0)
            tok = tok.at[1 : 1 + L_MAX, :3].set(joint_tok)
            # Padded joint rows beyond `links` hold zeros; the hand and object rows follow the
            # last real joint, so they are written with a dynamic index.
            hand_tok = jnp.concatenate([eef, eef_vel, jnp.zeros(2)])
            delta = target - eef
            obj_tok = jnp.concatenate([delta, target, jnp.linalg.norm(delta)[None], jnp.zeros(1)])
            tok = jax.lax.dynamic_update_slice(tok, hand_tok[None], (links + 1, 0))
            tok = jax.lax.dynamic_update_slice(tok, obj_tok[None], (links + 2, 0))
            return tok

        tokens = jax.vmap(one)(data.q, data.qdot, data.target, static["links"])
        return layout.Obs(
            tokens=tokens,
            context=jnp.asarray(static["context"]),
            node_mask=jnp.asarray(static["node_mask"]),
            act_mask=jnp.asarray(static["act_mask"]),
            task_id=jnp.asarray(static["task_id"]),
            robot_id=jnp.asarray(static["robot_id"]),
        )

    def _sample(self, keys, links) -> ReacherData:
        def one(key, n_links):
            # One uniform draw per world keeps the compiled program small.
            u = jax.random.uniform(key, (L_MAX + 2,))
            q = jnp.where(jnp.arange(L_MAX) < n_links, (2.0 * u[:L_MAX] - 1.0) * jnp.pi, 0.0)
            radius = 0.2 + 0.7 * u[L_MAX]
            angle = (2.0 * u[L_MAX + 1] - 1.0) * jnp.pi
            target = radius * jnp.stack([jnp.cos(angle), jnp.sin(angle)])
            return ReacherData(q=q, qdot=jnp.zeros(L_MAX), target=target)

        return jax.vmap(one)(keys, links)

    def _metrics(self, obs: layout.Obs, static) -> tuple[jax.Array, dict]:
        b = jnp.arange(obs.tokens.shape[0])
        dist = obs.tokens[b, static["links"] + 2, 4]
        reach = 1.0 - jnp.tanh(REACH_SCALE * dist)
        return reach, {
            "reward/reach": reach,
            "env/distance": dist,
            "env/success": (dist < SUCCESS_DIST).astype(jnp.float32),
        }

    def reset(self, key: jax.Array) -> State:
        """Resets every world. key: a PRNG key; returns a State with leading [B]."""
        static = self._static_obs()
        k_world, k_next = jax.random.split(key)
        data = self._sample(jax.random.split(k_world, self.num_envs), static["links"])
        obs = self._obs(data, static)
        _, metrics = self._metrics(obs, static)
        zeros = jnp.zeros(self.num_envs, jnp.float32)
        info = {
            "step": jnp.zeros(self.num_envs, jnp.int32),
            "rng": jax.random.split(k_next, self.num_envs),
            "final_obs": obs,
        }
        return State(data=data, obs=obs, reward=zeros, done=zeros, truncation=zeros,
                     metrics=metrics, info=info)

    def step(self, state: State, action: jax.Array) -> State:
        """One 20 Hz control step with auto-reset. action: [B, N_MAX, A_SLOT] in [-1, 1]."""
        static = self._static_obs()
        links = static["links"]
        action = jnp.clip(action, -1.0, 1.0)
        b = jnp.arange(self.num_envs)

        def qdot_of(q, a, n_links, osc):
            joint_cmd = jax.lax.dynamic_slice(a[:, layout.JOINT_SLOT], (1,), (L_MAX,))
            jnt = joint_cmd * MAX_JOINT_VEL
            _, jac = self._kinematics(q, n_links)
            hand = jax.lax.dynamic_index_in_dim(a, n_links + 1, keepdims=False)
            v = hand[0:2] * MAX_EEF_VEL
            # Damped least squares: the arm follows the commanded hand velocity (2x2 inverse).
            a = jac @ jac.T + 1e-2 * jnp.eye(2)
            inv = jnp.array([[a[1, 1], -a[0, 1]], [-a[1, 0], a[0, 0]]]) / (a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0])
            dq = jac.T @ (inv @ v)
            qd = jnp.where(osc, jnp.clip(dq, -MAX_JOINT_VEL, MAX_JOINT_VEL), jnt)
            return jnp.where(jnp.arange(L_MAX) < n_links, qd, 0.0)

        qdot = jax.vmap(qdot_of)(state.data.q, action, links, static["osc"])
        q = state.data.q + DT * qdot
        data = ReacherData(q=q, qdot=qdot, target=state.data.target)
        obs = self._obs(data, static)
        reward, metrics = self._metrics(obs, static)
        step = state.info["step"] + 1
        done = jnp.zeros(self.num_envs, jnp.float32)
        truncation = (step >= self.episode_length).astype(jnp.float32)

        # Auto-reset the finished worlds; keep their last observation for bootstrapping.
        keys = jax.vmap(jax.random.split)(state.info["rng"])
        fresh = self._sample(keys[:, 0], links)  # drawn every step, used where a world ended
        end = jnp.maximum(done, truncation) > 0
        pick = lambda new, old: jnp.where(end.reshape((-1,) + (1,) * (old.ndim - 1)), new, old)
        data_next = jax.tree.map(pick, fresh, data)
        obs_next = self._obs(data_next, static)
        del b
        info = {"step": jnp.where(end, 0, step), "rng": keys[:, 1], "final_obs": obs}
        return State(data=data_next, obs=obs_next, reward=reward, done=done,
                     truncation=truncation, metrics=metrics, info=info)
