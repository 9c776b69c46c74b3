"""Fixtures shared by every test folder."""

import numpy as np
import pytest

from rhex.cli import main
from rhex.control import Controller


@pytest.fixture()
def run(capsys):
    """Run ``rhex ARGV...`` in-process; returns (exit status, stdout, stderr)."""

    def invoke(*argv):
        status = main.main([str(a) for a in argv])
        captured = capsys.readouterr()
        return status, captured.out, captured.err

    return invoke


@pytest.fixture()
def refused(run):
    """Run ``rhex ARGV...`` and check that it refused its input as main.py promises: exit status 2, nothing on
    stdout, exactly one line on stderr, starting ``rhex: error:`` and containing every one of ``words``, and
    ``out`` (when given) not created. Returns that line, for checks of its own."""

    def check(argv, words, out=None):
        status, stdout, stderr = run(*argv)
        assert status == 2, (status, stderr)
        assert stdout == ""
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("rhex: error:"), stderr
        assert all(w in lines[0] for w in words), (words, lines[0])
        if out is not None:
            assert not out.exists()
        return lines[0]

    return check


class RandomDuty(Controller):
    """Seeded uniform duties in [-amplitude, amplitude], new every period: at amplitude 1 the harshest input the
    plant allows, and the sharpest current steps there are."""

    name = "random"

    def __init__(self, amplitude: float = 1.0, seed: int = 0):
        super().__init__()
        self.amplitude = amplitude
        self.rng = np.random.default_rng(seed)

    def step(self, sensors):
        return self.rng.uniform(-self.amplitude, self.amplitude, 6)


@pytest.fixture
def random_duty():
    return RandomDuty
