"""The robosuite adapter (examples/robosuite_adapter.py) against manimorph_jax's own builders.

robosuite is the oracle for the state. A subprocess in the robosuite venv (torch added, no
jax) builds robosuite's env through the adapter, puts random states into robosuite's own sim
(arm and gripper joints, the cube's pose and velocity or the door's hinge and latch, the
gripper ramp `current_action`), records robosuite's state and the adapter's node observation,
then runs a few control steps (the exported sawyer_lift_osc policy; random node actions for
IIWA Door under JOINT_VELOCITY) and records the states, observations and actions. Here the
same states are set into the exported scenes joint by joint (C MuJoCo kinematics, mjx.put_data)
and env.Env.observe builds the JAX observation, which must equal the adapter's; the node
actions must map onto robosuite's vector as env.Env.split_action does, and the policy's
actions must be what the exported module gives for the recorded observations.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
import torch
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax import env as env_lib
from manimorph_jax.export import convert, torch_nets
from manimorph_jax.tasks import common, lift

from test_export import RS_PY, sawyer_export

pytestmark = pytest.mark.robosuite

ROOT = Path(__file__).resolve().parents[1]
ADAPTER = ROOT / "examples" / "robosuite_adapter.py"
TOKEN_ATOL = 1e-5
N_STATES = 4
N_STEPS = 4

ORACLE = r"""
import importlib.util, json, sys
import numpy as np, torch
torch.set_num_threads(1)
spec = importlib.util.spec_from_file_location("robosuite_adapter", sys.argv[1])
ra = importlib.util.module_from_spec(spec); spec.loader.exec_module(ra)
cases, out_path = json.loads(open(sys.argv[2]).read()), sys.argv[3]
out = {}

def state(a, key, i):
    env = a.env
    m, d = env.sim.model._model, env.sim.data._data
    tokens, octx = a.observation()
    rec = {"qpos": np.array(d.qpos), "qvel": np.array(d.qvel), "ramp": a.grip_ramp(),
           "tokens": tokens, "object_context": octx}
    if a.task == "lift":
        rec["cube_size"] = np.array(m.geom_size[a.obj_geom])
        rec["cube_mass"] = np.array(m.body_mass[a.obj_body])
    if a.task == "door":
        root = m.body("Door_main").id
        rec["door_pos"], rec["door_quat"] = np.array(m.body_pos[root]), np.array(m.body_quat[root])
    for k, v in rec.items():
        out[f"{key}/{i}/{k}"] = np.asarray(v, np.float64)

for key, case in cases.items():
    policy = case["policy"] or (None, case["meta"])
    a = ra.RobosuiteAdapter(policy, seed=case["seed"], hard_reset=case["hard_reset"])
    rng = np.random.default_rng(case["seed"])
    env, ob = a.env, a.obs_builder
    a.reset()
    m = env.sim.model._model
    out[f"{key}/jnt_names"] = np.array([m.joint(j).name for j in range(m.njnt)])
    out[f"{key}/jnt_type"] = np.array(m.jnt_type)
    out[f"{key}/jnt_qposadr"] = np.array(m.jnt_qposadr)
    out[f"{key}/jnt_dofadr"] = np.array(m.jnt_dofadr)
    out[f"{key}/action_dim"] = np.array(env.action_dim)
    for i in range(case["n_states"]):
        a.reset()
        ob = a.obs_builder
        d = env.sim.data._data
        q, v = np.array(d.qpos), np.array(d.qvel)
        q[ob.arm_qpos] += rng.uniform(-0.3, 0.3, ob.arm_qpos.shape)
        v[ob.arm_dof] = rng.uniform(-0.6, 0.6, ob.arm_dof.shape)
        if ob.grip_qpos.shape[0]:
            q[ob.grip_qpos] = rng.uniform(ob.grip_range[:, 0], ob.grip_range[:, 1])
            v[ob.grip_dof] = rng.uniform(-0.3, 0.3, ob.grip_dof.shape)
        if a.task == "lift":
            qa = env.sim.model._model.jnt_qposadr[[j for j in range(m.njnt) if m.jnt_bodyid[j] == a.obj_body][0]]
            q[qa:qa + 2] += rng.uniform(-0.05, 0.05, 2)
            q[qa + 2] += rng.uniform(0.0, 0.1)
            quat = rng.normal(size=4)
            q[qa + 3:qa + 7] = quat / np.linalg.norm(quat)
            v[a.obj_dof:a.obj_dof + 6] = rng.uniform(-0.4, 0.4, 6)
        if a.task == "door":
            q[a.hinge_qpos], q[a.handle_qpos] = rng.uniform(0.0, 0.4), rng.uniform(-1.0, 1.0)
            v[a.hinge_dof], v[a.handle_dof] = rng.uniform(-0.5, 0.5, 2)
        d.qpos[:], d.qvel[:] = q, v
        if a.gripper.current_action is not None and np.size(a.gripper.current_action):
            n = max(1, np.size(a.gripper.current_action))
            a.gripper.current_action = rng.uniform(-1.0, 1.0, n)
        env.sim.forward()
        state(a, f"{key}/state", i)
    a.reset()
    for t in range(case["n_steps"]):
        if case["policy"]:
            res = a.step()
        else:
            node = rng.uniform(-1.0, 1.0, (ra.N_MAX, ra.A_SLOT))
            flat = a.to_robosuite(node)
            env.step(flat)
            res = {"node_action": node, "action": flat, "tokens": None}
        env.sim.forward()  # fresh kinematics for the comparison (qpos/qvel are untouched)
        if res["tokens"] is not None:
            out[f"{key}/step/{t}/policy_tokens"] = res["tokens"]
            out[f"{key}/step/{t}/policy_object_context"] = res["object_context"]
        out[f"{key}/step/{t}/node_action"] = np.asarray(res["node_action"], np.float64)
        out[f"{key}/step/{t}/action"] = np.asarray(res["action"], np.float64)
        state(a, f"{key}/step", t)
