"""Errors the command line turns into one clear message and exit status 2."""


class InputError(ValueError):
    """Bad user input: a parameter, option or file that is out of range or malformed.

    The message names what was wrong and what is allowed. The command line
    prints it as ``rhex: error: <message>`` and exits with status 2 before
    writing anything.
    """


class ExperimentFailed(RuntimeError):
    """An experiment could not measure what it measures (e.g. the toes never left the floor)."""


class RunStopped(RuntimeError):
    """Why a run's log ended before its duration: ``time`` (s) and ``cause`` (one line)."""

    def __init__(self, time: float, cause: str, message: str):
        super().__init__(message)
        self.time = time
        self.cause = cause


class SimulationDiverged(RunStopped):
    """A simulation left the physically meaningful regime (NaN, body through the floor, energy blow-up)."""

    def __init__(self, time: float, cause: str):
        super().__init__(time, cause, f"simulation diverged at t = {time:.4f} s: {cause}")


class Interrupted(RunStopped):
    """The user interrupted the run (Ctrl-C); the log so far is kept and marked incomplete."""

    def __init__(self, time: float):
        super().__init__(time, "interrupted", f"interrupted at t = {time:.4f} s")


class RunInterrupted(KeyboardInterrupt):
    """Raised by :meth:`rhex.simulation.Simulation.run` on Ctrl-C, carrying the partial ``log``
    (``log.failure`` is an :class:`Interrupted`), so a command can write what ran before it exits 130."""

    def __init__(self, log):
        super().__init__(str(log.failure))
        self.log = log
