"""dsa_wing: the self-excited (dSA) flapping-wing simulator from Python.

A thin layer over the Rust simulator ``dsa_sim`` (the same closed loop around the same
``dsa-core`` controller as the ``dsa-sim`` command and the firmware), with numpy arrays
out, sweeps in parallel with the GIL released, MCAP logs, the paper's Fig. 4–6 studies
(:func:`collision_sweep`, :func:`simulate_pair`, :func:`inertia_ratio_sweep`,
:func:`damage_sweep`, :func:`trackway`), identification and tuning (:func:`identify`,
:func:`tune`, :func:`calibrate`), the Fig. 7 flight trials (:func:`trials`,
:func:`trial_flight`), and the paper's figures in :mod:`dsa_wing.figures`.

>>> import dsa_wing
>>> run = dsa_wing.simulate(dsa={"mu": 125, "r3_per_s": 60})
>>> s = run.summary()
>>> round(s["frequency_hz"]), s["converged"]          # doctest: +SKIP
(22, True)

Parameters are scenario keys with their units in the name (``wing.inertia_g_mm2``,
``dsa.r3_per_s``, ...), given by section: ``simulate(wing={"span_mm": 65})``.
``default_robot()`` lists them all; ``key_specs()`` says what each accepts.
"""

from ._api import (
    SECTIONS,
    SweepResult,
    default_robot,
    eigenvalues,
    load_scenario,
    scenario,
    simulate,
    stability,
    sweep,
    threshold_curve,
)
from ._core import (
    MCAP_TOPICS,
    TRACE_FIELDS,
    ParameterError,
    Run,
    Scenario,
    UnknownKeyError,
    __version__,
    key_specs,
    telemetry_to_mcap,
)
from ._core import PairRun, TrackwayRun
from ._identify import Calibration, Estimate, Identification, Tuning, calibrate, identify, tune
from ._mcap import McapError, RecordedRun, read_mcap
from . import scenarios
from ._studies import (
    CollisionSeries,
    CollisionSweep,
    DamageSweep,
    DriveSeries,
    InertiaRatioSweep,
    PairSeries,
    collision_sweep,
    damage_sweep,
    inertia_ratio_sweep,
    simulate_pair,
    trackway,
)
from ._trials import OUTCOMES, TrialFlight, TrialsResult, trial_flight, trials

__all__ = [
    "Calibration",
    "Estimate",
    "Identification",
    "Tuning",
    "calibrate",
    "identify",
    "tune",
    "CollisionSeries",
    "CollisionSweep",
    "DamageSweep",
    "DriveSeries",
    "InertiaRatioSweep",
    "MCAP_TOPICS",
    "OUTCOMES",
    "McapError",
    "PairRun",
    "PairSeries",
    "SECTIONS",
    "TRACE_FIELDS",
    "ParameterError",
    "RecordedRun",
    "Run",
    "Scenario",
    "SweepResult",
    "TrackwayRun",
    "TrialFlight",
    "TrialsResult",
    "UnknownKeyError",
    "__version__",
    "collision_sweep",
    "damage_sweep",
    "default_robot",
    "eigenvalues",
    "inertia_ratio_sweep",
    "key_specs",
    "load_scenario",
    "read_mcap",
    "scenario",
    "scenarios",
    "simulate",
    "simulate_pair",
    "stability",
    "sweep",
    "telemetry_to_mcap",
    "threshold_curve",
    "trackway",
    "trial_flight",
    "trials",
]
