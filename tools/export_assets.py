"""Export MJX-ready physics scenes from robosuite (runs in .venv-robosuite only).

For every robot x task (x Lift object variant) this builds the robosuite environment exactly as
the trainer's reference does (robosuite's default gripper, BASIC composite controller), takes its
MJCF, and rewrites it into a scene that MuJoCo MJX can simulate quickly:

* every body's inertia is made explicit from robosuite's compiled model *before* any geom is
  removed, so masses, centres of mass and inertias stay robosuite's to the last bit;
* joints, actuators, tendons, equalities, sites, sensors and options are kept;
* all visual geoms and all arm-link colliders are removed; the colliders that remain are the
  table, the task objects and the gripper's finger geoms (robosuite's important_geoms; finger
  meshes become boxes fitted to their local bounding box: the Robotiq linkages are held in shape
  only by these contacts), with contype/conaffinity bits so that only the wanted pairs can
  collide (see ROLE_BITS);
* geoms MJX cannot collide (cylinder vs box) become capsules (static door frame) or low-poly
  convex prisms (moving cylinders such as the Lift cylinder and the door handle base);
* meshes, textures and materials are dropped: the scenes need no files besides themselves.

The randomised parts of robosuite's resets (object size and placement) are frozen at their
nominal values; the original sampler ranges are written to the manifest so that resets can
randomise in JAX. Output: <out>/<Robot>_<Task>[_<Variant>].xml and <out>/manifest.json.

Usage: python tools/export_assets.py [--robots Jaco IIWA] [--tasks Lift Door] [--out assets]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np

ROBOTS = ("Jaco", "IIWA", "Kinova3", "Sawyer")
TASKS = ("Lift", "Door", "Wipe")
LIFT_VARIANTS = (None, "Ball", "Cylinder")
"""Lift object variants: robosuite's BoxObject (default), BallObject and CylinderObject."""

NOMINAL_HALF_SIZE = 0.021
"""Nominal cube half-size / ball radius / cylinder radius and half-height (robosuite's cube
half-size range is U[0.020, 0.022]); resets rescale in JAX."""

PRISM_SIDES = 16
"""Sides of the convex prism that stands in for a moving cylinder geom (MJX has no box-cylinder)."""

SOLVER_ITERATIONS = 50
SOLVER_LS_ITERATIONS = 50
"""robosuite uses iterations=100, ls_iterations=50. MJX runs the Newton solver until every world
in the batch meets the tolerance or the cap is hit, so the caps bound the worst case. Only the
iteration cap is lowered: with ls_iterations=20 the Robotiq85 linkage blew up while grasping
(tests/test_scenes.py grasp test); 20 Newton iterations already gave identical trajectories."""

# contype/conaffinity bits. Two geoms collide if (contype1 & conaffinity2) or (contype2 &
# conaffinity1). Fingers never collide with fingers, objects never with objects.
STATIC = 1  # table top (and nothing else that fingers may touch)
MOVABLE = 2  # objects the gripper may touch: Lift object, door panel/handle
FRAME = 4  # door frame: only the latch collides with it
ROLE_BITS = {
    "table": (STATIC, 0),
    "object": (MOVABLE, STATIC),
    "door_part": (MOVABLE, 0),
    "door_frame": (FRAME, 0),
    "door_latch": (0, FRAME),
    "finger": (0, MOVABLE),
    "pad": (0, MOVABLE | STATIC),
    "wipe_tool": (0, STATIC),
}

DOOR_ROLES = {
    "r_frame": ("door_frame", "capsule"),
    "l_frame": ("door_frame", "capsule"),
    "panel": ("door_part", None),
    "handle_base": ("door_part", "prism"),
    "handle": ("door_part", None),
    "latch": ("door_latch", None),
    "latch_tip": ("door_latch", None),
}
"""Door geoms (robosuite door_lock.xml, without the object prefix): role and conversion.
The latch keeps colliding with the frame, which is what locks the door until the handle turns."""

WIPE_TOOL_KEEP = ("corner1", "corner2", "corner3", "corner4", "surface1a", "surface1g",
                  "surface2a", "surface2g")
"""Wiping-tool colliders kept (name suffixes): the 4 corner spheres and the 4 end boxes, out of
robosuite's 35; they span the same support polygon."""


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def scene_name(robot: str, task: str, variant: str | None) -> str:
    return f"{robot}_{task}" + (f"_{variant}" if variant else "")


