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
* in the tasks of ARM_COLLIDER_TASKS (Wipe) every moving arm link gets one primitive collider
  (a capsule, or a box where that protrudes less) fitted to robosuite's collision geometry of
  that link, colliding with the table only: Wipe penalises and ends the episode on any arm-link
  contact;
* geoms MJX cannot collide (cylinder vs box) become capsules (static door frame; the door handle
  base, a rod, as a capsule of the cylinder's length) or low-poly convex prisms (the Lift
  cylinder, whose flat faces matter); a prism costs MJX a convex-mesh collision per pair;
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
    "arm": (0, STATIC),
}

DOOR_ROLES = {
    "r_frame": ("door_frame", "capsule"),
    "l_frame": ("door_frame", "capsule"),
    "panel": ("door_part", None),
    "handle_base": ("door_part", "rod"),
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


ARM_COLLIDER_TASKS = ("Wipe",)
"""Tasks whose scenes get arm-link colliders. robosuite's Wipe gives -10 and terminates on any
contact of an arm-link collider (check_contact(robot_model)); Lift and Door never read arm
contacts, so their arms stay collider-free (fewer MJX contact pairs)."""

ARM_FIT_PERCENTILE = 95.0
"""Capsule radius: this percentile of the link's collision-geometry points' distance to the
capsule segment; box: the central 95 % of the points along each axis (a high percentile, not the
maximum, so that a few protruding vertices of an elbow or a flange do not bloat the whole link)."""

ARM_SPHERE_HALF_LENGTH = 1e-3
"""A fitted capsule shorter than this (half-length, m) is written as a sphere."""

ARM_PROTRUSION_DIRECTIONS = 2000
"""Directions (Fibonacci sphere) along which a fitted collider's protrusion beyond robosuite's
geometry is measured (`protrusion`)."""

ARM_NOISE_SAMPLES = 256
ARM_NOISE_SEED = 0
"""Initial arm poses checked for arm-table clearance besides the nominal one: robosuite's reset
noise (Gaussian, std initialization_noise["magnitude"], 0.02 rad) drawn with this seed. A link
whose collider touches the table in any of them gets no collider (it would end every episode)."""

PRIMITIVE_POINTS = 24
"""Points per circle / edge when a primitive geom is turned into surface points: robosuite's
primitive link colliders (Sawyer's spheres and cylinders) for the fit, and the fitted colliders
for their clearance to the table."""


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


def _fibonacci_sphere(n: int) -> np.ndarray:
    """[n, 3] nearly uniform unit vectors (deterministic)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = np.pi * (1.0 + 5.0 ** 0.5) * i
    rho = np.sqrt(1.0 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], -1)


def _primitive_surface(gtype: int, size: np.ndarray) -> np.ndarray:
    """[P, 3] points on the surface of a primitive geom, in the geom frame."""
    import mujoco

    k = PRIMITIVE_POINTS
    g = mujoco.mjtGeom
    if gtype == g.mjGEOM_SPHERE:
        return size[0] * _fibonacci_sphere(k * k)
    if gtype == g.mjGEOM_ELLIPSOID:
        return size[:3] * _fibonacci_sphere(k * k)
    if gtype == g.mjGEOM_CAPSULE:
        u = size[0] * _fibonacci_sphere(k * k)
        u[:, 2] += np.where(u[:, 2] >= 0, size[1], -size[1])
        ang = 2 * np.pi * np.arange(k) / k
        side = [np.stack([size[0] * np.cos(ang), size[0] * np.sin(ang), np.full(k, z)], -1)
                for z in np.linspace(-size[1], size[1], k)]
        return np.concatenate([u] + side)
    if gtype == g.mjGEOM_CYLINDER:
        ang = 2 * np.pi * np.arange(k) / k
        ring = np.stack([np.cos(ang), np.sin(ang)], -1)
        side = [np.column_stack([size[0] * ring, np.full(k, z)])
                for z in np.linspace(-size[1], size[1], k)]
        caps = [np.column_stack([f * size[0] * ring, np.full(k, z)])
                for z in (-size[1], size[1]) for f in np.linspace(0.0, 1.0, k // 2, endpoint=False)]
        return np.concatenate(side + caps)
    if gtype == g.mjGEOM_BOX:
        t = np.linspace(-1.0, 1.0, k)
        a, b = [x.ravel() for x in np.meshgrid(t, t)]
        faces = []
        for ax in range(3):
            o = [i for i in range(3) if i != ax]
            for sgn in (-1.0, 1.0):
                f = np.zeros((len(a), 3))
                f[:, ax], f[:, o[0]], f[:, o[1]] = sgn, a, b
                faces.append(f)
        return np.concatenate(faces) * size[:3]
    raise ValueError(f"exporter: cannot sample geom type {gtype} for an arm collider")


def link_points(m, geoms: list[int]) -> np.ndarray:
    """[P, 3] points of robosuite's collision geoms of one body, in the body frame.

    Meshes give their vertices (MuJoCo's mesh frame, moved by the geom's pose); primitives give
    surface samples (_primitive_surface).
    """
    import mujoco

    out = []
    for g in geoms:
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = m.geom_dataid[g]
            local = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
        else:
            local = _primitive_surface(int(m.geom_type[g]), m.geom_size[g])
        out.append(np.asarray(local, dtype=float) @ _quat_mat(m.geom_quat[g]).T + m.geom_pos[g])
    return np.concatenate(out)


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[P] distance of each point [P, 3] to the segment a-b."""
    ab = b - a
    den = float(ab @ ab)
    t = np.clip((points - a) @ ab / den, 0.0, 1.0) if den > 0 else np.zeros(len(points))
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def _principal_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mean [3], axes [3, 3] as rows): principal axes of the points, signs fixed, right-handed."""
    c = points.mean(0)
    axes = np.linalg.svd(points - c, full_matrices=False)[2]
    for i in range(3):  # SVD's signs are arbitrary: make each axis' largest component positive
        axes[i] *= 1.0 if axes[i][np.argmax(np.abs(axes[i]))] > 0 else -1.0
    if np.linalg.det(axes) < 0:
        axes[2] *= -1.0
    return c, axes


def fit_capsule(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Capsule (segment end points a, b and radius) around a link's points [P, 3].

    The axis is the points' principal axis through their mean; the radius is the
    ARM_FIT_PERCENTILE-th percentile of the distance to the axis, then to the segment; the
    segment spans the points' extent along the axis minus one radius at each end (the caps
    close it). Three refinements of radius and segment; a segment shorter than zero becomes the
    midpoint (a sphere).
    """
    c, axes = _principal_axes(points)
    axis = axes[0]
    t = (points - c) @ axis
    r = float(np.percentile(np.linalg.norm((points - c) - np.outer(t, axis), axis=1),
                            ARM_FIT_PERCENTILE))
    for _ in range(3):
        lo, hi = t.min() + r, t.max() - r
        if hi < lo:
            lo = hi = 0.5 * (t.min() + t.max())
        a, b = c + lo * axis, c + hi * axis
        r = float(np.percentile(segment_distance(points, a, b), ARM_FIT_PERCENTILE))
    return a, b, r


