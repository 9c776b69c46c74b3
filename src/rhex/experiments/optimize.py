"""A resumable search over the pronk's parameters (the thesis tuned Table 7 by hand, §4.6), on one machine or a
Ray cluster.

The search space is the settings' own metadata: every field of the gait (both groups' Table 7 values), the
servo gains and, for the closed loop, its speed gains that declares a ``search`` range
(:func:`rhex.settings.setting`). A trial is judged on ``seeds`` seeded speed trials
(:mod:`rhex.experiments.speed_trials`, run as one batch) of those settings, seeded ``HELD_OUT`` + the study's
seed, so that ``rhex speed-trials --settings best.toml`` and ``rhex robustness`` (seed 0 by default) judge the best
settings on runs the study never saw:

* ``efficiency``: minimise the mean specific resistance; feasible when every seed succeeds at a mean speed
  of at least ``MIN_SPEED``;
* ``speed``: maximise the mean speed; feasible when every seed succeeds;
* ``robustness``: maximise the worst case of the robustness table (:mod:`rhex.experiments.robustness`, its
  sagittal uncommanded cases, ``seeds`` runs each of ``ROBUSTNESS_S`` s); among equal worst cases, the higher
  mean success rate over the cases (:func:`robustness_objective`: the worst case first, exactly, so that a
  table whose worst case is 0 / ``seeds``, as every one is today, still shows the sampler a slope).

Every objective also needs the rated hip speed (Table 9's 31.76 rad/s) above both protraction speeds, and
the drives' continuous current (§2.3's 10 A) above every motor's RMS current over the trials. An infeasible
trial's objective is its penalty: ``PENALTY`` plus how far it missed (failed seeds, the speed short of
``MIN_SPEED``), so that the samplers see a slope toward the feasible region.

Samplers: Optuna's TPE or CMA-ES (``sampler``), seeded. The search runs in rounds of ``workers`` trials: it
asks for a round, runs it in parallel, and tells the results in trial order, and each round's sampler is
seeded by the study's seed and the number of trials finished, so a study with the same seed proposes the
same trials, whatever runs them and however often it was interrupted. The first trial is Table 7 itself
(and the closed loop's defaults), or the settings file ``around``; ``span`` narrows every range to that fraction
of it about this first trial, to refine a study's best (a CMA-ES study over the whole ranges finds few feasible
trials).

Durable: the study lives in an Optuna journal file (``study``), appended as each trial starts and ends. A
process killed at any moment (kill -9) and run again with the same command resumes it: the finished trials
stay, and a trial that was running is failed and asked again with the same parameters (or, killed while they
were being proposed, proposed again by the round's seeded sampler), so none is lost and none repeated.

Distributed: the trials run as Ray tasks with ``--ray ADDRESS`` (or ``RAY_ADDRESS``; ``local`` starts a Ray
instance here), otherwise on a local process pool of ``workers``. The same function runs a trial in both.
"""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
import os
import signal
import socket
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rhex.control.closed_loop import ClosedLoopSettings
from rhex.control.pronk import PronkGait, ServoGains
from rhex.errors import InputError
from rhex.experiments.contract import Experiment, Progress, Result, register
from rhex.experiments.speed_trials import CONTROLLERS, TABLE6, SpeedTrialSettings, speed_trials
from rhex.params import RobotParams
from rhex.settings import Namer, Settings, setting
from rhex.tables import format_table

OBJECTIVES = ("efficiency", "speed", "robustness")
SAMPLERS = ("tpe", "cmaes")
MIN_SPEED = 1.0           # m/s: the efficiency objective's speed floor (issue 17)
PENALTY = 100.0           # an infeasible trial's objective, before how far it missed
ROBUSTNESS_S = 15.0       # s: each robustness run of the robustness objective (chosen: some 70 hops)
TRIAL_TIMEOUT = 8.0       # s: each speed trial's timeout (chosen: the 4 m course takes ~4.5 s at 1 m/s)
HELD_OUT = 1000           # a trial's runs are seeded this + the study's seed (module docstring)
TABLE7_REPRODUCTION = {"speed_mps": 0.99, "specific_resistance": 1.71}   # README: rhex speed-trials --runs 25