class _NominalSampler:
    """Wraps robosuite's UniformRandomSampler: records its ranges, samples the nominal pose."""

    recorded: dict[str, Any] = {}

    def __new__(cls, *args, **kwargs):
        from robosuite.utils.placement_samplers import UniformRandomSampler

        rec = {k: kwargs.get(k) for k in ("x_range", "y_range", "rotation", "rotation_axis",
                                           "z_offset", "reference_pos")}
        rot = kwargs.get("rotation")
        cls.recorded = {
            "x_range": [float(v) for v in rec["x_range"]],
            "y_range": [float(v) for v in rec["y_range"]],
            "rotation": None if rot is None else (
                [float(v) for v in rot] if np.ndim(rot) else float(rot)),
            "rotation_axis": rec["rotation_axis"] or "z",
            "z_offset": float(rec["z_offset"] or 0.0),
            "reference_pos": [float(v) for v in rec["reference_pos"]],
        }
        kw = dict(kwargs)
        kw["x_range"] = [float(np.mean(rec["x_range"]))] * 2
        kw["y_range"] = [float(np.mean(rec["y_range"]))] * 2
        kw["rotation"] = 0.0 if rot is None else (float(np.mean(rot)) if np.ndim(rot) else rot)
        kw["z_offset"] = 0.0  # start resting on the table, not dropped from 1 cm
        return UniformRandomSampler(*args, **kw)


def make_env(robot: str, task: str, variant: str | None):
    """Builds the robosuite env (ROBOSUITE_NOTES "Making the environments"), nominal resets."""
    import robosuite
    import robosuite.environments.manipulation.door as door_mod
    import robosuite.environments.manipulation.lift as lift_mod
    import robosuite.environments.manipulation.wipe as wipe_mod
    from robosuite.models.objects import BallObject, BoxObject, CylinderObject

    h = NOMINAL_HALF_SIZE

    def lift_object(**kw):
        common = {"rgba": kw.get("rgba"), "material": kw.get("material")}
        if variant is None:
            return BoxObject(name="cube", size=[h, h, h], **common)
        if variant == "Ball":
            return BallObject(name="ball", size=[h], **common)
        return CylinderObject(name="cylinder", size=[h, h], **common)

    lift_mod.BoxObject = lift_object
    for mod in (lift_mod, door_mod, wipe_mod):
        if hasattr(mod, "UniformRandomSampler"):
            mod.UniformRandomSampler = _NominalSampler
    _NominalSampler.recorded = {}
    cfg = robosuite.load_composite_controller_config(controller=None, robot=robot)
    env = robosuite.make(task, robots=robot, controller_configs=cfg, has_renderer=False,
                         has_offscreen_renderer=False, use_camera_obs=False, ignore_done=True,
                         reward_shaping=True, seed=0)
    return env, dict(_NominalSampler.recorded)


def _prism_vertices(radius: float, half_height: float) -> list[float]:
    ang = 2.0 * np.pi * np.arange(PRISM_SIDES) / PRISM_SIDES
    verts = []
    for z in (-half_height, half_height):
        for a in ang:
            verts += [round(radius * np.cos(a), 12), round(radius * np.sin(a), 12), z]
    return verts


def _id(m, objtype, name: str) -> int:
    import mujoco

    i = mujoco.mj_name2id(m, objtype, name)
    if i < 0:
        raise ValueError(f"exporter: {objtype} '{name}' not found in the robosuite model")
    return i


def _roles(env, task: str, variant: str | None, m) -> dict[str, tuple[str, str | None]]:
    """Maps each collider to keep onto (role, conversion). Everything else is deleted."""
    import mujoco

    gripper = env.robots[0].gripper["right"]
    roles: dict[str, tuple[str, str | None]] = {}
    for i in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or ""
        if name == "table_collision":
            roles[name] = ("table", None)
    if task == "Lift":
        obj = env.model.mujoco_objects[0]
        conv = "prism" if variant == "Cylinder" else None
        for g in obj.contact_geoms:
            roles[obj.naming_prefix + g if not g.startswith(obj.naming_prefix) else g] = (
                "object", conv)
    if task == "Door":
        prefix = env.door.naming_prefix
        for suffix, (role, conv) in DOOR_ROLES.items():
            roles[prefix + suffix] = (role, conv)
    if task == "Wipe":
        prefix = gripper.naming_prefix
        for suffix in WIPE_TOOL_KEEP:
            roles[prefix + "wiping_" + suffix] = ("wipe_tool", None)
    if task in ("Lift", "Door"):
        ig = gripper.important_geoms
        pads = set(ig["left_fingerpad"]) | set(ig["right_fingerpad"])
        for side in ("left_finger", "right_finger"):
            names = list(dict.fromkeys(ig[side] + ig[side + "pad"]))
            for g in names:
                is_mesh = m.geom_type[_id(m, mujoco.mjtObj.mjOBJ_GEOM, g)] == mujoco.mjtGeom.mjGEOM_MESH
                roles[g] = ("pad" if g in pads else "finger", "box" if is_mesh else None)
    for g in roles:
        _id(m, mujoco.mjtObj.mjOBJ_GEOM, g)
    return roles


