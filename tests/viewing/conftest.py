"""Run folders to view: short pronks written as the run commands write them, made once per test session."""

from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from rhex.cli import main
from rhex.control.pronk import PronkController
from rhex.params import load_params
from rhex.simulation import Simulation
from rhex.simulation.provenance import run_record
from rhex.simulation.record import write_run

SHORT_S = 1.5       # s: a pronk's first hops (PronkSettings needs 3.7 s; the controller alone does not)


@pytest.fixture(scope="session")
def short_pronk(tmp_path_factory):
    """``short_pronk(kind)``: the folder of a SHORT_S pronk on the ``kind`` model ("sagittal" or "3d"): ``run.json``
    and its 100 Hz log, as ``rhex pronk`` writes them (with no summary: the gait has not settled yet)."""
    made = {}

    def folder(kind: str) -> Path:
        if kind not in made:
            made[kind] = path = tmp_path_factory.mktemp(f"pronk-{kind}")
            params = load_params(legs="four-bar")
            log = Simulation(params, kind, seed=0).run(PronkController(params, start_time=0.2), SHORT_S)
            record = run_record(params, seed=0, command=["test"], experiment="pronk",
                                settings={"model": kind, "format": "parquet", "log_every": 10})
            write_run(path, log, record, summary=None)
        return made[kind]

    return folder


@pytest.fixture(scope="session")
def pronk_folder(tmp_path_factory):
    """The folder of ``rhex pronk --duration 3.7 --video``: the shortest pronk the command runs, its video beside."""
    path = tmp_path_factory.mktemp("pronk") / "run"
    status = main.main(["pronk", "--duration", "3.7", "--video", "--out", str(path)])
    assert status in (0, 3), status        # 3: the steady gait failed; the folder is written all the same
    return path


@pytest.fixture(scope="session")
def pronk_report(pronk_folder):
    """``rhex report`` of ``rhex pronk --duration 3.7 --video``'s folder: the page's path."""
    assert main.main(["report", str(pronk_folder)]) == 0
    return pronk_folder / "report.html"


@pytest.fixture(scope="session")
def video_frames():
    """``video_frames(path)``: the decoded RGB frames of an MP4 file."""
    def decode(path: Path) -> list[np.ndarray]:
        reader = imageio_ffmpeg.read_frames(str(path))
        meta = next(reader)
        width, height = meta["size"]
        return [np.frombuffer(frame, np.uint8).reshape(height, width, 3) for frame in reader]

    return decode


@pytest.fixture(scope="session")
def green():
    """``green(pixels)``: where pixels are the video's toe-on-the-ground green (nothing else in the scene is green)."""
    def mask(pixels: np.ndarray) -> np.ndarray:
        p = pixels.astype(int)
        return (p[..., 1] > p[..., 0] + 40) & (p[..., 1] > p[..., 2] + 40)

    return mask