def fit_box(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Oriented box (centre [3], axes [3, 3] as rows, half sizes [3]) around points [P, 3].

    Principal axes; along each, the central ARM_FIT_PERCENTILE % of the points' extent
    (2.5 % cut at each end for 95).
    """
    c, axes = _principal_axes(points)
    local = (points - c) @ axes.T
    cut = 0.5 * (100.0 - ARM_FIT_PERCENTILE)
    lo, hi = np.percentile(local, cut, axis=0), np.percentile(local, 100.0 - cut, axis=0)
    return c + 0.5 * (lo + hi) @ axes, axes, 0.5 * (hi - lo)


def protrusion(points: np.ndarray, support) -> float:
    """How far a convex collider sticks out of the points' convex hull (m): the largest excess of
    its support function over the points' along ARM_PROTRUSION_DIRECTIONS directions."""
    u = _fibonacci_sphere(ARM_PROTRUSION_DIRECTIONS)
    return float(np.max(support(u) - (points @ u.T).max(0)))


def arm_collider_specs(env, m) -> list[dict[str, Any]]:
    """One collider per moving arm body that has robosuite collision geoms (robot_model.contact_geoms).

    The collider is the capsule (fit_capsule; a sphere if shorter than ARM_SPHERE_HALF_LENGTH)
    or, where that sticks out further beyond robosuite's geometry, the box (fit_box): flat links
    such as wrist flanges are discs, which any capsule overfills by half their diameter.
    Bodies welded to the world (the robot base) are skipped: MuJoCo never collides two geoms
    welded to the same body, and the table is welded to the world too.
    """
    import mujoco

    by_body: dict[int, list[int]] = {}
    for name in env.robots[0].robot_model.contact_geoms:
        g = _id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        by_body.setdefault(int(m.geom_bodyid[g]), []).append(g)
    specs = []
    for body, geoms in sorted(by_body.items()):
        if m.body_weldid[body] == 0:
            continue
        pts = link_points(m, geoms)
        a, b, r = fit_capsule(pts)
        # micrometre text: the scene must not depend on the last bits of the SVD's LAPACK
        a, b, r = np.round(a, 6), np.round(b, 6), round(r, 6)
        half_len = 0.5 * float(np.linalg.norm(b - a))
        if half_len < ARM_SPHERE_HALF_LENGTH:
            a = b = np.round(0.5 * (a + b), 6)
            half_len = 0.0
        centre, axes, half = fit_box(pts)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, axes.T.ravel())  # box frame: columns = principal axes
        quat = np.round(quat * np.sign(quat[np.argmax(np.abs(quat))]), 9)
        centre, half = np.round(centre, 6), np.round(half, 6)
        axes = _quat_mat(quat).T  # the rounded frame, rows = axes
        p_cap = protrusion(pts, lambda u: np.maximum(a @ u.T, b @ u.T) + r)
        p_box = protrusion(pts, lambda u: centre @ u.T + np.abs(u @ axes.T) @ half)
        bname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body)
        sp: dict[str, Any] = {
            "name": bname + "_collider", "body": bname,
            "source_geoms": [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in geoms],
            "fit_points": int(len(pts)),
            "protrusion_capsule": p_cap, "protrusion_box": p_box}
        if p_box < p_cap:
            out = np.clip(np.abs((pts - centre) @ axes.T) - half, 0.0, None)
            d = np.linalg.norm(out, axis=1)  # distance to the box (0 inside)
            sp.update(type="box", pos=centre, quat=quat, size=half, radius=None,
                      half_length=None, protrusion=p_box)
        else:
            d = segment_distance(pts, a, b) - r
            sp.update(type="sphere" if half_len == 0.0 else "capsule", a=a, b=b, radius=r,
                      half_length=half_len, size=None, protrusion=p_cap)
        sp["fit_within"] = float(np.mean(d <= 1e-9))
        sp["fit_within_1cm"] = float(np.mean(d <= 0.01))
        specs.append(sp)
    return specs


