"""The experiment contract: a new experiment is one module (here, one test file) and no command-line code.

The toy experiment drops a point mass from a height and times its fall; the command the driver builds
from its settings must take the height in cm, refuse out-of-range input with exit 2 and nothing written,
write its table and JSON (with what ran), and the JSON must reproduce the run.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import pytest

from rhex.cli.main import main
from rhex.errors import InputError
from rhex.experiments import contract
from rhex.experiments.contract import Experiment, Result, register
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting


@dataclass(frozen=True)
class FallSettings(Settings):
    height: float = setting(0.5, "m", "release height", edge="cm", low=0.0, high=10.0)
    drops: int = setting(3, "", "number of drops", low=1, low_open=False, high=100)
    wind: float = setting(0.0, "m/s", "uniform +- horizontal speed at release (seeded)", low=0.0, low_open=False)

    def check(self, name: Namer) -> None:
        if self.wind > 10 * self.height:
            raise InputError(f"{name.of('wind')} = {name.show('wind', self.wind)} is too strong for "
                             f"{name.of('height')} = {name.show('height', self.height)}")


@dataclass
class FallResult(Result):
    times: list[float]
    settings: dict

    stem = "toy_fall"
    title = "Toy fall"
    columns = ("drop", "fall_time_s")

    def rows(self) -> list[dict]:
        return [{"drop": i + 1, "fall_time_s": t} for i, t in enumerate(self.times)]

    def to_json(self) -> dict:
        return {"fall_time_s": self.times, "settings": self.settings}


def run_fall(params: RobotParams, settings: FallSettings, *, seed: int = 0, progress=None) -> FallResult:
    import numpy as np

    rng = np.random.default_rng(seed)
    g = params.sim.gravity
    times = []
    for i in range(settings.drops):
        rng.uniform(-1, 1)   # the wind does not change a fall time: only the draw order matters here
        times.append(math.sqrt(2 * settings.height / g))
        if progress:
            progress(i + 1, settings.drops)
    return FallResult(times, settings.to_dict())


@pytest.fixture(scope="module")
def toy() -> Experiment:
    yield register(Experiment(name="toy-fall", help="time a point mass's fall", description="A toy experiment.",
                              settings=FallSettings, run=run_fall, out="runs/toy-fall", progress="drop"))
    contract._REGISTRY.pop("toy-fall")        # the other tests see the built-in commands only


def test_a_registered_experiment_is_a_command_with_options_from_its_settings(toy, tmp_path, capsys):
    out = tmp_path / "fall"
    assert main(["toy-fall", "--height", "200", "--drops", "2", "--set", "sim.gravity=9.8", "--out", str(out),
                 "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["fall_time_s"] == [pytest.approx(math.sqrt(2 * 2.0 / 9.8))] * 2     # 200 cm under 9.8 m/s^2
    written = json.loads((out / "toy_fall.json").read_text())
    assert written["run"]["settings"] == {"height": 2.0, "drops": 2, "wind": 0.0}
    assert written["run"]["params"]["sim"]["gravity"] == 9.8
    assert (out / "toy_fall.csv").read_text().splitlines()[0] == "drop,fall_time_s"
    again = contract.rerun(out / "toy_fall.json")
    assert again.to_json() == {k: v for k, v in written.items() if k != "run"}


@pytest.mark.parametrize("argv, message", [
    (["--height", "2000"], "--height = 2000 cm is out of range; allowed: number > 0 and <= 1000 cm"),
    (["--drops", "0"], "--drops = 0 is out of range; allowed: whole number >= 1 and <= 100"),
    (["--wind", "6"], "--wind = 6 m/s is too strong for --height = 50 cm"),
    (["--drops", "two"], "argument --drops: 'two' is not a whole number"),
])
def test_bad_input_names_the_option_and_writes_nothing(toy, tmp_path, capsys, argv, message):
    out = tmp_path / "fall"
    assert main(["toy-fall", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_settings_from_a_file_and_in_code_are_checked_the_same(toy, tmp_path):
    file = tmp_path / "fall.toml"
    file.write_text("height = 1.5\nwind = 0.1\n")
    assert FallSettings.from_toml(file) == FallSettings(height=1.5, wind=0.1)
    file.write_text("height = 1.5\ngust = 3\n")
    with pytest.raises(InputError, match="unknown setting 'gust'"):
        FallSettings.from_toml(file)
    with pytest.raises(InputError, match="height = 20 m is out of range"):
        FallSettings(height=20.0).validate()
    assert [row["key"] for row in FallSettings.describe()] == ["height", "drops", "wind"]


@pytest.fixture()
def batched_toy():
    """A toy experiment run as batches: its command takes --workers, and run() records the workers it got."""
    got = []

    def run_batch(params, settings, *, seed=0, progress=None, workers=1):
        got.append(workers)
        return run_fall(params, settings, seed=seed, progress=progress)

    register(Experiment(name="toy-batch", help="time point masses' falls, in batches", description="A toy batch.",
                        settings=FallSettings, run=run_batch, batched=True))
    yield got
    contract._REGISTRY.pop("toy-batch")


def test_a_batched_experiment_takes_workers_and_its_run_gets_them(batched_toy, toy, capsys):
    cpus = len(os.sched_getaffinity(0))
    with pytest.raises(SystemExit):
        main(["toy-batch", "--help"])
    shown = " ".join(capsys.readouterr().out.split())
    assert ("--workers N threads that run the simulations' batches (default: the CPUs this process may use, "
            f"here {cpus}); the results do not depend on it") in shown
    assert main(["toy-batch", "--workers", "3", "--json"]) == 0
    assert main(["toy-batch", "--json"]) == 0
    assert batched_toy == [3, cpus]
    for bad in ("0", "-2", "two"):
        assert main(["toy-batch", "--workers", bad]) == 2
        assert f"argument --workers: {bad!r} is not a whole number of threads, 1 or more" in capsys.readouterr().err
    assert main(["toy-fall", "--workers", "2"]) == 2                  # not batched: no --workers
    assert "unrecognized arguments: --workers 2" in capsys.readouterr().err
    assert batched_toy == [3, cpus]


def test_a_built_in_experiment_takes_its_help_line_from_the_table():
    assert contract.load("slip").help == contract.MODULES["slip"][1]
    with pytest.raises(ValueError, match="is not the one in contract.MODULES"):
        register(Experiment(name="slip", help="another line", description="", settings=FallSettings, run=run_fall))
    assert contract.load("slip").help == contract.MODULES["slip"][1]


# settings numbers that are counts or ratios, not quantities with a unit
UNITLESS = {"drops", "runs", "trials", "long_trials", "samples", "split", "duty", "gain_scale", "unit_seed",
            "log_every", "budget", "seeds", "newton", "grid", "rough_runs"}


@pytest.mark.parametrize("name", contract.names())
def test_every_experiment_declares_its_settings_with_units_ranges_and_sources(name):
    """Every field carries a doc (with its source) and a unit entry; the defaults pass their own checks; the
    settings survive the round trip through plain data (what run.json records and --settings reads)."""
    import dataclasses

    experiment = contract.load(name)
    defaults = experiment.settings()

    def fields(settings):
        for f in dataclasses.fields(settings):
            value = getattr(settings, f.name)
            yield f, value
            if isinstance(value, Settings):
                yield from fields(value)

    for f, value in fields(defaults):
        m = f.metadata
        assert m.get("doc"), f"{name}: field {f.name} has no setting() doc"
        if isinstance(value, (int, float)) and not isinstance(value, bool) and m["choices"] is None:
            assert m["low"] is not None or m["high"] is not None, f"{name}: number {f.name} has no allowed range"
            assert m["unit"] or f.name in UNITLESS, f"{name}: number {f.name} has no unit"
    defaults.validate()
    assert experiment.settings.from_dict(json.loads(json.dumps(defaults.to_dict()))) == defaults
