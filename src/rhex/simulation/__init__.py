"""The 1 kHz simulation runner, its log and the record of each run's provenance."""

from rhex.simulation.log import RunLog
from rhex.simulation.runner import BodyState, InitialState, Simulation

__all__ = ["BodyState", "InitialState", "RunLog", "Simulation"]
