"""
The gait tuner: CMA-ES over the shaped gait's parameters, scored by the robustness study.

Each evaluation runs :func:`~.study.run_study` (the same ``n`` samples of ``seed`` every
time: common random numbers, so two candidates meet the same physics) on the candidate
and reduces its report to one score (:func:`score`). The optimiser is ``cma`` (CMA-ES,
N. Hansen's package) in the unit cube of :data:`SPACE`'s bounds, seeded; every
evaluation is one JSON line of the log, and a run given its log back replays the
logged evaluations through the same seeded optimiser (it asks the same candidates)
instead of running them, so an interrupted run resumes where it stopped. No ROS.

The score, in words: for each moving case of the study (every mode but stop, at rho
and rho_max), each sample's *named-way rate* is its speed along the named direction
(forward, backward, the curves) over :data:`SPEED_SCALE_MM_S`, or its yaw rate toward
the named side (the in-place turns) over :data:`YAW_SCALE_RAD_S`, counted as at most 0
when the run does not move the named way (:func:`~.study.moves_named_way`). A case's
worst case is the 10th percentile of that over the samples less the fraction of samples
that miss the named way; the score is the least worst case over the cases. Positive
means every case's p10 is positive and few samples miss; 1 means every sample of every
case moves the named way and every case's p10 is at least 10 mm/s (0.1 rad/s).
"""

from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import time

import numpy as np

from .executors import open_executor
from .study import MODES, moves_named_way, run_study
from ..model.params import ModelParams

#: Speeds [mm/s] and yaw rates [rad/s] that count as 1 in the score.
SPEED_SCALE_MM_S = 10.0
YAW_SCALE_RAD_S = 0.1

#: The parameters the tuner searches by default and their bounds (inside the model's
#: ranges; the taus kept where the regulators can follow and a run of seconds holds
#: periods).
SPACE = {
    'shaped_tau_forward_ticks': (60.0, 400.0),
    'shaped_tau_backward_ticks': (60.0, 400.0),
    'shaped_tau_turn_ticks': (60.0, 400.0),
    'shaped_beta': (-math.pi, math.pi),
    'shaped_press': (-0.6, 0.6),
    'shaped_lift': (0.3, 1.5),
    'shaped_duty': (0.3, 0.7),
    'shaped_lean_forward_rho': (-0.08, 0.08),
    'shaped_lean_backward_rho': (-0.08, 0.08),
    'shaped_stiffness_bar': (-0.5, 0.5),
    'shaped_curve_steer': (0.0, 2.0),
    'shaped_lead_s': (0.0, 0.3),
}

#: Searchable on request (``--params``), not by default: the heading hold's gains
#: (model/heading.py), which a run of the default space leaves off.
HOLD_SPACE = {
    'heading_hold_gain': (0.0, 6.0),
    'heading_hold_gain_backward': (0.0, 6.0),
    'heading_ferry': (-12.0, 12.0),
    'heading_ferry_backward': (-12.0, 12.0),
}


def named_rate(mode, motion):
    """Return one run's named-way rate (see the module docstring): 1 = the scale, <= 0 wrong."""
    if mode in ('turn_left', 'turn_right'):
        side = 1.0 if mode == 'turn_left' else -1.0
        rate = side * motion.yaw_rate / YAW_SCALE_RAD_S
    else:
        rate = motion.speed(mode) / SPEED_SCALE_MM_S
    return rate if moves_named_way(mode, motion) else min(rate, 0.0)


def case_scores(study):
    """
    Return {case label: its worst case}, moving cases only.

    The worst case is the p10 of the named-way rate over the samples, less the fraction
    of samples that do not move the named way: with a few samples the p10 sees only the
    lowest two, so without the fraction two failures and six would score alike.
    """
    out = {}
    for j, case in enumerate(study.cases):
        if case.mode != 'stop':
            motions = [row[j] for row in study.motions]
            rates = [named_rate(case.mode, m) for m in motions]
            missed = sum(not moves_named_way(case.mode, m) for m in motions) / len(motions)
            out[case.label] = float(np.percentile(rates, 10)) - missed
    return out


def score(study):
    """Return the study's score: the least p10 named-way rate over the moving cases."""
    return min(case_scores(study).values())


@dataclass
class TuneConfig:
    """One tuner run: the study's size, the search space, the optimiser's seed and budget."""

    n: int = 8
    seed: int = 0
    rho: float = 0.08
    seconds: float = 5.0
    evaluations: int = 100
    sigma0: float = 0.25
    popsize: int = 0                 # 0: CMA-ES's default, 4 + 3 ln(dimension)
    space: dict = field(default_factory=lambda: dict(SPACE))
    jobs: int = 1
    scheduler: str = None            # a Dask scheduler's address: the runs go to its workers
    modes: tuple = MODES             # the study's modes the score is of

    def header(self):
        """Return what a log must agree on to be resumed (all but the budget, jobs, scheduler)."""
        header = {'n': self.n, 'seed': self.seed, 'rho': self.rho, 'seconds': self.seconds,
                  'sigma0': self.sigma0, 'popsize': self.popsize,
                  'space': {k: list(v) for k, v in self.space.items()}}
        if tuple(self.modes) != MODES:     # a log of every mode has no 'modes'
            header['modes'] = list(self.modes)
        return header