@dataclass(frozen=True)
class OptimizeSettings(Settings):
    """What to optimise, on what, how many trials, and where the study lives."""

    objective: str = setting("efficiency", "", "efficiency: least specific resistance at >= 1 m/s; speed: the "
                             "highest speed; robustness: the best worst case of the robustness table",
                             choices=OBJECTIVES)
    controller: str = setting("table7", "", "the pronk whose settings are searched", choices=CONTROLLERS)
    budget: int = setting(50, "", "trials in the study in all (a resumed study runs what is left)", low=1,
                          low_open=False, high=100000, metavar="TRIALS")
    seeds: int = setting(4, "", "seeded runs judging each trial, run as one batch", low=1, low_open=False, high=64)
    study: Path = setting(Path("runs/optimize.journal"), "", "the study's journal file (created, or resumed)",
                          output=True, metavar="PATH")
    sampler: str = setting("tpe", "", "tpe: Optuna's tree-structured Parzen estimator; cmaes: CMA-ES",
                           choices=SAMPLERS)
    ray: str | None = setting(None, "", "run the trials as Ray tasks on this cluster (an address, or local to start "
                              "one here; default: $RAY_ADDRESS, else a local process pool)", optional=True,
                              metavar="ADDRESS")
    around: Path | None = setting(None, "", "a settings file (as the speed trials take, e.g. a study's best.toml) "
                                  "whose searched values centre the search and are its first trial (default: "
                                  "Table 7 and the chosen gains)", optional=True, metavar="FILE")
    span: float = setting(1.0, "1", "each parameter's searched range, as a fraction of its declared range, centred "
                          "on the centre and cut at the declared range (1: the whole range)", high=1.0)

    def check(self, name: Namer) -> None:
        if self.study.suffix != ".journal":
            raise InputError(f"{name.of('study')} = {str(self.study)!r}: an Optuna journal file; allowed: a path "
                             "ending in .journal")
        if self.study.exists() and self.study.is_dir():
            raise InputError(f"{name.of('study')} = {str(self.study)!r} is a folder; allowed: a journal file")
        given = None if self.around is None else SpeedTrialSettings.from_toml(self.around).controller
        if given not in (None, self.controller):
            raise InputError(f"{name.of('around')} = {str(self.around)!r} holds settings of the {given} pronk; "
                             f"allowed: a file of the {self.controller} pronk's settings ({name.of('controller')})")
        centre = self.centre()
        for knob in search_space(self.controller):
            if not knob.low <= centre[knob.name] <= knob.high:
                raise InputError(f"{name.of('around')} = {str(self.around)!r}: {knob.name} = {centre[knob.name]:.6g} "
                                 f"lies outside its searched range; allowed: {knob.low:.6g} to {knob.high:.6g} "
                                 f"{knob.unit}")
        if self.study.is_file():                   # resuming: the study's own trial length, sampler and ranges
            _check_journal(self.study, name.of("study"))
            _refuse_another(_stored_attrs(self), self, seed=None)

    def centre(self) -> dict[str, float]:
        """The searched fields' values the search is centred on: ``around``'s, else the defaults."""
        if self.around is None:
            return baseline(self.controller)
        given = SpeedTrialSettings.from_toml(self.around)
        return {k.name: float(_get(given, k.name)) for k in search_space(self.controller)}

    def knobs(self) -> list[Knob]:
        """The searched parameters with their ranges: ``span`` of each declared range about :meth:`centre`."""
        centre = self.centre()
        knobs = []
        for k in search_space(self.controller):
            half = 0.5 * self.span * (k.high - k.low)
            knobs.append(dataclasses.replace(k, low=max(k.low, centre[k.name] - half),
                                             high=min(k.high, centre[k.name] + half)))
        return knobs


@dataclass(frozen=True)
class Knob:
    """One searched setting: its dotted name in the speed trials' settings, range (SI) and unit."""

    name: str
    low: float
    high: float
    unit: str


def search_space(controller: str) -> list[Knob]:
    """The fields with a ``search`` range: the gait's (both groups), the servo gains, the closed loop's."""
    groups: list[tuple[str, type]] = [("gait.front", PronkGait().front), ("gait.back", PronkGait().back),
                                      ("gains", ServoGains())]
    if controller == "closed-loop":
        groups.append(("closed_loop", ClosedLoopSettings()))
    knobs = []
    for prefix, values in groups:
        for f in dataclasses.fields(values):
            search = f.metadata.get("search")
            if search is not None:
                knobs.append(Knob(f"{prefix}.{f.name}", float(search[0]), float(search[1]), f.metadata["unit"]))
    return knobs