np.savez(out_path, **out)
print(json.dumps({"jax_loaded": "jax" in sys.modules,
                  "project_modules": sorted(k for k in sys.modules if k.startswith("manimorph_jax"))}))
"""


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("adapter")
    sawyer = sawyer_export(tmp)
    iiwa = env_lib.make_env("IIWA", "door", env_lib.EnvConfig(control="jnt"))
    morph = convert.morphology_from_env(iiwa)
    door_meta = {  # what the adapter reads from an export, without a policy (random actions)
        "format": convert.FORMAT, "robosuite": morph.robosuite, "group": morph.group,
        "morphology": {"act_mask": morph.act_mask.tolist(),
                       "default_object_context": morph.context[morph.object_node].tolist()},
    }
    spec = {
        # Lift with robosuite's hard resets (a new model and cube size per reset: the adapter
        # re-resolves its indices), Door with soft ones (cheaper).
        "sawyer_lift_osc": {"policy": str(sawyer["paths"]["program"]), "seed": 3, "hard_reset": True,
                            "n_states": N_STATES, "n_steps": N_STEPS},
        "iiwa_door_jnt": {"policy": None, "meta": door_meta, "seed": 4, "hard_reset": False,
                          "n_states": N_STATES, "n_steps": N_STEPS},
    }
    (tmp / "cases.json").write_text(json.dumps(spec))
    if not Path(RS_PY).exists():
        pytest.fail(f"robosuite venv python {RS_PY} is missing; run `make venv-robosuite`")
    out = tmp / "oracle.npz"
    proc = subprocess.run([RS_PY, "-c", ORACLE, str(ADAPTER), str(tmp / "cases.json"), str(out)],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    if proc.returncode and "No module named 'torch'" in proc.stderr:
        pytest.fail("torch is not installed in the robosuite venv (tools/requirements-robosuite.txt)")
    assert proc.returncode == 0, proc.stderr[-3000:]
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    return {"ref": dict(np.load(out)), "info": info, "sawyer": sawyer,
            "envs": {"sawyer_lift_osc": sawyer["env"], "iiwa_door_jnt": iiwa}}


def _map_state(ref: dict, key: str, m: mujoco.MjModel, qpos_rs, qvel_rs):
    """robosuite qpos/qvel -> the scene's, joint by joint through the names."""
    widths = {0: (7, 6), 1: (4, 3), 2: (1, 1), 3: (1, 1)}
    qpos, qvel = np.array(m.qpos0), np.zeros(m.nv)
    for j, name in enumerate(ref[f"{key}/jnt_names"]):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, str(name))
        assert jid >= 0, f"robosuite joint {name} is missing in the exported scene"
        wq, wv = widths[int(ref[f"{key}/jnt_type"][j])]
        a, b = m.jnt_qposadr[jid], m.jnt_dofadr[jid]
        qa, da = int(ref[f"{key}/jnt_qposadr"][j]), int(ref[f"{key}/jnt_dofadr"][j])
        qpos[a:a + wq], qvel[b:b + wv] = qpos_rs[qa:qa + wq], qvel_rs[da:da + wv]
    return qpos, qvel