def to_params(base, config, u):
    """Return ``base`` (ModelParams) with the shaped profile at unit-cube point ``u``."""
    values = {name: low + (high - low) * float(np.clip(x, 0.0, 1.0))
              for (name, (low, high)), x in zip(config.space.items(), u)}
    return base.replace(gait_profile='shaped', **values)


def to_unit(params, config):
    """Return the unit-cube point of ``params``' values of the space (clipped into it)."""
    return [float(np.clip((getattr(params, name) - low) / (high - low), 0.0, 1.0))
            for name, (low, high) in config.space.items()]


def read_log(path, config):
    """Return the logged evaluations of ``path`` (a list of dicts); [] if it does not exist."""
    path = Path(path)
    if not path.exists():
        return []
    lines = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if not lines or lines[0].get('header') != config.header():
        raise ValueError(f"{path}: its header is not this run's ({config.header()}); give "
                         'the same --n, --seed, --rho, --seconds, --sigma0, --popsize and '
                         'parameters, or another --log')
    return lines[1:]


@dataclass
class Result:
    """The tuner's outcome: the start's and the best's evaluation and their parameters."""

    start: dict
    best: dict
    best_params: ModelParams
    evaluations: int
    ran: int


def tune(base, config, log_path, on_eval=None, study=run_study):
    """
    Run (or resume) the tuner from ``base`` (ModelParams); return its :class:`Result`.

    Evaluation 0 is the start, ``base`` as a shaped gait (its values of the space); then
    CMA-ES (``cma``, seeded by ``config.seed``) proposes the rest, up to
    ``config.evaluations``. Each one is appended to the JSON-lines log ``log_path``
    (header first). ``on_eval(record, resumed)`` is called after each evaluation.
    ``study`` runs one evaluation's study (:func:`~.study.run_study`'s signature). The
    runs go to ``config.jobs`` processes or ``config.scheduler``'s Dask workers, opened
    once for every evaluation (:func:`~.executors.open_executor`).
    """
    import cma

    logged = read_log(log_path, config)
    log = Path(log_path)
    if not logged:
        log.write_text(json.dumps({'header': config.header()}) + '\n')
    records, ran = [], 0
    where = {}                      # {'executor': the open executor}, if there is one

    def evaluate(u):
        nonlocal ran
        k = len(records)
        params = to_params(base, config, u)
        x = {name: getattr(params, name) for name in config.space}
        if k < len(logged):
            record = logged[k]
            if not np.allclose([record['x'][n] for n in x], list(x.values()), rtol=1e-9,
                               atol=1e-12):
                raise ValueError(f'{log_path}: evaluation {k} differs from the one the '
                                 'seeded optimiser asks again; use a fresh --log')
            resumed = True
        else:
            wall = time.perf_counter()
            cases = case_scores(study(config.n, config.seed, params, config.rho,
                                      config.seconds, jobs=config.jobs, modes=config.modes,
                                      **where))
            record = {'i': k, 'x': x, 'score': min(cases.values()), 'cases': cases,
                      'wall_s': time.perf_counter() - wall}
            with log.open('a') as f:
                f.write(json.dumps(record) + '\n')
            ran += 1
            resumed = False
        records.append(record)
        if on_eval is not None:
            on_eval(record, resumed)
        return record['score']

    with open_executor(config.jobs, config.scheduler) as pool:
        if pool is not None:
            where['executor'] = pool
        x0 = to_unit(base, config)
        evaluate(x0)
        options = {'seed': config.seed + 1, 'bounds': [0.0, 1.0], 'verbose': -9,
                   'maxfevals': max(config.evaluations - 1, 1)}
        if config.popsize:
            options['popsize'] = config.popsize
        es = cma.CMAEvolutionStrategy(x0, config.sigma0, options)
        while len(records) < config.evaluations and not es.stop():
            asked = es.ask()
            left = config.evaluations - len(records)
            if len(asked) > left:   # the budget ends inside a generation: no update
                for u in asked[:left]:
                    evaluate(u)
                break
            es.tell(asked, [-evaluate(u) for u in asked])
    best = max(records, key=lambda r: r['score'])
    return Result(records[0], best, base.replace(gait_profile='shaped', **best['x']),
                  len(records), ran)