def baseline(controller: str) -> dict[str, float]:
    """The defaults of the searched fields: Table 7 and the chosen gains."""
    s = SpeedTrialSettings(controller=controller)
    return {k.name: float(_get(s, k.name)) for k in search_space(controller)}


def _get(settings: Settings, dotted: str) -> Any:
    value: Any = settings
    for part in dotted.split("."):
        value = getattr(value, part)
    return value


def trial_settings(controller: str, values: dict[str, float], seeds: int) -> SpeedTrialSettings:
    """The speed trials of one trial's values."""
    return SpeedTrialSettings(runs=seeds, timeout=TRIAL_TIMEOUT, controller=controller).with_changes(values)


def evaluate(params: RobotParams, objective: str, controller: str, values: dict[str, float], seeds: int,
             seed: int) -> dict:
    """One trial (module docstring): its measurements, constraints and objective (to minimise). Runs in a worker
    process or a Ray task, on one thread."""
    started = time.perf_counter()
    settings = trial_settings(controller, values, seeds)
    hip_limit = params.motor.max_hip_speed
    fastest = max(_get(settings, f"gait.{g}.speed_{i}") for g in ("front", "back") for i in (1, 2))
    out: dict[str, Any] = {"hip_speed_ok": fastest <= hip_limit}
    if not out["hip_speed_ok"]:
        out.update(objective=PENALTY + 10.0 * (fastest / hip_limit - 1.0), feasible=False, successes=0, runs=seeds,
                   wall_s=time.perf_counter() - started)
        return out
    trials = speed_trials(params, settings, seed=HELD_OUT + seed)
    stats = trials.statistics
    rms = _rms_current(trials)
    out.update(successes=stats["successes"], runs=seeds, speed_mps=_finite(stats["speed_mps"]["mean"]),
               specific_resistance=_finite(stats["specific_resistance"]["mean"]), rms_current_a=rms,
               current_ok=rms <= params.drive.continuous_current)
    all_good = stats["successes"] == seeds and out["current_ok"]
    missed = (seeds - stats["successes"]) + (0.0 if out["current_ok"] else rms / params.drive.continuous_current)
    speed = out["speed_mps"] if all_good else 0.0       # the successes' mean: only when every seed succeeded
    if objective == "efficiency":
        feasible = all_good and speed >= MIN_SPEED
        out["objective"] = out["specific_resistance"] if feasible else PENALTY + missed + max(MIN_SPEED - speed, 0.0)
    elif objective == "speed":
        feasible = all_good
        out["objective"] = -speed if feasible else PENALTY + missed
    else:
        cases = _case_rates(params, controller, values, seeds, HELD_OUT + seed)
        out["robustness_cases"] = cases
        out["worst_case_rate"] = min(cases.values())
        out["mean_case_rate"] = float(np.mean(list(cases.values())))
        feasible = out["hip_speed_ok"]
        out["objective"] = robustness_objective(list(cases.values()), seeds)
    out["feasible"] = bool(feasible)
    out["wall_s"] = time.perf_counter() - started
    return out


def _finite(value: float | None) -> float | None:
    """A statistic, or None where there was nothing to average (NaN)."""
    return None if value is None or not math.isfinite(value) else float(value)


def _rms_current(trials) -> float:
    """The largest motor RMS current (A) of the trials' timed runs, between the lines (0: none timed)."""
    return max((row["rms_current_a"] for row in trials.trials if "rms_current_a" in row), default=0.0)


def robustness_objective(rates: list[float], runs: int) -> float:
    """The robustness objective to minimise, from each case's success rate over ``runs`` runs: minus the worst
    rate, less the mean rate over ``runs + 1``. The rates are multiples of 1 / runs and the mean term is at most
    1 / (runs + 1), below 1 / runs, so a better worst case always wins and the mean only orders equal worst cases."""
    return -(min(rates) + float(np.mean(rates)) / (runs + 1))


def _case_rates(params: RobotParams, controller: str, values: dict[str, float], runs: int, seed: int
                ) -> dict[str, float]:
    """Each sagittal uncommanded robustness case's success rate over ``runs`` runs."""
    from rhex.experiments import robustness as table

    settings = trial_settings(controller, values, runs)
    rates = {}
    for case in table.CASES:
        if case.commanded or case.model != "sagittal":
            continue
        rows = table.case_outcomes(params, case, controller, runs, ROBUSTNESS_S, seed, make=settings.make_controller)
        rates[case.name] = sum(o["success"] for o in rows) / runs
    return rates


