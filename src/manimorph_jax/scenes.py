"""Scene loader: the exported robosuite scenes as MuJoCo / MJX models plus static index data.

`make assets` (tools/export_assets.py, robosuite venv) writes assets/<Robot>_<Task>[_<Variant>].xml
and assets/manifest.json. This module reads them without robosuite:

    scene = load_scene("Sawyer", "lift")            # or variant="ball" / "cylinder"
    scene.mj_model, scene.mjx_model, scene.spec.arm_qpos_adr, ...

`SceneSpec` holds only static numpy arrays, ints, floats and strings (MJX's rule: numpy means
static), so env code can index with it at trace time. See docs/ASSETS.md for the fields.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import pathlib
from typing import Any

import jax
import mujoco
import numpy as np
from mujoco import mjx
from mujoco.mjx._src import collision_driver

from manimorph_jax import mjx_solver
from manimorph_jax.layout import ROBOTS, TASKS

# Every scene has the elliptic cone: MJX's Newton Hessian for it without a dense
# [nefc, nefc] matrix (mjx_solver; Jaco_Door at 16384 worlds on an H100: 6.3 s -> 83 ms a step).
mjx_solver.install()

ASSETS_DIR = pathlib.Path(__file__).resolve().parents[2] / "assets"
"""Default asset folder: the repository's assets/ (made by `make assets`)."""

VARIANTS = {"lift": (None, "ball", "cylinder"), "door": (None,), "wipe": (None,)}
"""Valid object variants per task (None is robosuite's default object)."""


class SceneError(ValueError):
    """Unknown scene name, or a missing / corrupt asset or manifest."""


def _i(a) -> np.ndarray:
    return np.asarray(a, dtype=np.int32)