def _fmt(values) -> str:
    """Shortest round-trip text of floats: compiled values survive the XML exactly."""
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _quat_mat(quat) -> np.ndarray:
    import mujoco

    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat, dtype=float))
    return rot.reshape(3, 3)


def rewrite_xml(xml: str, m1, roles: dict[str, tuple[str, str | None]], task: str,
                body_pose: dict[str, tuple[np.ndarray, np.ndarray]]) -> ET.Element:
    """Rewrites robosuite's MJCF text into the MJX scene (see the module docstring).

    Everything not named here keeps robosuite's own attribute text, so kinematics, joint and
    actuator parameters compile to exactly robosuite's values.
    """
    import mujoco

    root = ET.fromstring(xml)
    parent = {c: p for p in root.iter() for c in p}
    world = root.find("worldbody")
    # 1) Explicit inertias from the compiled model, before any geom goes.
    bodies = list(world.iter("body"))
    if len(bodies) != m1.nbody - 1:
        raise ValueError(f"exporter: {len(bodies)} bodies in the XML, {m1.nbody - 1} compiled")
    for bid, body in enumerate(bodies, start=1):
        name = body.get("name")
        if name is not None and name != mujoco.mj_id2name(m1, mujoco.mjtObj.mjOBJ_BODY, bid):
            raise ValueError(f"exporter: body order mismatch at {name}")
        for old in body.findall("inertial"):
            body.remove(old)
        inertial = ET.Element("inertial", {
            "pos": _fmt(m1.body_ipos[bid]), "quat": _fmt(m1.body_iquat[bid]),
            "mass": _fmt(m1.body_mass[bid]), "diaginertia": _fmt(m1.body_inertia[bid])})
        body.insert(0, inertial)
        if name in body_pose:
            body.set("pos", _fmt(body_pose[name][0]))
            body.set("quat", _fmt(body_pose[name][1]))
    # 2) Wipe markers are task data (positions in the env state), not bodies.
    if task == "Wipe":
        for body in list(world.iter("body")):
            name = body.get("name", "")
            if name.startswith("contact") and name[7:8].isdigit():
                parent[body].remove(body)
    # 3) Colliders: keep by role, convert what MJX cannot collide, delete the rest.
    asset = root.find("asset")
    for el in list(asset):
        asset.remove(el)  # meshes, textures and materials all point at robosuite's files
    for geom in list(root.iter("geom")):
        name = geom.get("name")
        if name not in roles:
            parent[geom].remove(geom)
            continue
        role, conv = roles[name]
        gid = _id(m1, mujoco.mjtObj.mjOBJ_GEOM, name)
        ct, ca = ROLE_BITS[role]
        geom.set("contype", str(ct))
        geom.set("conaffinity", str(ca))
        geom.attrib.pop("material", None)
        if conv is None:
            continue
        for k in ("fromto", "mesh", "pos", "quat", "euler", "axisangle", "xyaxes", "zaxis"):
            geom.attrib.pop(k, None)
        pos, quat = m1.geom_pos[gid], m1.geom_quat[gid]
        if conv == "box":  # finger mesh -> box fitted to its local bounding box
            pos = pos + _quat_mat(quat) @ m1.geom_aabb[gid, :3]
            geom.set("type", "box")
            geom.set("size", _fmt(m1.geom_aabb[gid, 3:]))
        elif conv == "capsule":
            geom.set("type", "capsule")
            geom.set("size", _fmt(m1.geom_size[gid, :2]))
        elif conv == "prism":
            mesh_name = name + "_prism"
            asset.append(ET.Element("mesh", {"name": mesh_name, "vertex": " ".join(
                repr(v) for v in _prism_vertices(float(m1.geom_size[gid, 0]),
                                                 float(m1.geom_size[gid, 1])))}))
            geom.set("type", "mesh")
            geom.set("mesh", mesh_name)
            geom.attrib.pop("size", None)
            # MJX has no margin/gap for meshes (robosuite's CylinderObject has margin 0.001).
            geom.attrib.pop("margin", None)
            geom.attrib.pop("gap", None)
        geom.set("pos", _fmt(pos))
        geom.set("quat", _fmt(quat))
    for el in root.iter():
        el.attrib.pop("material", None)
    comp = root.find("compiler")
    comp.attrib.pop("meshdir", None)
    comp.attrib.pop("texturedir", None)
    opt = root.find("option")
    # Fluid forces (density 1.2, viscosity 2e-5) are ~1e-5 N here: dropped for MJX speed.
    opt.attrib.pop("density", None)
    opt.attrib.pop("viscosity", None)
    opt.set("iterations", str(SOLVER_ITERATIONS))
    opt.set("ls_iterations", str(SOLVER_LS_ITERATIONS))
    return root