def _check_reachable(address: str) -> None:
    """InputError unless something answers at a ``HOST:PORT`` Ray address (``ray.init`` would retry for minutes);
    other forms (``ray://``, ``auto``) are left to Ray."""
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or "/" in address:
        return
    try:
        socket.create_connection((host, int(port)), timeout=5.0).close()
    except OSError as exc:
        raise InputError(f"--ray {address}: no Ray cluster answers there ({exc.strerror or exc}); allowed: the address "
                         "of a running cluster's head (ray start --head prints it), or local") from None


class Runner:
    """Runs a round of trials in parallel and returns their results in order: Ray tasks on a cluster, or a
    local process pool (the same :func:`evaluate`)."""

    def __init__(self, workers: int, ray_address: str | None):
        self.ray = None
        address = ray_address or os.environ.get("RAY_ADDRESS")
        if address:
            try:
                import ray
            except ImportError:
                raise InputError("--ray needs Ray, an optional extra: pip install 'rhex[cluster]'") from None
            if not ray.is_initialized():
                if address != "local":
                    _check_reachable(address)
                ray.init(address=None if address == "local" else address, num_cpus=workers if address == "local"
                         else None, include_dashboard=False, log_to_driver=False)
            self.ray = ray
            self._task = ray.remote(num_cpus=1)(evaluate)
            self.where = "Ray " + ("(local)" if address == "local" else address)
        else:
            # spawned, not forked: the parent may hold threads (MuJoCo's batch, numba)
            self.pool = (ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_end_with, initargs=(os.getpid(),))
                         if workers > 1 else None)
            self.where = f"a local process pool of {workers}" if workers > 1 else "this process"

    def map(self, calls: Sequence[tuple]) -> list[dict]:
        if self.ray is not None:
            return self.ray.get([self._task.remote(*c) for c in calls])
        if self.pool is None:
            return [evaluate(*c) for c in calls]
        return list(self.pool.map(evaluate, *zip(*calls)))

    def close(self) -> None:
        if self.ray is None and self.pool is not None:
            self.pool.shutdown()


def _end_with(parent: int) -> None:
    """A pool worker's start: on Linux the kernel kills it when the command that started it ends, even by
    kill -9, instead of leaving it to finish its trial for nobody (prctl's PR_SET_PDEATHSIG)."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)          # 1: PR_SET_PDEATHSIG
        if os.getppid() != parent:                          # it ended before this worker asked
            os._exit(0)


def optimize(params: RobotParams, settings: OptimizeSettings = OptimizeSettings(), *, seed: int = 0,
             progress: Progress | None = None, workers: int = 1) -> Optimization:
    """Run (or resume) the study to ``settings.budget`` trials (module docstring)."""
    import optuna
    from optuna.trial import TrialState

    runner = Runner(workers, settings.ray)     # first: a cluster that does not answer is refused before the study
    try:
        settings.study.parent.mkdir(parents=True, exist_ok=True)
        study = _open_study(settings)
        storage = study._storage
        _same_study(study, settings, seed)
        knobs = settings.knobs()
        for stale in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            # killed mid-trial: fail it and ask it again; killed while its parameters were being proposed (some
            # missing), the round's seeded sampler proposes them afresh, as it did (module docstring)
            storage.set_trial_state_values(stale._trial_id, TrialState.FAIL)
            if len(stale.params) == len(knobs):
                study.enqueue_trial(stale.params, skip_if_exists=False)
        if not study.trials:
            study.enqueue_trial(settings.centre())
        while (done := len(_finished(study))) < settings.budget:
            size = min(workers, settings.budget - done)
            study.sampler = _sampler(settings.sampler, seed, done)
            asked = [study.ask({k.name: optuna.distributions.FloatDistribution(k.low, k.high) for k in knobs})
                     for _ in range(size)]
            calls = [(params, settings.objective, settings.controller, dict(t.params), settings.seeds, seed)
                     for t in asked]
            for trial, result in zip(asked, runner.map(calls)):
                for key, value in result.items():
                    trial.set_user_attr(key, value)
                study.tell(trial, result["objective"])
            if progress is not None:
                progress(len(_finished(study)), settings.budget)
    finally:
        runner.close()
    return Optimization(_table(study), knobs, settings, seed, runner.where)


def _check_journal(path: Path, option: str) -> None:
    """InputError unless every line of ``path`` is a JSON object, as an Optuna journal's are (before Optuna
    appends to a file that is not one)."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
        if not all(isinstance(json.loads(line), dict) for line in lines if line.strip()):
            raise ValueError("a line is not a JSON object")
    except (OSError, UnicodeDecodeError, ValueError) as exc:      # JSONDecodeError is a ValueError
        raise InputError(f"{option} = {str(path)!r} is not an Optuna journal file ({exc}); allowed: a journal an "
                         "earlier rhex optimize wrote, or a new file name") from None


