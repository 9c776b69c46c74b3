"""The thesis's experiments, one module each behind one contract (:mod:`rhex.experiments.contract`)."""

from rhex.experiments.contract import Experiment, Result, load, names, register, rerun

__all__ = ["Experiment", "Result", "load", "names", "register", "rerun"]