def gripper_action_map(gripper, m, act_names: list[str]) -> dict[str, Any]:
    """robosuite's gripper action convention, read off the gripper's own format_action.

    robosuite keeps a per-gripper `current_action` in [-1, 1]^Ga that format_action moves by
    `speed * sign(action)` per control step along a fixed direction, and the GRIP controller maps
    it to servo targets `bias + weight * current_action` (simple_grip.py run_controller).
    """
    import mujoco

    if not act_names:
        return {"close_direction": [], "speed": 0.0, "open_ctrl": [], "close_ctrl": []}
    aid = [_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in act_names]
    lo, hi = m.actuator_ctrlrange[aid, 0], m.actuator_ctrlrange[aid, 1]
    bias, weight = 0.5 * (hi + lo), 0.5 * (hi - lo)
    saved = np.array(gripper.current_action, dtype=float)
    out = {}
    for key, a in (("close", 1.0), ("open", -1.0)):
        gripper.current_action = np.zeros(len(aid))
        for _ in range(100):
            fa = np.asarray(gripper.format_action(np.full(gripper.dof, a)), dtype=float)
        out[key] = fa
    gripper.current_action = np.zeros(len(aid))
    step = np.asarray(gripper.format_action(np.full(gripper.dof, 1.0)), dtype=float)
    gripper.current_action = saved
    return {"close_direction": [float(v) for v in np.sign(out["close"])],
            "speed": float(np.abs(step).max()),
            "open_ctrl": [float(v) for v in bias + weight * out["open"]],
            "close_ctrl": [float(v) for v in bias + weight * out["close"]]}


