"""``rhex video`` and ``--video``: a run's log drawn as an MP4 at real time, toes green on the ground."""

import json
import math
import shutil

import mujoco
import numpy as np

from rhex.model import side_view
from rhex.viewing import video
from rhex.viewing.run_folder import read_run

FPS = 30.0


def toe_pixel(footage, k, leg, width, height):
    """(column, row) of toe ``leg``'s centre in frame ``k``: MuJoCo's free camera (mjv_updateCamera) where the video
    puts it, azimuth 90 (looking along +y, x to the right), projected with the model's field of view."""
    m = footage.robot.model
    data = mujoco.MjData(m)
    data.qpos[:] = footage.qpos[k]
    mujoco.mj_kinematics(m, data)
    el = math.radians(side_view.ELEVATION)
    forward, up, right = np.array([0, math.cos(el), math.sin(el)]), np.array([0, -math.sin(el), math.cos(el)]), \
        np.array([1.0, 0, 0])
    lookat = np.array([data.qpos[footage.robot.kind.x_qpos], 0.0, footage.camera_z[k]])
    d = data.geom_xpos[footage.robot.toe_geoms[leg]] - (lookat - video.CAMERA_DISTANCE * forward)
    focal = height / 2 / math.tan(math.radians(m.vis.global_.fovy) / 2)
    return round(width / 2 + focal * (d @ right) / (d @ forward)), round(height / 2 - focal * (d @ up) / (d @ forward))


def test_a_sagittal_pronk_renders_at_real_time_with_its_toes_green_in_stance(short_pronk, run, video_frames, green):
    folder = short_pronk("sagittal")
    status, out, err = run("video", folder)
    assert status == 0, err
    frames = video_frames(folder / "video.mp4")
    run_s = json.loads((folder / "run.json").read_text())["simulated_time_s"]
    assert len(frames) == math.floor(run_s * FPS) == 45
    assert f"{len(frames)} frames at 30 fps" in out
    footage = video.Footage.of(read_run(folder), FPS)
    height, width, _ = frames[0].shape
    front = 0
    stance = np.flatnonzero(footage.contact[:, front])        # the frames drawn with the front toe down
    flight = np.flatnonzero(~footage.contact.any(axis=1))     # and with every toe in the air
    assert len(stance) and len(flight)
    for k, down in ((stance[-1], True), (flight[0], False)):
        col, row = toe_pixel(footage, k, front, width, height)
        box = frames[k][row - 3:row + 4, col - 3:col + 4]
        assert (green(box).mean() > 0.5) == down, (k, down, box.reshape(-1, 3).mean(axis=0))


def test_a_3d_pronk_renders_its_six_legs_green_in_stance_only(short_pronk, run, video_frames, green):
    folder = short_pronk("3d")
    status, out, err = run("video", folder, "--fps", "20")
    assert status == 0, err
    frames = video_frames(folder / "video.mp4")
    assert len(frames) == math.floor(1.5 * 20)
    footage = video.Footage.of(read_run(folder), 20.0)
    band = round(video.BAND * frames[0].shape[0])              # the overlay: its legend square is green too
    stance = np.flatnonzero(footage.contact.all(axis=1))
    flight = np.flatnonzero(~footage.contact.any(axis=1))
    assert green(frames[stance[0]][band:]).sum() > 100
    assert green(frames[flight[0]][band:]).sum() == 0


def test_bad_input_is_refused_and_nothing_is_written(short_pronk, refused, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(short_pronk("sagittal"), folder, ignore=shutil.ignore_patterns("*.mp4", "*.html"))
    written = folder / "video.mp4"
    refused(["video", tmp_path / "missing"], ["RUN_DIR", "does not exist"])
    (tmp_path / "empty").mkdir()
    refused(["video", tmp_path / "empty"], ["has no run.json"])
    refused(["video", folder, "--fps", "0"], ["--fps", "out of range"], out=written)
    refused(["video", folder, "--fps", "fast"], ["--fps", "not a number"], out=written)
    refused(["video", folder, "--width", "641"], ["--width", "odd"], out=written)
    refused(["video", folder, "--out", tmp_path / "video.avi"], ["--out", ".mp4"], out=tmp_path / "video.avi")
    (folder / "timeseries.parquet").unlink()
    refused(["video", folder], ["names the log timeseries.parquet"], out=written)


def test_video_on_a_run_command_writes_it_beside_the_log_in_the_folders_manifest(run, tmp_path, video_frames):
    out = tmp_path / "stand"
    status, stdout, err = run("simulate", "--duration", "0.5", "--video", "--out", out)
    assert status == 0, err
    assert len(video_frames(out / "video.mp4")) == 15 and "video.mp4: 15 frames" in stdout
    manifest = json.loads((out / ".rhex-outputs.json").read_text())["files"]
    assert "video.mp4" in manifest
    assert run("simulate", "--duration", "0.5", "--out", out)[0] == 0       # the next run removes it
    assert not (out / "video.mp4").exists()
    assert run("video", out)[0] == 0                                      # rhex video's file joins the manifest
    assert "video.mp4" in json.loads((out / ".rhex-outputs.json").read_text())["files"]
