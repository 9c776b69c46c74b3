"""A video of a run from its log (``rhex video RUN_DIR``; ``--video`` on the run commands).

The model is rebuilt from ``run.json`` (the robot's parameters, terrain and model kind, :func:`rhex.model.build_model`)
and posed, frame by frame, from the log's columns: the body's position and attitude (x, z, pitch; in 3D also
y, roll and yaw, the z-y'-x'' Euler angles of :meth:`rhex.simulation.RunLog.body_pose`), each leg's hip
angle and spring compression, interpolated linearly to the frame's time (the log file keeps every
``log_every``-th row, 100 Hz by default). MuJoCo's offscreen renderer (:class:`mujoco.Renderer`, on EGL)
draws a side view from the robot's right whose camera follows the body; a toe on the ground (the log's
``<leg>_contact``, at the nearest row) is drawn green. A band at the top shows the time, the forward speed
(over the last 0.5 s) and each leg's controller state (Fig. 39's for the pronk, Fig. 3's clock for the
walk). Frames are encoded as H.264 MP4 by imageio-ffmpeg; the file is written under a temporary name
and renamed (:mod:`rhex.files`).

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported: the command line sets it to ``egl`` (if unset)
before anything imports MuJoCo; so does importing this module, if it comes first.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time as clock
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

if sys.platform.startswith("linux"):
    os.environ.setdefault("MUJOCO_GL", "egl")     # headless: MuJoCo's EGL context, not a window

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from scipy.ndimage import uniform_filter1d  # noqa: E402

from rhex import files  # noqa: E402
from rhex.errors import ExperimentFailed, InputError  # noqa: E402
from rhex.experiments.contract import Experiment, Progress, Result, register  # noqa: E402
from rhex.model import RobotModel, build_model  # noqa: E402
from rhex.model.side_view import CONTACT_RGBA, SideView  # noqa: E402
from rhex.settings import Namer, Settings, setting  # noqa: E402
from rhex.viewing.run_folder import RunFolder, read_run  # noqa: E402

VIDEO_FILE = "video.mp4"
SPEED_WINDOW = 0.5                         # s: the overlay's speed is the mean over this long (a hop lasts ~0.2 s)
CAMERA_DISTANCE = 0.9                      # m from the point looked at (the 0.4 m body fills a third of the width)
CAMERA_SMOOTHING = 0.5                     # s: the camera's height follows the body's averaged over this long
BAND = 0.1                                 # of the frame height: the overlay band at the top
MAX_WIDTH, MAX_HEIGHT = 1280, 720          # the scene's offscreen buffer (rhex.model.scene)
# Drawn in software here (Mesa's llvmpipe through EGL): no multisampling and a 1024-pixel shadow map, and no floor
# reflection, take a 960x540 frame from 205 to 47 ms (chosen: a 10 s run renders in well under a minute)


def state_names(experiment: str) -> tuple[str, ...]:
    """The controller's state names of the runs ``experiment`` makes (the log's ``leg<i>_state`` codes index them);
    none for an experiment not known here."""
    if experiment == "pronk":
        from rhex.control.pronk import STATES
        return STATES
    if experiment == "walk":
        from rhex.control.tripod import STATES
        return STATES
    if experiment == "simulate":
        from rhex.control.stand import HoldPosture
        return HoldPosture.state_names
    return ()


@dataclass(frozen=True)
class VideoSettings(Settings):
    """Which run, where the video goes, and how it is drawn."""

    run_dir: Path | None = setting(None, "", "the run's folder: run.json and its log (rhex simulate, pronk or walk "
                                   "--out)", optional=True, flag="run_dir", metavar="RUN_DIR")
    out: Path | None = setting(None, "", f"video file to write (MP4; default RUN_DIR/{VIDEO_FILE})", optional=True,
                               output=True, metavar="FILE.mp4")
    fps: float = setting(30.0, "Hz", "frames per second of the video", high=120.0)
    speed: float = setting(1.0, "s/s", "playback speed, simulated seconds per second of video: 1 real time, 0.25 "
                                       "four times slower", low=0.01, low_open=False, high=10.0)
    width: int = setting(960, "px", "frame width (even)", low=64, low_open=False, high=MAX_WIDTH)
    height: int = setting(540, "px", "frame height (even)", low=64, low_open=False, high=MAX_HEIGHT)

    def check(self, name: Namer) -> None:
        for what in ("width", "height"):
            if getattr(self, what) % 2:
                raise InputError(f"{name.of(what)} = {getattr(self, what)} is odd; H.264 video needs an even number "
                                 f"of pixels")
        if self.out is not None and self.out.suffix.lower() != ".mp4":
            raise InputError(f"{name.of('out')} {self.out}: give a file name ending in .mp4")

    @property
    def file(self) -> Path:
        """The video file: ``out``, or ``video.mp4`` in the run's folder."""
        return self.out if self.out is not None else Path(self.run_dir) / VIDEO_FILE