def export_scene(robot: str, task: str, variant: str | None, out: str) -> dict[str, Any]:
    """Exports one scene; returns its manifest entry."""
    import mujoco
    import robosuite

    env, sampler = make_env(robot, task, variant)
    rs_root = os.path.dirname(robosuite.__file__)
    xml = env.model.get_xml()
    source_hash = hashlib.sha256(xml.replace(rs_root, "<robosuite>").encode()).hexdigest()
    robot0 = env.robots[0]
    gripper = robot0.gripper["right"]
    body_pose = {}
    if task == "Door":  # robosuite moves the door in _reset_internal (door.py 420-423)
        bid = env.sim.model.body_name2id(env.door.root_body)
        body_pose[env.door.root_body] = (np.array(env.sim.model.body_pos[bid], dtype=float),
                                         np.array(env.sim.model.body_quat[bid], dtype=float))
    m_rs = env.sim.model._model  # robosuite's compiled model (after its reset)
    roles = _roles(env, task, variant, m_rs)
    root = rewrite_xml(xml, m_rs, roles, task, body_pose)
    m2 = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))

    # 4) Initial state: robosuite's init_qpos for arm and gripper, objects at the nominal reset.
    qpos0 = m2.qpos0.copy()
    arm_joints = list(robot0.robot_joints)
    grip_joints = list(gripper.joints)
    for j, q in zip(arm_joints, robot0.init_qpos):
        qpos0[m2.jnt_qposadr[_id(m2, mujoco.mjtObj.mjOBJ_JOINT, j)]] = q
    grip_init = [] if gripper.init_qpos is None else [float(v) for v in gripper.init_qpos]
    for j, q in zip(grip_joints, grip_init):
        qpos0[m2.jnt_qposadr[_id(m2, mujoco.mjtObj.mjOBJ_JOINT, j)]] = q
    obj_entry: dict[str, Any] | None = None
    if task == "Lift":
        obj = env.model.mujoco_objects[0]
        obj_joint, obj_body = obj.joints[0], obj.root_body
        adr = m_rs.jnt_qposadr[_id(m_rs, mujoco.mjtObj.mjOBJ_JOINT, obj_joint)]
        free = np.array(env.sim.data.qpos[adr:adr + 7], dtype=float)
        free[3:] /= np.linalg.norm(free[3:])
        a2 = m2.jnt_qposadr[_id(m2, mujoco.mjtObj.mjOBJ_JOINT, obj_joint)]
        qpos0[a2:a2 + 7] = free
        obj_geoms = [g for g, (r, _) in sorted(roles.items()) if r == "object"]
        gid = _id(m2, mujoco.mjtObj.mjOBJ_GEOM, obj_geoms[0])
        obj_entry = {
            "name": obj.name, "kind": variant.lower() if variant else "box",
            "body": obj_body, "free_joint": obj_joint, "geoms": obj_geoms,
            "robosuite_geom_type": ["box", "sphere", "cylinder"][LIFT_VARIANTS.index(variant)],
            "geom_type": mujoco.mjtGeom(m2.geom_type[gid]).name[len("mjGEOM_"):].lower(),
            "size": [float(v) for v in m_rs.geom_size[_id(m_rs, mujoco.mjtObj.mjOBJ_GEOM,
                                                             obj_geoms[0])]],
            "robosuite_size_range": [0.020, 0.022] if variant is None else None,
            "mass": float(m2.body_mass[_id(m2, mujoco.mjtObj.mjOBJ_BODY, obj_body)]),
            "init_pos": [float(v) for v in free[:3]], "init_quat": [float(v) for v in free[3:]],
        }
    keyframe = ET.SubElement(root, "keyframe")
    ET.SubElement(keyframe, "key", {"name": "init", "qpos": _fmt(qpos0)})
    ET.indent(root, space="  ")
    text = ET.tostring(root, encoding="unicode") + "\n"
    m3 = mujoco.MjModel.from_xml_string(text)
    name = scene_name(robot, task, variant)
    path = os.path.join(out, name + ".xml")
    with open(path, "w") as f:
        f.write(text)

    ig = gripper.important_geoms
    kept = set(roles)

    def names(objtype, n):
        return [mujoco.mj_id2name(m3, objtype, i) for i in range(n)]

    arm_act = [a for a in names(mujoco.mjtObj.mjOBJ_ACTUATOR, m3.nu) if a.startswith("robot0_")]
    grip_act = [a for a in names(mujoco.mjtObj.mjOBJ_ACTUATOR, m3.nu)
                if a.startswith(gripper.naming_prefix)]
    table_top = _id(m3, mujoco.mjtObj.mjOBJ_SITE, "table_top")
    d3 = mujoco.MjData(m3)
    mujoco.mj_forward(m3, d3)
    entry: dict[str, Any] = {
        "scene": name, "file": name + ".xml", "robot": robot, "task": task.lower(),
        "variant": variant.lower() if variant else None,
        "sha256": hashlib.sha256(text.encode()).hexdigest(),
        "source_hash": source_hash,
        "robosuite_version": robosuite.__version__, "exporter_mujoco_version": mujoco.__version__,
        "nq": int(m3.nq), "nv": int(m3.nv), "nu": int(m3.nu),
        "timestep": float(m3.opt.timestep), "control_freq": float(env.control_freq),
        "n_substeps": int(round(env.control_timestep / env.model_timestep)),
        "arm_joints": arm_joints, "arm_actuators": arm_act,
        "gripper": type(gripper).__name__, "gripper_joints": grip_joints,
        "gripper_actuators": grip_act,
        "gripper_init_qpos": grip_init,
        "gripper_dof": int(gripper.dof),
        "gripper_action": gripper_action_map(gripper, m_rs, grip_act),
        "init_arm_qpos": [float(v) for v in robot0.init_qpos],
        "eef_site": robot0.composite_controller.part_controllers["right"].ref_name,
        "grip_site": gripper.important_sites["grip_site"],
        "eef_body": robot0.robot_model.eef_name["right"],
        "base_body": robot0.robot_model.root_body,
        "pad_geoms": {"left": [g for g in ig["left_fingerpad"] if g in kept],
                      "right": [g for g in ig["right_fingerpad"] if g in kept]},
        "finger_geoms": {"left": [g for g in dict.fromkeys(ig["left_finger"]) if g in kept],
                         "right": [g for g in dict.fromkeys(ig["right_finger"]) if g in kept]},
        "collision_geoms": {g: r for g, (r, _) in sorted(roles.items())},
        "converted_geoms": {g: c for g, (_, c) in sorted(roles.items()) if c},
        "table_top_z": float(d3.site_xpos[table_top][2]),
        "table_top_site": "table_top",
        "table_size": [float(v) for v in env.table_full_size],
        "table_friction": [float(v) for v in m3.geom_friction[
            _id(m3, mujoco.mjtObj.mjOBJ_GEOM, "table_collision")]],
        "init_qpos": [float(v) for v in qpos0],
        "object": obj_entry, "reset_sampler": sampler or None,
        "solver": {"iterations": int(m3.opt.iterations),
                   "ls_iterations": int(m3.opt.ls_iterations),
                   "robosuite_iterations": int(m_rs.opt.iterations),
                   "robosuite_ls_iterations": int(m_rs.opt.ls_iterations),
                   "fluid_dropped": {"density": float(m_rs.opt.density),
                                     "viscosity": float(m_rs.opt.viscosity)}},
        "robosuite_colliding_geoms": int(np.sum((m_rs.geom_contype | m_rs.geom_conaffinity) > 0)),
        "colliding_geoms": int(np.sum((m3.geom_contype | m3.geom_conaffinity) > 0)),
    }
    if task == "Door":
        p = env.door.naming_prefix
        entry["door"] = {
            "hinge_joint": env.door.joints[0] if env.door.joints else p + "hinge",
            "handle_joint": p + "latch_joint", "handle_site": env.door.important_sites["handle"],
            "door_body": p + "door", "frame_body": p + "frame", "latch_body": p + "latch",
            "root_body": env.door.root_body,
            "root_pos": [float(v) for v in m3.body_pos[_id(m3, mujoco.mjtObj.mjOBJ_BODY,
                                                            env.door.root_body)]],
            "root_quat": [float(v) for v in m3.body_quat[_id(m3, mujoco.mjtObj.mjOBJ_BODY,
                                                              env.door.root_body)]],
            "use_latch": bool(env.use_latch),
        }
    if task == "Wipe":
        cfg = env.task_config if hasattr(env, "task_config") else {}
        entry["wipe"] = {
            "corner_geoms": list(ig["corners"]),
            "tool_geoms": [g for g, (r, _) in sorted(roles.items()) if r == "wipe_tool"],
            "num_markers": int(env.num_markers),
            "line_width": float(cfg.get("line_width", 0.04)),
            "table_offset": [float(v) for v in env.table_offset],
            "config": {k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool)
                           else v) for k, v in sorted(cfg.items())},
        }
    env.close()
    _log(f"exported {name}: nq={m3.nq} nv={m3.nv} nu={m3.nu} colliders "
         f"{entry['robosuite_colliding_geoms']} -> {entry['colliding_geoms']}")
    return entry


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robots", nargs="+", default=list(ROBOTS))
    p.add_argument("--tasks", nargs="+", default=list(TASKS))
    p.add_argument("--variants", nargs="+", default=["default", "Ball", "Cylinder"],
                   help="Lift object variants: default (cube), Ball, Cylinder")
    p.add_argument("--out", default="assets")
    a = p.parse_args(argv)
    for t in a.tasks:
        if t not in TASKS:
            p.error(f"unknown task '{t}'; valid: {', '.join(TASKS)}")
    for v in a.variants:
        if v not in ("default", "Ball", "Cylinder"):
            p.error(f"unknown variant '{v}'; valid: default, Ball, Cylinder")
    os.makedirs(a.out, exist_ok=True)
    man_path = os.path.join(a.out, "manifest.json")
    manifest: dict[str, Any] = {"format": 1, "scenes": {}}
    if os.path.exists(man_path):
        with open(man_path) as f:
            manifest = json.load(f)
    for robot in a.robots:
        for task in a.tasks:
            variants = ([None if v == "default" else v for v in a.variants]
                        if task == "Lift" else [None])
            for variant in variants:
                entry = export_scene(robot, task, variant, a.out)
                manifest["scenes"][entry["scene"]] = entry
    manifest["scenes"] = dict(sorted(manifest["scenes"].items()))
    with open(man_path, "w") as f:
        json.dump(manifest, f, indent=1, sort_keys=True)
        f.write("\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