def _add_arm_colliders(root: ET.Element, specs: list[dict[str, Any]]) -> None:
    """Appends the arm colliders to their bodies (right after the body's inertial)."""
    bodies = {b.get("name"): b for b in root.find("worldbody").iter("body")}
    ct, ca = ROLE_BITS["arm"]
    for sp in specs:
        attrs = {"name": sp["name"], "type": sp["type"], "group": "0"}
        if sp["type"] == "capsule":
            attrs.update(fromto=_fmt(np.concatenate([sp["a"], sp["b"]])), size=_fmt([sp["radius"]]))
        elif sp["type"] == "sphere":
            attrs.update(pos=_fmt(sp["a"]), size=_fmt([sp["radius"]]))
        else:
            attrs.update(pos=_fmt(sp["pos"]), quat=_fmt(sp["quat"]), size=_fmt(sp["size"]))
        attrs.update(contype=str(ct), conaffinity=str(ca), rgba="0.6 0.6 0.65 1")
        bodies[sp["body"]].insert(1, ET.Element("geom", attrs))


def candidate_pairs(m) -> list[tuple[int, int]]:
    """Geom pairs MuJoCo's broadphase may collide: contype/conaffinity, weld and parent filters,
    <exclude>s, plus explicit <pair>s (the list mjx's collision_driver.geom_pairs compiles)."""
    import mujoco

    excl = set()
    for sig in m.exclude_signature:
        b1, b2 = int(sig) >> 16, int(sig) & 0xFFFF
        excl |= {(b1, b2), (b2, b1)}
    weld, parent = m.body_weldid, m.body_parentid
    filterparent = not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
    out = []
    for i in range(m.ngeom):
        for j in range(i + 1, m.ngeom):
            if not ((m.geom_contype[i] & m.geom_conaffinity[j])
                    or (m.geom_contype[j] & m.geom_conaffinity[i])):
                continue
            b1, b2 = int(m.geom_bodyid[i]), int(m.geom_bodyid[j])
            w1, w2 = int(weld[b1]), int(weld[b2])
            if w1 == w2:
                continue
            if filterparent and w1 != 0 and w2 != 0 and (w1 == weld[parent[w2]]
                                                         or w2 == weld[parent[w1]]):
                continue
            if (b1, b2) in excl:
                continue
            out.append((i, j))
    out += [tuple(sorted((int(a), int(b)))) for a, b in zip(m.pair_geom1, m.pair_geom2)]
    return sorted(set(out))