@dataclass
class Footage:
    """What each frame shows: its time, the model's qpos, which toes are down, the speed and the overlay's
    state line (computed from the log before anything is drawn)."""

    robot: RobotModel
    times: np.ndarray            # (frames,) s of simulated time
    qpos: np.ndarray             # (frames, nq)
    contact: np.ndarray          # (frames, model legs) bool
    speed: np.ndarray            # (frames,) m/s, the mean over the last SPEED_WINDOW
    camera_z: np.ndarray         # (frames,) m, the height the camera looks at
    states: list[str]            # (frames,) the legs' controller states, grouped
    title: str

    @classmethod
    def of(cls, run: RunFolder, fps: float, speed: float = 1.0) -> "Footage":
        """The frames of ``run`` at ``fps`` frames per second of video, ``speed`` s of simulated time per second."""
        frames = int(np.floor(run.duration * fps / speed + 1e-9))
        if frames < 1:
            raise InputError(f"the run lasts {run.duration:g} s: too short for one frame at {fps:g} fps; allowed: a "
                             f"run of at least {speed / fps:.3g} s at this frame rate")
        robot = build_model(run.params, run.kind)
        columns, t = run.columns, run.time
        missing = sorted(set(_pose_columns(robot)) - set(columns))
        if missing:
            raise InputError(f"RUN_DIR {run.path}: the log {run.log_file.name} has no column {missing[0]}: not a log "
                             f"of rhex simulate, pronk or walk")
        times = np.arange(frames) * speed / fps
        nearest = _nearest(t, times)
        x = np.interp(times, t, columns["x_m"])
        back = np.maximum(times - SPEED_WINDOW, 0.0)
        elapsed = times - back
        mean_speed = np.divide(x - np.interp(back, t, columns["x_m"]), elapsed, out=np.zeros_like(x), where=elapsed > 0)
        step = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
        smooth_z = uniform_filter1d(columns["z_m"], size=max(1, int(round(CAMERA_SMOOTHING / step))), mode="nearest")
        names = state_names(run.experiment)
        codes = np.column_stack([columns[f"leg{i + 1}_state"] for i in range(6)]).astype(int)
        return cls(robot=robot, times=times, qpos=_qpos(robot, columns, times), contact=run.contact()[nearest],
                   speed=mean_speed, camera_z=np.interp(times, t, smooth_z),
                   states=[_state_line(codes[k], names) for k in nearest],
                   title=f"rhex {run.experiment}, {run.kind.name} model")


def _pose_columns(robot: RobotModel) -> list[str]:
    """The log columns a frame is drawn from: the model's pose, the toes' contacts, the legs' states."""
    body = ["x_m", "z_m", "pitch_rad"] if robot.kind.planar else ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad",
                                                                  "yaw_rad"]
    return [*body, *(f"leg{_motor_of(robot, j) + 1}_angle_rad" for j in range(robot.n_legs)),
            *(f"{leg}_compression_m" for leg in robot.leg_names), *(f"{leg}_contact" for leg in robot.leg_names),
            *(f"leg{i + 1}_state" for i in range(6))]


def _motor_of(robot: RobotModel, leg: int) -> int:
    """The first motor (0-5) driving model leg ``leg`` (a sagittal leg is a pair: motors 1 and 4 drive the front)."""
    return int(np.flatnonzero(robot.motor_to_joint == leg)[0])