def _stored_attrs(settings: OptimizeSettings) -> dict:
    """The attributes of the study already in the journal file, or {} (none of this objective and controller)."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.load_study(study_name=f"{settings.objective}-{settings.controller}",
                                  storage=JournalStorage(JournalFileBackend(str(settings.study))))
    except KeyError:
        return {}
    return study.user_attrs


def _open_study(settings: OptimizeSettings):
    """The study of ``settings.objective`` and ``controller`` in the journal file (made if new)."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(str(settings.study)))
    return optuna.create_study(study_name=f"{settings.objective}-{settings.controller}", storage=storage,
                               direction="minimize", load_if_exists=True)


def _same_study(study, settings: OptimizeSettings, seed: int) -> None:
    """A journal holds one study of one seed, sampler, trial length and searched ranges: a new study records them,
    a resumed one must have them (:func:`_refuse_another`)."""
    if not study.user_attrs:
        for key, value in _identity(settings, seed).items():
            study.set_user_attr(key, value)
    _refuse_another(study.user_attrs, settings, seed)


def _identity(settings: OptimizeSettings, seed: int | None) -> dict:
    """What a resumed study must share with the one stored: seed (when given), trial length, sampler, ranges."""
    ranges = {k.name: [k.low, k.high] for k in settings.knobs()}
    return {"seeds": settings.seeds, "sampler": settings.sampler, "ranges": ranges,
            **({} if seed is None else {"seed": seed})}


def _refuse_another(stored: dict, settings: OptimizeSettings, seed: int | None) -> None:
    """An error naming the first of seed (when given), seeds, sampler and searched ranges (``--around``,
    ``--span``) that differs from the stored study's."""
    for key, value in _identity(settings, seed).items():
        if key in stored and stored[key] != value:
            if key == "ranges":
                raise InputError(f"--study = {str(settings.study)!r} holds a study searching other ranges (another "
                                 "--around or --span); give the same, or another study file")
            raise InputError(f"--study = {str(settings.study)!r} holds a study made with {key} = {stored[key]}, "
                             f"not {value}; give the same, or another study file")


def _finished(study) -> list:
    from optuna.trial import TrialState

    return study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))


def _sampler(kind: str, seed: int, done: int):
    """This round's sampler, seeded by the study's seed and the trials finished (module docstring)."""
    import optuna

    round_seed = int(np.random.SeedSequence([seed, done]).generate_state(1)[0])
    if kind == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=round_seed, warn_independent_sampling=False)
    return optuna.samplers.TPESampler(seed=round_seed, n_startup_trials=10)


def _table(study) -> list[dict]:
    rows = []
    for t in study.get_trials(deepcopy=False):
        row = {"number": t.number, "state": t.state.name.lower(), "objective": t.value, "params": dict(t.params)}
        row.update({k: v for k, v in t.user_attrs.items() if k != "objective"})
        rows.append(row)
    return rows


