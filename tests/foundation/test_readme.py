"""The README's Python API example runs as printed, and prints what the commands print."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_python_api_example_runs_and_pronks(capsys):
    section = README.read_text().split("## Python API", 1)[1]
    code, batch = re.findall(r"```python\n(.*?)```", section, re.S)[:2]
    assert len(code.strip().splitlines()) <= 10
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    exec(compile(batch, "README.md", "exec"), namespace)      # the batch example, on the first one's params
    speed_line, trials_line, batch_line = capsys.readouterr().out.splitlines()
    speed, epsilon = map(float, re.fullmatch(r"([\d.]+) m/s, specific resistance ([\d.]+)", speed_line).groups())
    assert 0.8 < speed < 1.2 and 1.3 < epsilon < 2.5          # the main job's figures (README: 0.95 m/s, 1.83)
    successes, trial_speed = re.fullmatch(r"(\d) of 3 runs, ([\d.]+) m/s", trials_line).groups()
    assert int(successes) >= 2 and 0.8 < float(trial_speed) < 1.2
    distances = [float(x) for x in batch_line.removesuffix(" m").split()]
    assert len(distances) == 3 and all(2.0 < x < 4.5 for x in distances)     # ~3.7 s pronking at ~0.9 m/s


def test_the_environment_example_pronks(capsys):
    """The environments' example: twenty Table 7 strides through ``rhex/Pronk-v0`` pronk at about Table 6's speed."""
    section = README.read_text().split("**Environments.**", 1)[1]
    code = re.findall(r"```python\n(.*?)```", section, re.S)[0]
    exec(compile(code, "README.md", "exec"), {})
    speed, fell = re.fullmatch(r"([\d.]+) m/s over [\d.]+ s, fell: (True|False)", capsys.readouterr().out.strip()).groups()
    assert fell == "False" and 0.6 < float(speed) < 1.2
