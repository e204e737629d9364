"""Offscreen frames and rollout videos of the exported scenes with MuJoCo's renderer.

    python -m manimorph_jax.render CKPT --robot Sawyer --task lift [--control osc]
        [--variant ball] [--steps 200] [--worlds 1] [--mode deterministic] [--camera frontview]
        [--out video.mp4|video.gif] [--backend egl|osmesa]
    python -m manimorph_jax.render --policy scripted --robot Sawyer --task lift --out lift.gif

Frames come from C MuJoCo (`mj_forward` on the scene's mj_model with the qpos recorded from the
MJX states, then MuJoCo's OpenGL renderer into an offscreen buffer). The exported scenes keep
only collision primitives (no arm meshes; docs/ASSETS.md), so the arm is drawn as a skeleton of
capsules along its kinematic chain (base -> joints -> hand); the object, table, fingers and door
are the scene's own geoms, and Wipe's dirt markers (task state, not bodies) are added as flat
discs: brown while dirty, pale green once wiped.

The OpenGL context is made explicitly (`backend`: "egl" or "osmesa"; default: $MUJOCO_GL if it
names one of them, else EGL, then OSMesa), so no environment variable has to be set before
mujoco is imported. On a machine without a GPU, EGL runs on Mesa's llvmpipe (software).
Videos: GIF through Pillow; MP4 through imageio + imageio-ffmpeg (optional dependencies).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

BACKENDS = ("egl", "osmesa")
CAMERAS = ("frontview", "birdview", "agentview", "sideview")

ARM_RGBA = (0.55, 0.58, 0.65, 1.0)
JOINT_RGBA = (0.25, 0.3, 0.4, 1.0)
DIRT_RGBA = (0.45, 0.25, 0.08, 1.0)
WIPED_RGBA = (0.6, 0.9, 0.6, 0.6)
ARM_RADIUS = 0.03
MARKER_RADIUS = 0.012


class RenderError(RuntimeError):
    """No OpenGL backend could be started, or a bad camera / size (one line)."""


def _gl_context(backend: str | None, width: int, height: int):
    """An offscreen OpenGL context of the first backend that starts."""
    if backend is None:
        env = os.environ.get("MUJOCO_GL", "").lower()
        order = [env] if env in BACKENDS else list(BACKENDS)
    elif backend in BACKENDS:
        order = [backend]
    else:
        raise RenderError(f"unknown render backend {backend!r}; valid: {', '.join(BACKENDS)}")
    errors = []
    for name in order:
        try:
            if name == "egl":
                from mujoco.egl import GLContext
            else:
                from mujoco.osmesa import GLContext
            ctx = GLContext(width, height)
            ctx.make_current()
            return name, ctx
        except Exception as e:  # noqa: BLE001  Import and driver errors vary by machine.
            errors.append(f"{name}: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}")
    raise RenderError("no offscreen OpenGL backend started (" + "; ".join(errors) + "); "
                      "install Mesa's EGL (libegl1 libegl-mesa0) or OSMesa (libosmesa6)")


def arm_chain(m: mujoco.MjModel) -> list[int]:
    """Body ids from robot0_base to robot0_right_hand (the capsule skeleton's path)."""
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_base")
    hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_right_hand")
    if base < 0 or hand < 0:
        return []
    chain, b = [], hand
    while b > 0 and b != base:
        chain.append(b)
        b = int(m.body_parentid[b])
    chain.append(base)
    return chain[::-1]


def _add_geom(scene: mujoco.MjvScene, gtype, size, pos, mat, rgba) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, int(gtype), np.asarray(size, np.float64), np.asarray(pos, np.float64),
                        np.asarray(mat, np.float64).reshape(9), np.asarray(rgba, np.float32))
    scene.ngeom += 1
    return g


def add_skeleton(scene: mujoco.MjvScene, m: mujoco.MjModel, d: mujoco.MjData,
                 chain: Sequence[int], radius: float = ARM_RADIUS) -> int:
    """Adds capsules between consecutive chain bodies and spheres at the joints; returns count."""
    n = 0
    pts = [np.array(d.xpos[b]) for b in chain]
    for a, b in zip(pts[:-1], pts[1:]):
        if np.linalg.norm(b - a) < 1e-4:
            continue
        g = _add_geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3), ARM_RGBA)
        if g is None:
            break
        mujoco.mjv_connector(g, int(mujoco.mjtGeom.mjGEOM_CAPSULE), radius, a, b)
        n += 1
    for p in pts[1:]:
        if _add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, [radius * 1.25] * 3, p, np.eye(3), JOINT_RGBA):
            n += 1
    return n