def _qpos(robot: RobotModel, columns: dict[str, np.ndarray], times: np.ndarray) -> np.ndarray:
    """(frames, nq): the model's joint positions at ``times`` from the log's named columns (the inverse of
    :meth:`rhex.simulation.RunLog.body_pose` and the leg columns of :meth:`~rhex.simulation.RunLog.columns`)."""
    from scipy.spatial.transform import Rotation

    m, t = robot.model, columns["time_s"]

    def at(name: str, values: np.ndarray | None = None) -> np.ndarray:
        return np.interp(times, t, columns[name] if values is None else values)

    def joint(name: str) -> int:
        return int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)])

    q = np.zeros((len(times), m.nq))
    if robot.kind.planar:
        for name, column in (("root_x", "x_m"), ("root_z", "z_m"), ("root_pitch", "pitch_rad")):
            q[:, joint(name)] = at(column)
    else:
        root = joint("root")
        q[:, root:root + 3] = np.column_stack([at("x_m"), at("y_m"), at("z_m")])
        angles = np.column_stack([at(a, np.unwrap(columns[a])) for a in ("yaw_rad", "pitch_rad", "roll_rad")])
        q[:, root + 3:root + 7] = Rotation.from_euler("ZYX", angles).as_quat(scalar_first=True)
    for j, leg in enumerate(robot.leg_names):
        q[:, robot.hip_qpos[j]] = at(f"leg{_motor_of(robot, j) + 1}_angle_rad")
        q[:, robot.spring_qpos[j]] = at(f"{leg}_compression_m")
    return q


