"""From a log to a robot model and from a target wingbeat to dSA gains: identify, tune,
calibrate.

Each function is one call of the Rust library (``dsa_sim::studies::identify``,
``tune``, ``calibrate``) through ``dsa_wing._core``, the same computation as
``dsa-sim identify``, ``dsa-sim tune`` and ``dsa-sim calibrate`` for the same inputs. The
result objects have the fields of the command's ``--json`` object (``report`` is that
object itself, as a dict) plus what the command writes with ``--out``: the identified
robot (:attr:`Identification.robot`, :attr:`Identification.toml`), the tuned scenario
(:attr:`Tuning.scenario`), the ``[calibration]`` snippet (:attr:`Calibration.toml`).
The methods and their numbers are in ``docs/identify.md``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from . import _core
from ._api import ScenarioLike
from ._core import Scenario
from ._studies import _prepared


@dataclass(frozen=True)
class Estimate:
    """One identified quantity (a scenario key's value in its unit, or a group)."""

    #: Scenario key (``wing.stiffness_n_mm_per_rad``, ...), ``inertia_total_g_mm2``, or
    #: the group's name (``I·R/Ke²``, ...).
    name: str
    #: Unit of :attr:`value`.
    unit: str
    value: float
    #: 95 % confidence half width (same unit; 0 for a given value, NaN if not computed).
    ci95: float
    #: Whether a bound of the constrained least squares is active.
    at_bound: bool


@dataclass(frozen=True)
class Identification:
    """What ``dsa-sim identify LOG --json`` reports, plus the robot ``--out`` writes."""

    #: ``"simulator"`` or ``"recorded"``.
    source: str
    #: Topic prefix used (``wing0``, ``left``, ``right``).
    wing: str
    pwm_hz: float
    supply_v: float
    #: How the electrical side was closed: ``"current topic"``, ``"resistance given"``,
    #: ``"groups only"``.
    electrical: str
    #: Physical parameters (True) or only the identifiable groups (False).
    physical: bool
    #: Excitation measures: ``duration_s``, ``readings``, ``rms_back_emf_v``,
    #: ``rms_duty``, ``dominant_hz``, ``broadband_fraction``.
    excitation: dict[str, Any]
    parameters: list[Estimate]
    #: Condition number of the column-scaled mechanical regression.
    condition_number: float
    electrical_condition_number: float | None
    r_squared: float
    rms_residual: float
    kernel_ms: float
    solver_status: str
    notes: list[str]
    #: The identified robot (``dsa-sim run`` it, or ``simulate(robot)``); None for groups.
    robot: Scenario | None = field(repr=False)
    #: The ``--json`` object, exactly.
    report: dict[str, Any] = field(repr=False)

    @property
    def toml(self) -> str | None:
        """The scenario file ``dsa-sim identify LOG --out robot.toml`` writes (None for
        groups only, where the CLI refuses ``--out``)."""
        return None if self.robot is None else self.robot.to_toml()

    def value(self, name: str) -> float:
        """The value of the estimate ``name`` (``KeyError`` if there is none)."""
        for e in self.parameters:
            if e.name == name:
                return e.value
        raise KeyError(f"{name!r}: the estimates are {[e.name for e in self.parameters]}")


def identify(
    log: str | os.PathLike[str],
    *,
    ke_v_s_per_rad: float | None = None,
    resistance_ohm: float | None = None,
    current: bool = True,
    supply_v: float | None = None,
    kernel_ms: float | None = None,
    wing: str | None = None,
) -> Identification:
    """The wing and motor parameters (I, k, b, Γ, τc, R, L) from an MCAP log of the robot
    flapping (a simulator run, or ``telemetry_to_mcap`` of a recorded one), from the board's
    signals only — ``dsa-sim identify LOG``. ``ke_v_s_per_rad`` (default: the log's
    ``calibration.ke_v_s_per_rad``) and ``resistance_ohm`` (or a current topic; ``current=
    False`` ignores it, ``--no-current``) close the electrical side; without them only the
    groups ``I·R/Ke²``, ``k·R/Ke²``, ... are identifiable (``physical`` False, ``robot``
    None). A log that does not excite the system enough (too short, no motion, one
    frequency only) raises ``ValueError`` naming the chirp run to record instead; an
    unreadable or truncated file ``OSError``."""
    report, robot = _core.identify(
        log, ke_v_s_per_rad=ke_v_s_per_rad, resistance_ohm=resistance_ohm,
        use_current=current, supply_v=supply_v, kernel_ms=kernel_ms, wing=wing,
    )
    fields = {k: v for k, v in report.items() if k != "parameters"}
    return Identification(
        **fields, parameters=[Estimate(**p) for p in report["parameters"]],
        robot=robot, report=report,
    )


@dataclass(frozen=True)
class Tuning:
    """What ``dsa-sim tune --json`` reports, plus the tuned scenario."""

    #: Whether the target was reached within 0.3 Hz / 2°.
    reachable: bool
    target_frequency_hz: float
    target_amplitude_deg: float
    #: Chosen (or nearest reachable) ``dsa.mu``.
    mu: float
    #: Chosen ``dsa.r3_per_s`` (1/s).
    r3_per_s: float
    #: ``dsa.kappa`` (held).
    kappa: float
    #: The simulated result at the gains: ``mu``, ``r3_per_s``, ``frequency_hz``,
    #: ``amplitude_deg``, ``duty_saturated_fraction``.
    result: dict[str, float]
    #: Hopf threshold μ_c at the chosen r3 (None if the rest state is unstable for all μ).
    mu_threshold: float | None
    #: ``μ/μ_c − 1``.
    hopf_margin: float | None
    #: ``1 −`` the fraction of periods at the duty limit.
    duty_headroom: float
    #: Every run of the search, in order (as :attr:`result`).
    runs: list[dict[str, float]]
    #: Why unreachable (with the nearest reachable point), or empty.
    message: str
    #: The scenario with the chosen gains.
    scenario: Scenario = field(repr=False)
    #: The ``--json`` object, exactly (gains under ``dsa.mu``, ``dsa.r3_per_s``,
    #: ``dsa.kappa``).
    report: dict[str, Any] = field(repr=False)

    @property
    def toml(self) -> str:
        """The tuned scenario as a TOML file (``dsa-sim run`` it)."""
        return self.scenario.to_toml()


def tune(
    frequency_hz: float,
    amplitude_deg: float,
    robot: ScenarioLike = None,
    *,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    **sections: Mapping[str, Any],
) -> Tuning:
    """μ and r3 (κ held) that give the target steady frequency (Hz) and half amplitude
    (°) within the duty limit — ``dsa-sim tune --frequency-hz F --amplitude-deg A
    [ROBOT]``; the robot and the options as in :func:`simulate`. An unreachable target
    is not an error: ``reachable`` is False and ``message`` names the nearest reachable
    point."""
    sc = _prepared(robot, duration_s, fidelity, seed, sections)
    report, tuned = _core.tune(sc, frequency_hz, amplitude_deg)
    gains = {"mu": "dsa.mu", "r3_per_s": "dsa.r3_per_s", "kappa": "dsa.kappa"}
    rest = {k: v for k, v in report.items() if k not in gains.values()}
    return Tuning(
        **rest, **{a: report[k] for a, k in gains.items()}, scenario=tuned, report=report,
    )


@dataclass(frozen=True)
class Calibration:
    """What ``dsa-sim calibrate --json`` reports, plus the snippet ``--out`` writes."""

    #: Knot voltages (V), increasing.
    volts: list[float]
    #: Speeds at the knots (rad/s), non-decreasing.
    omega_rad_s: list[float]
    #: Readings used.
    samples: int
    #: RMS residual of the table (rad/s).
    rms_residual_rad_s: float
    #: Slope of an ordinary least-squares line through the readings (V·s/rad).
    linear_ke_v_s_per_rad: float
    #: Clarabel's status.
    status: str
    #: The ``[calibration]`` TOML snippet (``calibration.form = "table"``).
    toml: str = field(repr=False)
    #: The ``--json`` object, exactly.
    report: dict[str, Any] = field(repr=False)


def calibrate(
    robot: ScenarioLike = None,
    *,
    log: str | os.PathLike[str] | None = None,
    points: int | None = None,
    min_speed_rad_s: float | None = None,
    wing: str | None = None,
    duration_s: float | None = None,
    fidelity: str | None = None,
    seed: int | None = None,
    **sections: Mapping[str, Any],
) -> Calibration:
    """The monotone back-EMF → speed table — ``dsa-sim calibrate [ROBOT]``: from the
    robot's simulated calibration run, or with ``log`` from a recorded calibration log
    (``--log``: a CSV with ``v_diff_v`` (or ``v1_v``, ``v2_v``) and ``omega_ref_rad_s``,
    or an MCAP with ``/<wing>/terminals`` and ``/<wing>/reference``). ``points`` knots
    (2–16, default 9); a log whose reference does not reach ±``min_speed_rad_s`` (default
    100 rad/s) is refused
    (``ValueError``), as are missing columns or topics and truncated files."""
    sc = _prepared(robot, duration_s, fidelity, seed, sections)
    report, toml = _core.calibrate(
        sc, log=log, points=points, min_speed_rad_s=min_speed_rad_s, wing=wing
    )
    return Calibration(**report, toml=toml, report=report)