def add_markers(scene: mujoco.MjvScene, markers: np.ndarray, wiped: np.ndarray | None = None,
                radius: float = MARKER_RADIUS) -> int:
    """Adds Wipe's dirt markers ([K, 3] world positions) as flat discs; returns count."""
    n = 0
    markers = np.asarray(markers, np.float64).reshape(-1, 3)
    wiped = np.zeros(len(markers), bool) if wiped is None else np.asarray(wiped, bool).reshape(-1)
    for p, w in zip(markers, wiped):
        if not np.any(p):
            continue  # Lift/Door carry zero markers
        rgba = WIPED_RGBA if w else DIRT_RGBA
        if _add_geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, [radius, radius, 0.001],
                     p + np.array([0.0, 0.0, 0.001]), np.eye(3), rgba) is None:
            break
        n += 1
    return n


class FrameRenderer:
    """Renders frames of one scene offscreen (owns an OpenGL context; call close()).

    Attributes:
      model: the mujoco.MjModel rendered (a copy of the scene's, lit for rendering).
      backend: the OpenGL backend in use ("egl" or "osmesa").
    """

    def __init__(self, mj_model: mujoco.MjModel, width: int = 320, height: int = 240, *,
                 camera: str | int = "frontview", backend: str | None = None):
        m = mj_model.__copy__()
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), width)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), height)
        # The exported scenes have one dim light and no textures: brighten the headlight.
        m.vis.headlight.ambient[:] = (0.3, 0.3, 0.3)
        m.vis.headlight.diffuse[:] = (0.35, 0.35, 0.35)
        self.model = m
        self.data = mujoco.MjData(m)
        self.width, self.height = int(width), int(height)
        self.backend, self._gl = _gl_context(backend, self.width, self.height)
        self._ctx = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._ctx)
        self.scene = mujoco.MjvScene(m, maxgeom=2000)
        self.option = mujoco.MjvOption()
        self.option.sitegroup[:] = 0  # robosuite's sites (eef targets, cameras) are clutter here
        self.camera = mujoco.MjvCamera()
        self.set_camera(camera)
        self.chain = arm_chain(m)
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)

    def set_camera(self, camera: str | int) -> None:
        """A named/numbered model camera, or "free" (the default free camera)."""
        if camera == "free":
            mujoco.mjv_defaultFreeCamera(self.model, self.camera)
            return
        cid = camera if isinstance(camera, int) else mujoco.mj_name2id(
            self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0 or cid >= self.model.ncam:
            names = [self.model.camera(i).name for i in range(self.model.ncam)]
            raise RenderError(f"unknown camera {camera!r}; valid: {', '.join(names + ['free'])}")
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = int(cid)

    def render(self, qpos: np.ndarray, markers: np.ndarray | None = None,
               wiped: np.ndarray | None = None, skeleton: bool = True) -> np.ndarray:
        """One RGB frame.

        Args:
          qpos: [nq] generalised positions (e.g. from an MJX state).
          markers: [K, 3] Wipe dirt markers (world frame) or None.
          wiped: [K] bool, markers already wiped.
          skeleton: draw the arm's capsule skeleton.

        Returns:
          [height, width, 3] uint8.
        """
        m, d = self.model, self.data
        d.qpos[:] = np.asarray(qpos, np.float64)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        mujoco.mjv_updateScene(m, d, self.option, None, self.camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self.scene)
        if skeleton and self.chain:
            add_skeleton(self.scene, m, d, self.chain)
        if markers is not None:
            add_markers(self.scene, markers, wiped)
        self._gl.make_current()
        mujoco.mjr_render(self._rect, self.scene, self._ctx)
        rgb = np.empty((self.height, self.width, 3), np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._ctx)
        return np.flipud(rgb).copy()

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel (column, row) of world points [K, 3] through the current fixed camera.

        Uses the camera pose from the last `render` (MuJoCo's fovy, square pixels).
        """
        cam = self.scene.camera[0]
        pos = 0.5 * (np.array(self.scene.camera[0].pos) + np.array(self.scene.camera[1].pos))
        forward = np.array(cam.forward)
        up = np.array(cam.up)
        right = np.cross(forward, up)
        fovy = float(self.model.cam_fovy[self.camera.fixedcamid])
        f = 0.5 * self.height / np.tan(np.deg2rad(fovy) / 2.0)
        rel = np.asarray(points, np.float64).reshape(-1, 3) - pos
        x, y, z = rel @ right, rel @ up, rel @ forward
        col = self.width / 2.0 + f * x / z
        row = self.height / 2.0 - f * y / z
        return np.stack([col, row], -1)

    def close(self) -> None:
        if getattr(self, "_ctx", None) is not None:
            self._gl.make_current()
            self._ctx.free()
            self._ctx = None
        if getattr(self, "_gl", None) is not None:
            self._gl.free()
            self._gl = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def render_frames(mj_model: mujoco.MjModel, qpos: np.ndarray, *, markers: np.ndarray | None = None,
                  wiped: np.ndarray | None = None, width: int = 320, height: int = 240,
                  camera: str | int = "frontview", backend: str | None = None) -> np.ndarray:
    """Frames of a trajectory.

    Args:
      mj_model: the scene.
      qpos: [T, nq].
      markers: [T, K, 3] or [K, 3] Wipe markers, or None.
      wiped: [T, K] bool or None.

    Returns:
      [T, height, width, 3] uint8.
    """
    qpos = np.asarray(qpos)
    frames = []
    with FrameRenderer(mj_model, width, height, camera=camera, backend=backend) as r:
        for t in range(qpos.shape[0]):
            mk = None if markers is None else (markers[t] if np.ndim(markers) == 3 else markers)
            wp = None if wiped is None else (wiped[t] if np.ndim(wiped) == 2 else wiped)
            frames.append(r.render(qpos[t], mk, wp))
    return np.stack(frames)


def save_video(frames: np.ndarray, path: str | Path, fps: int = 20) -> Path:
    """Writes frames [T, H, W, 3] as .gif (Pillow) or .mp4 (imageio + imageio-ffmpeg).

    Raises:
      RenderError: an unknown extension, or MP4 without imageio-ffmpeg installed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = np.asarray(frames, np.uint8)
    ext = path.suffix.lower()
    if ext == ".gif":
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
    elif ext == ".mp4":
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise RenderError("MP4 needs imageio and imageio-ffmpeg (pip install imageio "
                              "imageio-ffmpeg); or write a .gif") from None
        # H.264 wants even sizes.
        h, w = frames.shape[1] // 2 * 2, frames.shape[2] // 2 * 2
        with imageio.get_writer(path, fps=fps, codec="libx264", quality=7,
                                macro_block_size=1) as wr:
            for f in frames[:, :h, :w]:
                wr.append_data(f)
    elif ext == ".png" and len(frames) == 1:
        from PIL import Image

        Image.fromarray(frames[0]).save(path)
    else:
        raise RenderError(f"unknown video extension {ext!r}; valid: .gif, .mp4 (.png for one frame)")
    return path


# ----------------------------------------------------------------------------- rollouts


def group_recorder(group: int, worlds: int):
    """record(state) for evaluate.rollout_episodes: qpos and Wipe markers of one MultiEnv group.

    Returns a function MultiState -> {"qpos": [k, nq], "markers": [k, 100, 3], "wiped": [k, 100]}
    for the group's first `worlds` worlds.
    """

    def record(state):
        s = state.groups[group]
        ts = s.info["tstate"]
        return {"qpos": s.data.qpos[:worlds], "markers": ts.markers[:worlds],
                "wiped": ts.wiped[:worlds]}

    return record


def rollout_video_data(env: Any, policy, params, key, steps: int, group: int = 0, worlds: int = 1):
    """Runs one episode per world and records the chosen group's first `worlds` worlds.

    Args:
      env: a train.MjxEnv (MJX multi-env).
      policy, params: an evaluate.Policy and its params.
      key: PRNG key.
      steps: control steps.
      group, worlds: which group and how many of its worlds to record.

    Returns:
      (EpisodeResults [B], {"qpos": [T + 1, k, nq], "markers", "wiped", "alive": [T + 1, B]}).
    """
    import jax

    from manimorph_jax import evaluate

    fn = evaluate.make_rollout_fn(env, policy, steps, record=group_recorder(group, worlds))
    res, trace = fn(params, key)
    return jax.device_get(res), jax.device_get(trace)


def trace_frames(mj_model, trace: dict, world: int = 0, offset: int = 0, **kw) -> np.ndarray:
    """Frames of one recorded world, cut at its first episode end.

    Args:
      trace: rollout_video_data's trace; `offset` is the group's first world in [B] (for alive).
    """
    alive = np.asarray(trace["alive"])[:, offset + world]
    n = int(np.argmin(alive)) if np.any(alive == 0) else alive.shape[0]
    n = max(n, 1)
    return render_frames(mj_model, trace["qpos"][:n, world], markers=trace["markers"][:n, world],
                         wiped=trace["wiped"][:n, world], **kw)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m manimorph_jax.render",
                                description="Render a rollout video of a checkpoint (or the scripted Lift policy).")
    p.add_argument("ckpt", nargs="?", default=None, help="run directory or checkpoint step directory")
    p.add_argument("--policy", default="checkpoint", choices=("checkpoint", "scripted", "zero"),
                   help="checkpoint (default), scripted (Lift pick-and-lift, OSC) or zero")
    p.add_argument("--robot", default="Sawyer")
    p.add_argument("--task", default="lift")
    p.add_argument("--control", default=None, help="osc or jnt (default: the run's first group's)")
    p.add_argument("--variant", default=None, help="Lift object variant: ball or cylinder")
    p.add_argument("--steps", type=int, default=None, help="control steps (default: the horizon)")
    p.add_argument("--worlds", type=int, default=1, help="episodes to render one after another")
    p.add_argument("--mode", default="deterministic", choices=("deterministic", "stochastic"))
    p.add_argument("--camera", default="frontview")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--fps", type=int, default=20)
    p.add_argument("--backend", default=None, help="egl or osmesa (default: $MUJOCO_GL, else egl, osmesa)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="output .mp4 or .gif (default runs/videos/<robot>_<task>.gif)")
    return p


def main(argv: list[str] | None = None) -> int:
    """CLI entry (impure: loads checkpoints, runs the env, writes a video)."""
    import jax
    import jax.numpy as jnp

    from manimorph_jax import checkpoint, config, evaluate, layout, scripted, train, xla_env
    from manimorph_jax.config import ConfigError

    xla_env.configure()  # no effect once a backend has started
    logging.getLogger("absl").setLevel(logging.WARNING)
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.robot not in layout.ROBOTS or args.task not in layout.TASKS:
            raise ConfigError(f"unknown robot/task {args.robot}/{args.task}; robots: "
                              f"{', '.join(layout.ROBOTS)}; tasks: {', '.join(layout.TASKS)}")
        if args.policy == "checkpoint":
            if args.ckpt is None:
                raise ConfigError("give a run directory / checkpoint, or --policy scripted|zero")
            loaded = evaluate.load_checkpoint(args.ckpt)
            cfg = loaded.cfg
            control = args.control or cfg.env.groups[0].control
        else:
            control = args.control or "osc"
            cfg = config.get_experiment(f"{args.robot.lower()}_{args.task}_{control}")
            loaded = None
        if control not in layout.CONTROLS:
            raise ConfigError(f"unknown control {control!r}; valid: {', '.join(layout.CONTROLS)}")
        if cfg.env.kind != "mjx":
            raise ConfigError(f"experiment {cfg.name} runs the {cfg.env.kind} env, which has no MuJoCo scene to render")
        if args.worlds < 1:
            raise ConfigError("--worlds must be >= 1")
        from manimorph_jax import env as env_lib
        from manimorph_jax import multi_env

        steps = args.steps or cfg.env.episode_length
        spec = multi_env.GroupSpec(robot=args.robot, task=args.task, control=control,
                                   batch=args.worlds, variant=args.variant)
        multi = multi_env.make_multi_env([spec], cfg=env_lib.EnvConfig(horizon=steps))
        env = train.MjxEnv(multi, reach_reward=cfg.env.reward == "reach")
        if loaded is not None:
            nets = train.make_networks(cfg, env)
            policy = evaluate.network_policy(nets, cfg.ppo)
            noise = jnp.asarray(1.0 if args.mode == "stochastic" else 0.0, jnp.float32)
            params = (loaded.params, loaded.normalizer, noise)
        else:
            fn = scripted.lift_policy if args.policy == "scripted" else scripted.zero_policy
            policy, params = evaluate.scripted_policy(fn), scripted.LiftParams()
        res, trace = rollout_video_data(env, policy, params, jax.random.PRNGKey(args.seed), steps,
                                        worlds=args.worlds)
        mj_model = multi.groups[0].env.scene.mj_model
        frames = np.concatenate([
            trace_frames(mj_model, trace, w, width=args.width, height=args.height,
                         camera=args.camera, backend=args.backend) for w in range(args.worlds)])
        out = Path(args.out or f"runs/videos/{args.robot}_{args.task}{'_' + args.variant if args.variant else ''}.gif")
        save_video(frames, out, args.fps)
    except (ConfigError, checkpoint.CheckpointError, RenderError, ValueError) as e:
        print(f"error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    print(f"wrote {out}: {len(frames)} frames, success {np.asarray(res.success).tolist()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["FrameRenderer", "RenderError", "add_markers", "add_skeleton", "arm_chain",
           "render_frames", "rollout_video_data", "save_video", "trace_frames"]