def _nearest(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """For each of ``times``, the index of the nearest of the sorted ``t``."""
    right = np.clip(np.searchsorted(t, times), 1, len(t) - 1) if len(t) > 1 else np.zeros(len(times), dtype=int)
    if len(t) == 1:
        return right
    left = right - 1
    return np.where(times - t[left] <= t[right] - times, left, right)


def _state_line(codes: np.ndarray, names: tuple[str, ...]) -> str:
    """The six legs' states, legs in one state together: ``legs 1 2 4 5: flight   legs 3 6: stance_1``."""
    groups: dict[int, list[int]] = {}
    for leg, code in enumerate(codes, 1):
        groups.setdefault(int(code), []).append(leg)
    return "   ".join(f"leg{'s' if len(legs) > 1 else ''} {' '.join(map(str, legs))}: "
                       f"{names[code] if 0 <= code < len(names) else f'state {code}'}" for code, legs in groups.items())


class _Overlay:
    """The text band at the top of a frame (Pillow's scalable default font)."""

    def __init__(self, height: int):
        from PIL import ImageFont

        self.band = max(2, int(round(BAND * height)) // 2 * 2)
        self.size = max(8, self.band * 2 // 5)
        self.font = ImageFont.load_default(size=self.size)

    def draw(self, frame: np.ndarray, lines: tuple[str, str], swatch: str) -> None:
        """Darken the band of ``frame`` (in place) and write two lines on it, a green square and ``swatch`` at the
        right of the first."""
        from PIL import Image, ImageDraw

        band = frame[: self.band]
        band[:] = band // 3
        image = Image.fromarray(band)
        pen = ImageDraw.Draw(image)
        pad = max(2, self.size // 4)
        pen.text((pad, pad), lines[0], font=self.font, fill=(255, 255, 255))
        pen.text((pad, pad + self.size + pad), lines[1], font=self.font, fill=(220, 220, 220))
        right = image.width - pad - int(pen.textlength(swatch, font=self.font))
        box = (right - pad - self.size, pad + 1, right - pad, pad + 1 + self.size)
        pen.rectangle(box, fill=tuple(int(255 * c) for c in CONTACT_RGBA[:3]))
        pen.text((right, pad), swatch, font=self.font, fill=(255, 255, 255))
        band[:] = np.asarray(image)


def render(footage: Footage, path: Path, *, fps: float, width: int, height: int,
           progress: Callable[[int, int], None] | None = None) -> None:
    """Draw ``footage``'s frames and encode them into the MP4 file ``path`` (``progress(done, frames)`` after each)."""
    import imageio_ffmpeg

    robot = footage.robot
    model = robot.model
    try:
        view = SideView(robot, width, height, CAMERA_DISTANCE)
    except RuntimeError as exc:
        raise ExperimentFailed(str(exc)) from None
    overlay = _Overlay(height)
    root = int(model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "root")]) \
        if not robot.kind.planar else None
    writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, codec="libx264", quality=6,
                                         macro_block_size=2, ffmpeg_log_level="error",
                                         output_params=["-threads", "1", "-movflags", "+faststart"])
    writer.send(None)
    try:
        for k, t in enumerate(footage.times):
            data = view.pose(footage.qpos[k])
            lookat = (data.qpos[robot.kind.x_qpos], 0.0 if root is None else data.qpos[root + 1], footage.camera_z[k])
            frame = view.frame(footage.contact[k], lookat)
            overlay.draw(frame, (f"t = {t:5.2f} s    speed {footage.speed[k]:5.2f} m/s    {footage.title}",
                                 footage.states[k]), "toe on the ground")
            writer.send(frame)
            if progress is not None:
                progress(k + 1, len(footage.times))
    finally:
        writer.close()
        view.close()


@dataclass
class Video(Result):
    """A run's video, rendered and encoded into a scratch folder by :func:`video`; :meth:`write` puts it in place
    (atomically, :mod:`rhex.files`), so that a failed or interrupted run leaves no video file."""

    settings: VideoSettings
    frames: int
    render_s: float                     # wall time of drawing and encoding
    scratch: tempfile.TemporaryDirectory = field(repr=False)

    @property
    def encoded(self) -> Path:
        return Path(self.scratch.name) / VIDEO_FILE

    def to_json(self) -> dict[str, Any]:
        s = self.settings
        return {"run_dir": str(s.run_dir), "file": str(s.file), "frames": self.frames, "fps": s.fps,
                "duration_s": self.frames / s.fps, "speed": s.speed, "width": s.width, "height": s.height,
                "size_bytes": self.size_bytes, "render_s": self.render_s}

    @property
    def size_bytes(self) -> int:
        return (self.encoded if self.encoded.exists() else self.settings.file).stat().st_size

    def report(self) -> str:
        r = self.to_json()
        return (f"wrote {r['file']}: {r['frames']} frames at {r['fps']:g} fps ({r['duration_s']:.2f} s of video, "
                f"{r['width']}x{r['height']}, {r['size_bytes'] / 1e6:.1f} MB), rendered in {r['render_s']:.1f} s")

    def write(self, out: Path | None) -> list[Path]:
        path = self.settings.file
        if self.encoded.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            with self.encoded.open("rb") as source, files.atomic_open(path, "wb") as target:
                shutil.copyfileobj(source, target)
            self.encoded.unlink()
        return [path]


def video(params: None, settings: VideoSettings, *, seed: int = 0, progress: Progress | None = None) -> Video:
    """Read the run, plan its frames (every input is checked before anything is drawn), draw and encode them into
    a scratch folder; the returned :class:`Video`'s ``write`` puts the file in place."""
    if settings.run_dir is None:
        raise InputError("video needs a run's folder (RUN_DIR)")
    footage = Footage.of(read_run(settings.run_dir), settings.fps, settings.speed)
    scratch = tempfile.TemporaryDirectory(prefix="rhex-video-")
    start = clock.perf_counter()
    try:
        render(footage, Path(scratch.name) / VIDEO_FILE, fps=settings.fps, width=settings.width,
               height=settings.height, progress=progress)
    except BaseException:
        scratch.cleanup()
        raise
    return Video(settings, len(footage.times), clock.perf_counter() - start, scratch)


def write_video(run_dir: Path, *, progress: Progress | None = None, **options: Any) -> Video:
    """Render ``run_dir``'s video beside its log (``video.mp4``; ``options``: the other fields of
    :class:`VideoSettings`): what ``--video`` on a run command does."""
    settings = VideoSettings(run_dir=Path(run_dir), **options)
    settings.validate()
    result = video(None, settings, progress=progress)
    result.write(None)
    return result


EXPERIMENT = register(Experiment(
    name="video",
    description=f"Render a run's log as an MP4 video ({VIDEO_FILE} in RUN_DIR, or --out FILE): the rebuilt model "
                "seen from the robot's right by a camera that follows it, toes green while on the ground, and a band "
                "with the time, the forward speed and each leg's controller state. Real time at --fps frames per "
                "second unless --speed says otherwise.",
    settings=VideoSettings, run=video, robot=False, seed=False, progress="frame"))