@dataclass
class Optimization(Result):
    """The study's trials (``trials``: number, state, objective, params, measurements) and its best feasible one."""

    trials: list[dict]
    knobs: list[Knob]
    settings: OptimizeSettings
    seed: int
    where: str

    stem = "optimize"
    MEASURED = ("number", "state", "objective", "feasible", "successes", "runs", "speed_mps", "specific_resistance",
                "rms_current_a", "wall_s")

    @property
    def measured(self) -> tuple[str, ...]:
        """The report's columns: the measurements, and the robustness objective's case rates."""
        cases = ("worst_case_rate", "mean_case_rate") if self.settings.objective == "robustness" else ()
        return self.MEASURED + cases

    @property
    def columns(self) -> tuple[str, ...]:
        """The table's (CSV's) columns: the measurements and every searched parameter (SI)."""
        return self.measured + tuple(f"param {k.name}" for k in self.knobs)

    @property
    def title(self) -> str:
        s = self.settings
        return f"rhex optimize: {s.objective} of the {s.controller} pronk, {len(self.finished)} trials on {self.where}"

    @property
    def finished(self) -> list[dict]:
        return [t for t in self.trials if t["state"] == "complete"]

    @property
    def best(self) -> dict | None:
        feasible = [t for t in self.finished if t.get("feasible")]
        return min(feasible, key=lambda t: t["objective"]) if feasible else None

    def best_settings(self) -> dict:
        """The best trial's settings as the nested dict a ``--settings`` TOML file holds."""
        best = self.best
        nested: dict = {"controller": self.settings.controller}
        for name, value in ({} if best is None else best["params"]).items():
            node = nested
            *groups, last = name.split(".")
            for g in groups:
                node = node.setdefault(g, {})
            node[last] = value
        return nested

    def to_json(self) -> dict:
        best = self.best
        constraints = ("successes", "runs", "hip_speed_ok", "current_ok", "rms_current_a", "feasible")
        return {"best": None if best is None else {
                    "params": best["params"], "objective": best["objective"],
                    "constraints": {k: best.get(k) for k in constraints},
                    "speed_mps": best.get("speed_mps"), "specific_resistance": best.get("specific_resistance"),
                    **({k: best.get(k) for k in ("worst_case_rate", "mean_case_rate", "robustness_cases")}
                       if self.settings.objective == "robustness" else {})},
                "trials": [{"number": t["number"], "state": t["state"], "objective": t["objective"],
                            "params": t["params"]} for t in self.trials],
                "settings": {"objective": self.settings.objective, "controller": self.settings.controller,
                             "budget": self.settings.budget, "seeds": self.settings.seeds,
                             "sampler": self.settings.sampler, "seed": self.seed, "study": str(self.settings.study),
                             "around": None if self.settings.around is None else str(self.settings.around),
                             "span": self.settings.span},
                "thesis_table6": TABLE6, "table7_reproduction": TABLE7_REPRODUCTION}

    def rows(self) -> list[dict]:
        return [{**{k: t.get(k) for k in self.measured}, **{f"param {k}": v for k, v in t["params"].items()}}
                for t in self.trials]

    def report(self) -> str:
        best = self.best
        lines = [format_table([{k: t.get(k) for k in self.measured} for t in self.trials], list(self.measured),
                              title=self.title)]
        if best is None:
            lines.append("no feasible trial yet")
        else:
            speed, resistance = best.get("speed_mps"), best.get("specific_resistance")
            timed = "no seed timed" if speed is None else f"{speed:.3f} m/s, specific resistance {resistance:.3f}"
            lines.append(f"best: trial {best['number']}, {timed}, {best['successes']} / {best['runs']} seeds")
            if "robustness_cases" in best:
                lines.append("  success rate per case: " + ", ".join(f"{name} {rate:.2f}" for name, rate
                                                                    in best["robustness_cases"].items()))
            lines += [f"  {k} = {v:.6g}" for k, v in best["params"].items()]
        return "\n".join(lines)

    def write(self, out: Path | None) -> list[Path]:
        paths = super().write(out)
        if out is None:
            return paths
        import tomli_w

        from rhex import files

        path = out / "best.toml"
        files.write_text(path, tomli_w.dumps(self.best_settings()))
        return [*paths, path]

    def figures(self, out: Path | None) -> list[Path]:
        if out is None:
            return []
        from rhex.plotting.optimize import convergence, pareto

        paths = [out / "convergence.png", out / "pareto.png"]
        convergence(self.finished, paths[0], self.settings.objective)
        pareto(self.finished, paths[1], table6=TABLE6, table7=TABLE7_REPRODUCTION)
        return paths


EXPERIMENT = register(Experiment(
    name="optimize",
    description="A resumable search (Optuna: TPE or CMA-ES, seeded) over the pronk's gait, servo gains and, for the\n"
                "closed loop, its gains (the fields whose settings declare a search range), each trial judged on\n"
                "--seeds seeded speed trials as one batch; the study lives in --study (an Optuna journal: kill the\n"
                "command at any time and run it again to resume). Trials run on a local process pool of --workers,\n"
                "or as Ray tasks with --ray ADDRESS (or $RAY_ADDRESS; --ray local starts one here). Writes the\n"
                "trials table, best.toml (for --settings of rhex pronk and rhex speed-trials), the convergence\n"
                "and speed-versus-specific-resistance figures.",
    settings=OptimizeSettings, run=optimize, legs="four-bar", out="runs/optimize", progress="trial", batched=True))