def _f(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class SceneSpec:
    """Static description of one scene: names, ids and addresses into mj_model / mjx_model.

    Ids are -1 (arrays empty) where the task has no such element. Array shapes in brackets;
    A = number of arm joints (7), G = gripper joints, Ga = gripper actuators.

    Attributes:
      name, robot, task, variant: scene identity (`task` lower case, as layout.TASKS).
      robot_id, task_id: indices into layout.ROBOTS / layout.TASKS.
      nq, nv, nu: model sizes.
      timestep, n_substeps, control_freq: physics step (s), substeps per control step, Hz.
      arm_joint_names: A joint names (robosuite's, robot0_ prefix).
      arm_joint_ids, arm_qpos_adr, arm_dof_adr: [A] int32.
      arm_actuator_ids: [A] int32, torque motors (ctrlrange = torque limits).
      arm_jnt_range: [A, 2] joint limits, [0, 0] where unlimited; arm_jnt_limited: [A] bool.
      arm_ctrlrange: [A, 2] torque limits.
      gripper_joint_ids, gripper_qpos_adr, gripper_dof_adr: [G] int32.
      gripper_actuator_ids: [Ga] int32 (position servos); gripper_ctrlrange: [Ga, 2].
      gripper_init_qpos: [G]; gripper_name: robosuite gripper class name.
      gripper_open_ctrl, gripper_close_ctrl: [Ga] servo targets for robosuite's gripper action
        -1 (open) and +1 (closed), saturated.
      gripper_close_direction: [Ga] +-1: robosuite's format_action moves its internal state
        `current_action` by `gripper_speed * sign(action) * gripper_close_direction` per control
        step (clipped to [-1, 1]); ctrl = mid(ctrlrange) + half_width(ctrlrange) * current_action.
      eef_site_id: robosuite's OSC reference site (the gripper's grip_site).
      eef_body_id: robot0_right_hand; base_body_id: robot0_base.
      init_qpos: [nq] initial state (robosuite init_qpos, objects at the nominal reset pose).
      init_arm_qpos: [A].
      object_body_id, object_joint_id, object_qpos_adr, object_dof_adr: free-joint object
        (Lift), else -1. object_geom_ids: [K]. object_kind: "box" | "ball" | "cylinder" | "".
      object_size: robosuite geom size of the object (box half-sizes, radius, radius/half-height).
      object_init_pos: [3], object_init_quat: [4] (w, x, y, z).
      reset_x_range, reset_y_range: [2] robosuite's placement ranges relative to reset_reference.
      reset_rotation: [2] z-rotation range (rad); for Lift robosuite samples a full turn.
      reset_reference: [3] sampler reference position (table offset).
      door_hinge_qpos_adr, door_hinge_dof_adr, door_handle_qpos_adr, door_handle_dof_adr,
        door_handle_site_id, door_body_id: Door's hinge / latch (handle) joints, else -1.
      left_pad_geom_ids, right_pad_geom_ids: finger-pad groups of robosuite's _check_grasp.
      left_finger_geom_ids, right_finger_geom_ids: all kept finger colliders per side.
      wipe_corner_geom_ids: [4] Wipe tool corner geoms; wipe_tool_geom_ids: kept tool colliders.
      table_geom_id, table_top_z, table_size: [3] full size.
      wipe_num_markers, wipe_line_width: Wipe marker parameters (0 elsewhere).
    """

    name: str
    robot: str
    task: str
    variant: str | None
    robot_id: int
    task_id: int
    nq: int
    nv: int
    nu: int
    timestep: float
    n_substeps: int
    control_freq: float
    arm_joint_names: tuple[str, ...]
    arm_joint_ids: np.ndarray
    arm_qpos_adr: np.ndarray
    arm_dof_adr: np.ndarray
    arm_actuator_ids: np.ndarray
    arm_jnt_range: np.ndarray
    arm_jnt_limited: np.ndarray
    arm_ctrlrange: np.ndarray
    gripper_name: str
    gripper_joint_ids: np.ndarray
    gripper_qpos_adr: np.ndarray
    gripper_dof_adr: np.ndarray
    gripper_actuator_ids: np.ndarray
    gripper_ctrlrange: np.ndarray
    gripper_init_qpos: np.ndarray
    gripper_open_ctrl: np.ndarray
    gripper_close_ctrl: np.ndarray
    gripper_close_direction: np.ndarray
    gripper_speed: float
    eef_site_id: int
    eef_body_id: int
    base_body_id: int
    init_qpos: np.ndarray
    init_arm_qpos: np.ndarray
    object_kind: str
    object_body_id: int
    object_joint_id: int
    object_qpos_adr: int
    object_dof_adr: int
    object_geom_ids: np.ndarray
    object_size: np.ndarray
    object_init_pos: np.ndarray
    object_init_quat: np.ndarray
    reset_x_range: np.ndarray
    reset_y_range: np.ndarray
    reset_rotation: np.ndarray
    reset_reference: np.ndarray
    door_hinge_qpos_adr: int
    door_hinge_dof_adr: int
    door_handle_qpos_adr: int
    door_handle_dof_adr: int
    door_handle_site_id: int
    door_body_id: int
    left_pad_geom_ids: np.ndarray
    right_pad_geom_ids: np.ndarray
    left_finger_geom_ids: np.ndarray
    right_finger_geom_ids: np.ndarray
    wipe_corner_geom_ids: np.ndarray
    wipe_tool_geom_ids: np.ndarray
    table_geom_id: int
    table_top_z: float
    table_size: np.ndarray
    wipe_num_markers: int
    wipe_line_width: float


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Scene:
    """A loaded scene.

    Attributes:
      name: "<Robot>_<Task>[_<Variant>]" as in the manifest.
      mj_model: the C MuJoCo model.
      mjx_model: `mjx.put_model(mj_model)`.
      spec: static `SceneSpec`.
      entry: the scene's raw manifest entry (read-only use).
      path: the scene XML.
    """

    name: str
    mj_model: mujoco.MjModel
    mjx_model: mjx.Model
    spec: SceneSpec
    entry: dict[str, Any]
    path: pathlib.Path


def _canon(value: str, choices, what: str) -> str:
    for c in choices:
        if isinstance(c, str) and value.lower() == c.lower():
            return c
    valid = ", ".join(str(c) for c in choices)
    raise SceneError(f"unknown {what} {value!r}; valid: {valid}")


def scene_name(robot: str, task: str, variant: str | None = None) -> str:
    """Canonical scene name, e.g. ("Sawyer", "lift", "ball") -> "Sawyer_Lift_Ball"."""
    robot = _canon(robot, ROBOTS, "robot")
    task = _canon(task, TASKS, "task")
    if variant is not None:
        choices = [v for v in VARIANTS[task] if v is not None]
        if not choices:
            raise SceneError(f"unknown variant {variant!r} for task {task!r}; valid: None")
        variant = _canon(variant, choices, f"variant for task {task!r}")
    name = f"{robot}_{task.capitalize()}"
    return name + (f"_{variant.capitalize()}" if variant else "")


@functools.lru_cache(maxsize=8)
def _manifest(assets_dir: str) -> dict[str, Any]:
    path = pathlib.Path(assets_dir) / "manifest.json"
    if not path.is_file():
        raise SceneError(f"missing manifest {path}; run `make assets`")
    try:
        data = json.loads(path.read_text())
        scenes = data["scenes"]
        if not isinstance(scenes, dict):
            raise TypeError("'scenes' is not a mapping")
    except (ValueError, KeyError, TypeError) as e:
        raise SceneError(f"corrupt manifest {path} ({type(e).__name__}: {e}); "
                         "run `make assets`") from None
    return data


def list_scenes(assets_dir: str | pathlib.Path | None = None) -> tuple[str, ...]:
    """Names of the scenes in the manifest, sorted."""
    return tuple(sorted(_manifest(str(assets_dir or ASSETS_DIR))["scenes"]))


def _ids(m: mujoco.MjModel, objtype: mujoco.mjtObj, names, scene: str) -> np.ndarray:
    out = []
    for n in names:
        i = mujoco.mj_name2id(m, objtype, n)
        if i < 0:
            raise SceneError(f"corrupt scene {scene}: {objtype.name[6:].lower()} {n!r} from "
                             "the manifest is not in the XML; run `make assets`")
        out.append(i)
    return _i(out)


def _build_spec(m: mujoco.MjModel, e: dict[str, Any], name: str) -> SceneSpec:
    J, A, S, B, G = (mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_ACTUATOR,
                     mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_GEOM)

    def one(objtype, n):
        return int(_ids(m, objtype, [n], name)[0]) if n else -1

    arm = _ids(m, J, e["arm_joints"], name)
    arm_act = _ids(m, A, e["arm_actuators"], name)
    grip = _ids(m, J, e["gripper_joints"], name)
    grip_act = _ids(m, A, e["gripper_actuators"], name)
    obj = e.get("object") or {}
    samp = e.get("reset_sampler") or {}
    rot = samp.get("rotation")
    if rot is None:
        rot = [0.0, 2.0 * np.pi] if obj else [0.0, 0.0]
    elif np.ndim(rot) == 0:
        rot = [rot, rot]
    door = e.get("door") or {}
    wipe = e.get("wipe") or {}
    obj_joint = one(J, obj.get("free_joint"))
    hinge = one(J, door.get("hinge_joint"))
    handle = one(J, door.get("handle_joint"))
    task = e["task"]
    return SceneSpec(
        name=name, robot=e["robot"], task=task, variant=e.get("variant"),
        robot_id=ROBOTS.index(e["robot"]), task_id=TASKS.index(task),
        nq=int(m.nq), nv=int(m.nv), nu=int(m.nu), timestep=float(m.opt.timestep),
        n_substeps=int(e["n_substeps"]), control_freq=float(e["control_freq"]),
        arm_joint_names=tuple(e["arm_joints"]), arm_joint_ids=arm,
        arm_qpos_adr=_i(m.jnt_qposadr[arm]), arm_dof_adr=_i(m.jnt_dofadr[arm]),
        arm_actuator_ids=arm_act, arm_jnt_range=_f(m.jnt_range[arm]),
        arm_jnt_limited=np.asarray(m.jnt_limited[arm], dtype=bool),
        arm_ctrlrange=_f(m.actuator_ctrlrange[arm_act]),
        gripper_name=e["gripper"], gripper_joint_ids=grip,
        gripper_qpos_adr=_i(m.jnt_qposadr[grip]), gripper_dof_adr=_i(m.jnt_dofadr[grip]),
        gripper_actuator_ids=grip_act,
        gripper_ctrlrange=_f(m.actuator_ctrlrange[grip_act]).reshape(-1, 2),
        gripper_init_qpos=_f(e["gripper_init_qpos"]),
        gripper_open_ctrl=_f(e["gripper_action"]["open_ctrl"]),
        gripper_close_ctrl=_f(e["gripper_action"]["close_ctrl"]),
        gripper_close_direction=_f(e["gripper_action"]["close_direction"]),
        gripper_speed=float(e["gripper_action"]["speed"]),
        eef_site_id=one(S, e["eef_site"]), eef_body_id=one(B, e["eef_body"]),
        base_body_id=one(B, e["base_body"]),
        init_qpos=_f(e["init_qpos"]), init_arm_qpos=_f(e["init_arm_qpos"]),
        object_kind=obj.get("kind", ""), object_body_id=one(B, obj.get("body")),
        object_joint_id=obj_joint,
        object_qpos_adr=int(m.jnt_qposadr[obj_joint]) if obj_joint >= 0 else -1,
        object_dof_adr=int(m.jnt_dofadr[obj_joint]) if obj_joint >= 0 else -1,
        object_geom_ids=_ids(m, G, obj.get("geoms", []), name),
        object_size=_f(obj.get("size", [])), object_init_pos=_f(obj.get("init_pos", [])),
        object_init_quat=_f(obj.get("init_quat", [])),
        reset_x_range=_f(samp.get("x_range", [0.0, 0.0])),
        reset_y_range=_f(samp.get("y_range", [0.0, 0.0])), reset_rotation=_f(rot),
        reset_reference=_f(samp.get("reference_pos", [0.0, 0.0, 0.0])),
        door_hinge_qpos_adr=int(m.jnt_qposadr[hinge]) if hinge >= 0 else -1,
        door_hinge_dof_adr=int(m.jnt_dofadr[hinge]) if hinge >= 0 else -1,
        door_handle_qpos_adr=int(m.jnt_qposadr[handle]) if handle >= 0 else -1,
        door_handle_dof_adr=int(m.jnt_dofadr[handle]) if handle >= 0 else -1,
        door_handle_site_id=one(S, door.get("handle_site")),
        door_body_id=one(B, door.get("door_body")),
        left_pad_geom_ids=_ids(m, G, e["pad_geoms"]["left"], name),
        right_pad_geom_ids=_ids(m, G, e["pad_geoms"]["right"], name),
        left_finger_geom_ids=_ids(m, G, e["finger_geoms"]["left"], name),
        right_finger_geom_ids=_ids(m, G, e["finger_geoms"]["right"], name),
        wipe_corner_geom_ids=_ids(m, G, wipe.get("corner_geoms", []), name),
        wipe_tool_geom_ids=_ids(m, G, wipe.get("tool_geoms", []), name),
        table_geom_id=one(G, "table_collision"), table_top_z=float(e["table_top_z"]),
        table_size=_f(e["table_size"]),
        wipe_num_markers=int(wipe.get("num_markers", 0)),
        wipe_line_width=float(wipe.get("line_width", 0.0)),
    )


def load_scene(robot: str, task: str, variant: str | None = None, *,
               assets_dir: str | pathlib.Path | None = None) -> Scene:
    """Loads an exported scene (cached: the same arguments return the same object).

    Args:
      robot: one of layout.ROBOTS (case-insensitive).
      task: one of layout.TASKS (case-insensitive, "Lift" works too).
      variant: None (robosuite's object), or for lift "ball" / "cylinder".
      assets_dir: folder with manifest.json and the XMLs; default the repo's assets/.

    Returns:
      The `Scene` (mj_model, mjx_model, spec).

    Raises:
      SceneError: (a ValueError) unknown names, missing or corrupt manifest or scene file.
    """
    name = scene_name(robot, task, variant)
    return _load(name, str(pathlib.Path(assets_dir or ASSETS_DIR).resolve()), _x64())


def _x64() -> bool:
    """Whether x64 is in force. mjx.put_model's float dtype follows it, so the scene caches are
    keyed on it: a model loaded inside `jax.enable_x64(True)` must not reach float32 code."""
    return np.dtype(jax.dtypes.canonicalize_dtype(np.float64)) == np.float64


@functools.lru_cache(maxsize=32)
def _load(name: str, assets_dir: str, x64: bool = False) -> Scene:
    scenes = _manifest(assets_dir)["scenes"]
    if name not in scenes:
        raise SceneError(f"scene {name!r} is not in {assets_dir}/manifest.json; valid: "
                         f"{', '.join(sorted(scenes)) or '(none)'}; run `make assets`")
    e = scenes[name]
    try:
        path = pathlib.Path(assets_dir) / e["file"]
    except (KeyError, TypeError):
        raise SceneError(f"corrupt manifest entry {name!r}: no 'file'; run `make assets`") from None
    if not path.is_file():
        raise SceneError(f"missing scene file {path} listed in the manifest; run `make assets`")
    text = path.read_bytes()
    if hashlib.sha256(text).hexdigest() != e.get("sha256"):
        raise SceneError(f"corrupt scene file {path}: sha256 differs from the manifest; "
                         "run `make assets`")
    try:
        m = mujoco.MjModel.from_xml_string(text.decode())
    except ValueError as err:
        raise SceneError(f"corrupt scene file {path}: {str(err).splitlines()[0]}") from None
    try:
        spec = _build_spec(m, e, name)
    except (KeyError, TypeError) as err:
        raise SceneError(f"corrupt manifest entry {name!r} ({type(err).__name__}: {err}); "
                         "run `make assets`") from None
    return Scene(name=name, mj_model=m, mjx_model=mjx.put_model(m), spec=spec, entry=e,
                 path=path)


def with_contact_cap(scene: Scene, max_contact_points: int | None) -> Scene:
    """The scene with MJX's contact cap: at most `max_contact_points` contacts per condim group
    (MJX keeps the most penetrating, `jax.lax.top_k` over all candidate contacts), instead of a
    constraint-row slot for every contact each geom pair could make (Jaco_Door: 140 slots).

    MJX reads the cap from the model's custom numeric "max_contact_points" (C MuJoCo ignores
    it); the model is otherwise the exported one, field for field. Physics is unchanged as long
    as no more than the cap of contacts are within reach at once; above it the shallowest are
    dropped. None, or a cap no condim group's slots exceed (contact_slots), returns the scene
    itself. `scene` is a Scene, or any object with `mj_model` and `mjx_model` that needs no cap.
    """
    if max_contact_points is None:
        return scene
    if max_contact_points < 1:
        raise SceneError(f"max_contact_points must be >= 1 (or None), got {max_contact_points}")
    slots = contact_slots(scene.mj_model)
    if not slots or max(slots.values()) <= max_contact_points:
        return scene
    if not isinstance(scene, Scene):
        raise SceneError(f"a contact cap of {max_contact_points} needs an exported scene file "
                         f"(this model has {max(slots.values())} contact slots); pass "
                         "max_contact_points=None")
    return _capped(scene, int(max_contact_points), _x64())


def contact_slots(m: mujoco.MjModel) -> dict[int, int]:
    """condim -> the contact slots MJX gives the model's geom pairs (no cap applied)."""
    dims = collision_driver.make_condim(m)  # MJX's own count (the pinned mujoco-mjx)
    return {int(c): int((dims == c).sum()) for c in np.unique(dims)}


def contact_capped_model(xml: str, max_contact_points: int) -> mujoco.MjModel:
    """The MjModel of MJCF text `xml` with MJX's custom numeric "max_contact_points" added."""
    spec = mujoco.MjSpec.from_string(xml)
    spec.add_numeric(name="max_contact_points", data=[float(max_contact_points)])
    return spec.compile()


@functools.lru_cache(maxsize=32)
def _capped(scene: Scene, cap: int, x64: bool) -> Scene:
    del x64  # part of the cache key only (_x64)
    m = contact_capped_model(scene.path.read_text(), cap)
    return dataclasses.replace(scene, mj_model=m, mjx_model=mjx.put_model(m))