def box_signed_distance(points: np.ndarray, centre: np.ndarray, rot: np.ndarray,
                        half: np.ndarray) -> np.ndarray:
    """[P] signed distance of world points [P, 3] to a box (rot [3, 3]: columns = box axes)."""
    q = np.abs((points - centre) @ rot) - half
    outside = np.linalg.norm(np.clip(q, 0.0, None), axis=1)
    return np.where(np.all(q <= 0.0, axis=1), np.max(q, axis=1), outside)


def arm_table_clearance(m, init_qpos: np.ndarray, arm_qpos: list[int], geoms: list[int],
                        noise_std: float) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each arm collider to the table in the initial pose and under reset noise.

    The distance is that of the collider's surface samples (_primitive_surface) to the table
    box, exact per point (mujoco 3.3's mj_geomDistance returns 0 for some well separated,
    nearly parallel box pairs).

    Returns:
      [K] nominal distances, [K] smallest distances over ARM_NOISE_SAMPLES noisy poses (m).
    """
    import mujoco

    table = _id(m, mujoco.mjtObj.mjOBJ_GEOM, "table_collision")
    if m.geom_type[table] != mujoco.mjtGeom.mjGEOM_BOX:
        raise ValueError("exporter: the table collider is not a box")
    local = [_primitive_surface(int(m.geom_type[g]), m.geom_size[g]) for g in geoms]
    d = mujoco.MjData(m)
    rng = np.random.default_rng(ARM_NOISE_SEED)
    noise = rng.standard_normal((ARM_NOISE_SAMPLES, len(arm_qpos))) * noise_std
    dist = []
    for dq in np.concatenate([np.zeros((1, len(arm_qpos))), noise]):
        d.qpos[:] = init_qpos
        d.qpos[arm_qpos] += dq
        mujoco.mj_kinematics(m, d)
        t_rot = d.geom_xmat[table].reshape(3, 3)
        row = []
        for g, pts in zip(geoms, local):
            world = pts @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
            row.append(box_signed_distance(world, d.geom_xpos[table], t_rot,
                                           m.geom_size[table]).min())
        dist.append(row)
    dist = np.asarray(dist)
    return dist[0], dist.min(0)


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
        elif conv == "rod":  # cylinder -> capsule of the same radius and overall length
            r, h = (float(x) for x in m1.geom_size[gid, :2])
            geom.set("type", "capsule")
            geom.set("size", _fmt([r, max(h - r, 0.0)]))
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


def _check_arm_colliders(root: ET.Element, m2, qpos0: np.ndarray, arm_joints: list[str],
                         specs: list[dict[str, Any]], robot0, m_rs) -> dict[str, Any]:
    """Drops arm colliders that touch the table in the initial pose or under reset noise.

    Removes them from `root` (m2 stays valid for the rest: geoms change no joint address) and
    returns the manifest's `arm_colliders` block.
    """
    import mujoco

    noise = robot0.initialization_noise or {}
    if noise.get("type", "gaussian") != "gaussian":
        raise ValueError(f"exporter: robosuite init noise type {noise.get('type')} not supported")
    std = float(noise.get("magnitude") or 0.0)
    adr = [int(m2.jnt_qposadr[_id(m2, mujoco.mjtObj.mjOBJ_JOINT, j)]) for j in arm_joints]
    gids = [_id(m2, mujoco.mjtObj.mjOBJ_GEOM, sp["name"]) for sp in specs]
    nominal, worst = arm_table_clearance(m2, qpos0, adr, gids, std)
    geoms, excluded = {}, {}
    bodies = {b.get("name"): b for b in root.find("worldbody").iter("body")}
    for sp, d0, dmin in zip(specs, nominal, worst):
        info = {k: sp[k] for k in ("body", "type", "source_geoms", "radius", "half_length",
                                   "fit_points", "fit_within", "fit_within_1cm", "protrusion",
                                   "protrusion_capsule", "protrusion_box")}
        if sp["size"] is not None:
            info["size"] = [float(v) for v in sp["size"]]
        info.update(table_clearance=float(d0), table_clearance_noise_min=float(dmin))
        if dmin <= 0.0:
            body = bodies[sp["body"]]
            body.remove(next(g for g in body.findall("geom") if g.get("name") == sp["name"]))
            excluded[sp["name"]] = info
            _log(f"  arm collider {sp['name']} touches the table at reset (clearance "
                 f"{dmin:.4f} m): dropped")
        else:
            geoms[sp["name"]] = info
    welded = [g for g in robot0.robot_model.contact_geoms
              if m_rs.body_weldid[m_rs.geom_bodyid[_id(m_rs, mujoco.mjtObj.mjOBJ_GEOM, g)]] == 0]
    return {"role": "arm", "geoms": geoms, "excluded": excluded,
            "static_source_geoms": welded,
            "fit": {"percentile": ARM_FIT_PERCENTILE,
                    "sphere_below_half_length": ARM_SPHERE_HALF_LENGTH,
                    "protrusion_directions": ARM_PROTRUSION_DIRECTIONS,
                    "primitive_points": PRIMITIVE_POINTS},
            "reset_noise": {"type": "gaussian", "std": std, "samples": ARM_NOISE_SAMPLES,
                            "seed": ARM_NOISE_SEED}}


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
    arm_specs = arm_collider_specs(env, m_rs) if task in ARM_COLLIDER_TASKS else []
    _add_arm_colliders(root, arm_specs)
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
    arm_entry: dict[str, Any] | None = None
    if task in ARM_COLLIDER_TASKS:
        arm_entry = _check_arm_colliders(root, m2, qpos0, arm_joints, arm_specs, robot0, m_rs)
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
        "collision_geoms": dict(sorted(
            [(g, r) for g, (r, _) in roles.items()]
            + [(g, "arm") for g in (arm_entry["geoms"] if arm_entry else {})])),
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
    if arm_entry is not None:
        pairs = candidate_pairs(m3)
        arm_ids = {_id(m3, mujoco.mjtObj.mjOBJ_GEOM, g) for g in arm_entry["geoms"]}
        arm_entry["contact_pairs"] = len(pairs)
        arm_entry["contact_pairs_without_arm"] = sum(
            1 for i, j in pairs if i not in arm_ids and j not in arm_ids)
        entry["arm_colliders"] = arm_entry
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
         f"{entry['robosuite_colliding_geoms']} -> {entry['colliding_geoms']}"
         + (f", arm colliders {len(arm_entry['geoms'])} (excluded {len(arm_entry['excluded'])}),"
            f" contact pairs {arm_entry['contact_pairs_without_arm']} -> "
            f"{arm_entry['contact_pairs']}" if arm_entry else ""))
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