def _jax_obs(env, ref: dict, key: str, prefix: str):
    """env.Env.observe on the recorded robosuite state, set into the exported scene."""
    m = env.scene.mj_model.__copy__()
    if f"{prefix}/door_pos" in ref:  # robosuite places the door per reset (a model field)
        root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "Door_main")
        m.body_pos[root], m.body_quat[root] = ref[f"{prefix}/door_pos"], ref[f"{prefix}/door_quat"]
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = _map_state(ref, key, m, ref[f"{prefix}/qpos"], ref[f"{prefix}/qvel"])
    mujoco.mj_forward(m, d)
    world_model = env.mjx_model
    if f"{prefix}/cube_size" in ref:  # robosuite's sampled cube: its size (and mass) per world
        world_model = lift.set_object_size(env.mjx_model, env.task.idx,
                                           jnp.asarray(ref[f"{prefix}/cube_size"], jnp.float32))
    arm = env.arm
    ramp = ref[f"{prefix}/ramp"]
    grip = np.broadcast_to(ramp, (arm.n_grip_act,)) if ramp.size in (1, arm.n_grip_act) else ramp
    cs = ctl.init_controller_state(arm, jnp.asarray(d.qpos[arm.arm_qpos], jnp.float32))
    cs = cs.replace(grip=jnp.asarray(grip, jnp.float32))
    return env.observe(mjx.put_data(m, d), cs, common.initial_state(), world_model)


def _prefixes(ref: dict, key: str, kind: str) -> list[str]:
    n = N_STATES if kind == "state" else N_STEPS
    return [f"{key}/{kind}/{i}" for i in range(n)]


def test_adapter_runs_without_jax_or_the_project(cases):
    assert cases["info"] == {"jax_loaded": False, "project_modules": []}


@pytest.mark.parametrize("key", ["sawyer_lift_osc", "iiwa_door_jnt"])
def test_node_observation_matches_the_jax_builder(cases, key):
    ref, env = cases["ref"], cases["envs"][key]
    worst = 0.0
    for kind in ("state", "step"):
        for p in _prefixes(ref, key, kind):
            obs = _jax_obs(env, ref, key, p)
            tokens = np.asarray(obs.tokens)
            diff = np.abs(tokens - ref[f"{p}/tokens"])
            worst = max(worst, float(diff.max()))
            assert diff.max() < TOKEN_ATOL, (
                f"{p}: token diff {diff.max():.3g} at (node, col) {np.unravel_index(diff.argmax(), diff.shape)}")
            obj_row = np.asarray(obs.context)[env.graph.object_node]
            np.testing.assert_allclose(ref[f"{p}/object_context"], obj_row, rtol=1e-5, atol=1e-7)
    assert worst < TOKEN_ATOL
    if key == "sawyer_lift_osc":  # hard resets: a new model and cube size every episode
        sizes = {tuple(ref[f"{p}/cube_size"]) for p in _prefixes(ref, key, "state")}
        assert len(sizes) == N_STATES
    # the random states did move what they should: joints, gripper and the object
    t = ref[f"{key}/state/0/tokens"]
    assert np.abs(t[env.graph.joint_nodes, 2]).max() > 0.05 and np.abs(t[env.graph.object_node, 30:]).max() > 0.05


@pytest.mark.parametrize("key", ["sawyer_lift_osc", "iiwa_door_jnt"])
def test_node_actions_map_like_split_action(cases, key):
    ref, env = cases["ref"], cases["envs"][key]
    expected_dim = (6 if env.cfg.control == "osc" else 7) + (1 if env.graph.has_gripper else 0)
    assert int(ref[f"{key}/action_dim"]) == expected_dim
    for p in _prefixes(ref, key, "step"):
        node = ref[f"{p}/node_action"].astype(np.float32)
        arm, grip = env.split_action(jnp.asarray(node))
        want = np.concatenate([np.asarray(arm), np.asarray(grip)[None]] if env.graph.has_gripper
                              else [np.asarray(arm)])
        got = ref[f"{p}/action"]
        assert got.shape == (expected_dim,) and np.isfinite(got).all()
        np.testing.assert_array_equal(got.astype(np.float32), want)


def test_policy_actions_are_the_exported_modules(cases):
    """The adapter acted with the exported module's mean for the observation it built."""
    ref, sawyer = cases["ref"], cases["sawyer"]
    module, meta = torch_nets.load_policy(str(sawyer["paths"]["program"]))
    default = np.asarray(meta["morphology"]["default_object_context"], np.float32)
    for p in _prefixes(ref, "sawyer_lift_osc", "step"):
        tokens = ref[f"{p}/policy_tokens"].astype(np.float32)
        octx = ref[f"{p}/policy_object_context"].astype(np.float32)
        with torch.no_grad():
            mean = module(torch.from_numpy(tokens[None]), torch.from_numpy(octx[None]))[0][0].numpy()
        node = ref[f"{p}/node_action"]
        assert np.isfinite(node).all() and np.abs(node - mean).max() < 1e-6
        # the live object row: robosuite's cube (size, mass), not the export's default
        assert np.abs(octx - default).max() > 0.0 and np.abs(octx - default).max() < 0.05
