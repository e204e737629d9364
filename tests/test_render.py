"""Offscreen rendering of the exported scenes (C MuJoCo, no jit): image statistics and videos.

Frames are checked where things are projected: the cube's pixels are cube-red at the cube's
projected centre, Wipe's dirt markers show dirt-brown (or wiped-green) at theirs, the arm's
capsule skeleton covers pixels above the table, and moving the arm changes the frame.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from manimorph_jax import render, scenes

W, H = 160, 120


def _renderer(robot, task, camera="frontview"):
    # No skip without OpenGL: the Makefile installs Mesa's EGL where it is missing.
    return render.FrameRenderer(scenes.load_scene(robot, task).mj_model, W, H, camera=camera)


def _near(img, col, row, rgb, tol=40, r=1):
    patch = img[int(round(row)) - r:int(round(row)) + r + 1, int(round(col)) - r:int(round(col)) + r + 1]
    return np.all(np.abs(patch.reshape(-1, 3).astype(int) - np.asarray(rgb)) < tol)


def test_lift_frame_shows_cube_where_projected_and_the_arm():
    sc = scenes.load_scene("Sawyer", "lift")
    qpos = np.array(sc.spec.init_qpos)
    a = sc.spec.object_qpos_adr
    with _renderer("Sawyer", "lift") as fr:
        img = fr.render(qpos)
        bare = fr.render(qpos, skeleton=False)
        cube = fr.project(qpos[a:a + 3][None])[0]
        px = img[int(cube[1]), int(cube[0])].astype(int)
        assert px[0] > 80 and px[0] > 3 * max(px[1], px[2]), px  # rgba (0.5, 0, 0), lit
        # Moving the cube 10 cm along +y moves its pixels; the old spot shows the table.
        moved = qpos.copy()
        moved[a + 1] += 0.1
        img2 = fr.render(moved)
        cube2 = fr.project(moved[a:a + 3][None])[0]
        assert abs(cube2[0] - cube[0]) > 3
        assert img2[int(cube2[1]), int(cube2[0])][0] > 3 * max(img2[int(cube2[1]), int(cube2[0])][1:])
        old = img2[int(cube[1]), int(cube[0])].astype(int)
        assert old[1] > 60, old  # the table is yellow (rgba .5 .5 0): green channel present
        # The skeleton: the arm's joints project onto grey capsule pixels that the bare frame lacks.
        d = mujoco.MjData(fr.model)
        d.qpos[:] = qpos
        mujoco.mj_forward(fr.model, d)
        elbow = fr.project(d.xpos[fr.chain[len(fr.chain) // 2]][None])[0]
    assert len(fr.chain) >= 8
    e = img[int(elbow[1]), int(elbow[0])].astype(int)
    assert e.min() > 30 and abs(int(e[0]) - int(e[2])) < 60, e  # greyish
    assert np.abs(img.astype(int) - bare.astype(int)).sum() > 1000
    assert img.shape == (H, W, 3) and img.dtype == np.uint8


def test_wipe_markers_are_drawn_at_their_positions():
    sc = scenes.load_scene("Jaco", "wipe")
    m = sc.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    top = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "table_top")]
    markers = np.zeros((100, 3))
    markers[:2] = top + np.array([[0.05, -0.15, 0.0], [0.05, 0.15, 0.0]])
    wiped = np.zeros(100, bool)
    wiped[1] = True
    with _renderer("Jaco", "wipe", camera="birdview") as fr:
        img = fr.render(sc.spec.init_qpos, markers, wiped)
        px = fr.project(markers[:2])
    brown = (np.array(render.DIRT_RGBA[:3]) * 255).astype(int)
    dirt = img[int(px[0, 1]), int(px[0, 0])].astype(int)
    clean = img[int(px[1, 1]), int(px[1, 0])].astype(int)
    assert dirt[0] > dirt[2] + 20 and dirt[1] < dirt[0], (dirt, brown)  # brown: red > green > blue
    assert clean[1] > clean[2] and clean[1] >= clean[0] - 10, clean  # pale green (wiped)
    assert not np.allclose(dirt, clean, atol=20)


def test_unknown_camera_and_backend_are_one_line_errors():
    m = scenes.load_scene("Sawyer", "lift").mj_model
    with pytest.raises(render.RenderError, match="valid: egl, osmesa"):
        render.FrameRenderer(m, W, H, backend="vulkan")
    with _renderer("Sawyer", "lift") as fr:
        with pytest.raises(render.RenderError, match="valid: frontview"):
            fr.set_camera("nope")


def test_videos_gif_and_mp4(tmp_path):
    sc = scenes.load_scene("Sawyer", "lift")
    q = np.array(sc.spec.init_qpos)
    qs = np.stack([q] * 4)
    qs[:, sc.spec.object_qpos_adr + 2] += np.linspace(0, 0.1, 4)
    frames = render.render_frames(sc.mj_model, qs, width=W, height=H)
    assert frames.shape == (4, H, W, 3)
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).sum() > 0
    gif = render.save_video(frames, tmp_path / "v.gif", fps=10)
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == 4 and im.size == (W, H)
    pytest.importorskip("imageio_ffmpeg")
    mp4 = render.save_video(frames, tmp_path / "v.mp4", fps=10)
    assert mp4.stat().st_size > 500
    import imageio.v2 as imageio

    back = imageio.mimread(mp4)
    assert len(back) == 4 and back[0].shape == (H, W, 3)
    with pytest.raises(render.RenderError, match="valid: .gif, .mp4"):
        render.save_video(frames, tmp_path / "v.avi")
