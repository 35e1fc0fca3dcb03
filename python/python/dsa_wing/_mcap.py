"""Reading MCAP logs back into the arrays of a :class:`~dsa_wing.Run`.

A log written by :meth:`Run.to_mcap` (or by ``dsa-sim run --out``) holds one JSON channel
per signal group (topics in ``docs/mcap.md`` and ``dsa_wing.MCAP_TOPICS``), log time =
simulated time in ns, and the scenario and summary as metadata. :func:`read_mcap` returns
a :class:`RecordedRun` with the same attribute names as a simulated :class:`Run`, so that
simulated and recorded runs are analysed alike.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from typing import Any

import numpy as np

from ._core import MCAP_TOPICS, Scenario

_WING = MCAP_TOPICS[0][0].split("/")[1] if MCAP_TOPICS else "wing0"

# (topic suffix, field in the log, Run attribute, dtype)
_PER_PERIOD = (
    ("state", "phi_rad", "phi", np.float64),
    ("state", "phi_dot_rad_s", "phi_dot", np.float64),
    ("dsa", "tau_d", "tau_d", np.float64),
    ("dsa", "u", "u", np.float64),
    ("drive", "duty", "duty", np.float64),
    ("drive", "bridge_mode", "bridge_mode", np.uint8),
    ("drive", "fault", "fault", np.uint16),
    ("motor", "current_a", "current", np.float64),
    ("motor", "current_end_a", "current_end", np.float64),
    ("estimate", "omega_est_rad_s", "omega_est", np.float64),
    ("estimate", "valid", "valid", np.bool_),
)


def _num(x: Any) -> float:
    return float("nan") if x is None else float(x)


class RecordedRun:
    """A run read back from an MCAP log: per-period arrays under the names of
    :class:`~dsa_wing.Run` (``t``, ``phi``, ``phi_dot``, ``tau_d``, ``u``, ``duty``,
    ``current``, ``current_end``, ``v_terminal1``, ``v_terminal2``, ``v_terminal``,
    ``omega_est``, ``valid``, ``bridge_mode``, ``fault``), ``samples``, ``summary()`` and
    ``scenario`` (when the log carries them). ``t_ns`` is the exact log time (ns);
    ``t = t_ns / 1e9``.
    """

    def __init__(
        self,
        path: str,
        arrays: dict[str, np.ndarray],
        samples: dict[str, np.ndarray],
        t_ns: np.ndarray,
        metadata: dict[str, dict[str, str]],
    ) -> None:
        self.path = path
        self._arrays = arrays
        self.samples = samples
        self.t_ns = t_ns
        self.metadata = metadata
        for k, v in arrays.items():
            v.flags.writeable = False
            setattr(self, k, v)

    t: np.ndarray
    phi: np.ndarray
    phi_dot: np.ndarray
    tau_d: np.ndarray
    u: np.ndarray
    duty: np.ndarray
    current: np.ndarray
    current_end: np.ndarray
    v_terminal1: np.ndarray
    v_terminal2: np.ndarray
    v_terminal: np.ndarray
    omega_est: np.ndarray
    valid: np.ndarray
    bridge_mode: np.ndarray
    fault: np.ndarray
    # Telemetry logs only (see read_mcap).
    duty_next: np.ndarray
    bridge_mode_next: np.ndarray
    supply_v: np.ndarray
    controller_mode: np.ndarray
    period_index: np.ndarray

    def arrays(self) -> dict[str, np.ndarray]:
        """All per-period arrays by name."""
        return dict(self._arrays)

    def summary(self) -> dict[str, Any] | None:
        """The summary stored in the log (what ``Run.summary()`` gave), or None."""
        text = self.metadata.get("run", {}).get("summary_json")
        return None if text is None else json.loads(text)

    @property
    def scenario(self) -> Scenario | None:
        """The scenario stored in the log, or None."""
        text = self.metadata.get("run", {}).get("scenario_toml")
        return None if text is None else Scenario.from_toml(text)

    @property
    def period_s(self) -> float:
        """PWM period (s): from the stored scenario, or from a telemetry capture's
        ``pwm_hz``; NaN without either."""
        sc = self.scenario
        if sc is not None:
            return 1.0 / float(sc.get("control.pwm_hz"))
        cap = self.capture()
        return float("nan") if cap is None else 1.0 / float(cap["pwm_hz"])

    @property
    def is_telemetry(self) -> bool:
        """True for a log converted from firmware telemetry (:func:`telemetry_to_mcap`)."""
        return "capture" in self.metadata

    def capture(self) -> dict[str, Any] | None:
        """The link statistics of a telemetry log (what :func:`telemetry_to_mcap`
        returned), or None for a simulated log."""
        text = self.metadata.get("capture", {}).get("summary_json")
        return None if text is None else json.loads(text)

    def __len__(self) -> int:
        return int(self.t_ns.size)

    def __repr__(self) -> str:
        return f"RecordedRun({self.path!r}, periods={len(self)})"


def _messages(path: str) -> Iterator[tuple[str, int, dict[str, Any]]]:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        reader = make_reader(f)
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding != "json":
                continue
            yield channel.topic, message.log_time, json.loads(message.data)


def _period_ends(t_ns: np.ndarray, metadata: dict[str, dict[str, str]]) -> np.ndarray:
    """Period end times (s). The log keeps them in ns; when the stored scenario's PWM grid
    ``(k + 1)·T`` (computed as the simulator does, ``k·T + T``) rounds to exactly those ns,
    the grid values are returned (bit-identical to the run's ``t``), else ``t_ns / 1e9``."""
    text = metadata.get("run", {}).get("scenario_toml")
    if text is not None and t_ns.size:
        period = 1.0 / float(Scenario.from_toml(text).get("control.pwm_hz"))
        grid = np.arange(t_ns.size, dtype=np.float64) * period + period
        if np.array_equal(np.round(grid * 1e9).astype(np.int64), t_ns):
            return grid
    return t_ns / 1e9


def _choose_wing(per_topic: dict[str, Any], wing: str | None, path: str) -> str:
    if wing is not None:
        if not any(k.startswith(f"/{wing}/") for k in per_topic):
            names = sorted({k.split("/")[1] for k in per_topic if k.count("/") >= 2})
            raise ValueError(f"{path}: no topics for wing {wing!r}; the log has {names}")
        return wing
    for w in (_WING, "left", "right"):
        if f"/{w}/state" in per_topic or f"/{w}/estimate" in per_topic:
            return w
    raise ValueError(f"{path}: no /<wing>/state or /<wing>/estimate channel; not a dsa-wing log")


def read_mcap(path: str | os.PathLike[str], wing: str | None = None) -> RecordedRun:
    """Reads a dsa-wing MCAP log into numpy arrays named as on :class:`~dsa_wing.Run`.
    Requires the ``mcap`` package.

    ``wing`` picks the topic prefix: ``"wing0"`` (single-wing simulator logs, the default
    when present), ``"left"`` / ``"right"`` (two-wing simulator logs, and telemetry
    converted by :func:`telemetry_to_mcap`; default ``"left"``).

    A log converted from firmware telemetry has no true state or current (the board
    measures neither): its arrays are ``t`` (tick times), ``omega_est``, ``valid``,
    ``tau_d``, ``v_terminal1``, ``v_terminal2``, ``v_terminal``, ``supply_v``,
    ``controller_mode``, ``period_index``, ``fault`` (the firmware's bits of the tick), and
    ``duty_next`` / ``bridge_mode_next``: the command this tick issued for the next period
    (a simulated run's ``duty[k + 1]``; the log stamps it at the end of that period).
    """
    try:
        from mcap.reader import make_reader
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("read_mcap needs the `mcap` package: pip install mcap") from e
    path = os.fspath(path)
    per_topic: dict[str, tuple[list[int], list[dict[str, Any]]]] = {}
    for topic, t, msg in _messages(path):
        ts, ms = per_topic.setdefault(topic, ([], []))
        ts.append(t)
        ms.append(msg)
    with open(path, "rb") as f:
        metadata = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    wing = _choose_wing(per_topic, wing, path)
    if f"/{wing}/state" not in per_topic:
        return _read_recorded(path, per_topic, metadata, wing)

    state_topic = f"/{wing}/state"
    t_ns = np.asarray(per_topic[state_topic][0], dtype=np.int64)
    n = t_ns.size
    arrays: dict[str, np.ndarray] = {"t": _period_ends(t_ns, metadata)}
    for suffix, fld, attr, dtype in _PER_PERIOD:
        topic = f"/{wing}/{suffix}"
        if topic not in per_topic:
            continue
        ts, ms = per_topic[topic]
        if len(ts) != n or not np.array_equal(np.asarray(ts, dtype=np.int64), t_ns):
            raise ValueError(f"{path}: {topic} is not on the time base of {state_topic}")
        arrays[attr] = _column(ms, fld, dtype)

    samples: dict[str, np.ndarray] = {}
    term = per_topic.get(f"/{wing}/terminals")
    if term is not None:
        s_ns = np.asarray(term[0], dtype=np.int64)
        samples = {
            "t": s_ns / 1e9,
            "v1": np.array([_num(m.get("v1_v")) for m in term[1]]),
            "v2": np.array([_num(m.get("v2_v")) for m in term[1]]),
            "omega_true": np.array([_num(m.get("omega_true_rad_s")) for m in term[1]]),
        }
        # The last reading of each period (the trace's v_terminal1/2): the latest sample
        # at or after the previous period end and before this one's.
        last = np.searchsorted(s_ns, t_ns, side="left") - 1
        prev_end = np.concatenate(([np.iinfo(np.int64).min], t_ns[:-1]))
        has = (last >= 0) & (s_ns[np.clip(last, 0, None)] >= prev_end)
        idx = np.clip(last, 0, None)
        v1 = np.where(has, samples["v1"][idx] if s_ns.size else np.nan, np.nan)
        v2 = np.where(has, samples["v2"][idx] if s_ns.size else np.nan, np.nan)
        arrays["v_terminal1"], arrays["v_terminal2"] = v1, v2
        arrays["v_terminal"] = v1 - v2
        for v in samples.values():
            v.flags.writeable = False
    return RecordedRun(path, arrays, samples, t_ns, metadata)


# Recorded (telemetry) logs: (topic suffix, field, attribute, dtype), on the tick times.
_RECORDED = (
    ("estimate", "omega_est_rad_s", "omega_est", np.float64),
    ("estimate", "valid", "valid", np.bool_),
    ("dsa", "tau_d", "tau_d", np.float64),
    ("terminals", "v1_v", "v_terminal1", np.float64),
    ("terminals", "v2_v", "v_terminal2", np.float64),
    ("board", "supply_v", "supply_v", np.float64),
    ("board", "controller_mode", "controller_mode", np.uint8),
    ("board", "period_index", "period_index", np.uint32),
)
# Stamped one period after the tick that issued them.
_RECORDED_NEXT = (
    ("drive", "duty", "duty_next", np.float64),
    ("drive", "bridge_mode", "bridge_mode_next", np.uint8),
    ("drive", "fault", "fault", np.uint16),
)


def _column(ms: list[dict[str, Any]], fld: str, dtype: Any) -> np.ndarray:
    a = np.array([_num(m.get(fld)) for m in ms], dtype=np.float64)
    return a if dtype is np.float64 else a.astype(dtype)


def _read_recorded(
    path: str,
    per_topic: dict[str, tuple[list[int], list[dict[str, Any]]]],
    metadata: dict[str, dict[str, str]],
    wing: str,
) -> RecordedRun:
    base = f"/{wing}/estimate"
    if base not in per_topic:
        raise ValueError(f"{path}: no {base} channel for wing {wing!r}")
    t_ns = np.asarray(per_topic[base][0], dtype=np.int64)
    arrays: dict[str, np.ndarray] = {"t": t_ns / 1e9}
    for suffix, fld, attr, dtype in _RECORDED:
        topic = f"/{wing}/{suffix}"
        if topic not in per_topic:
            continue
        ts, ms = per_topic[topic]
        if not np.array_equal(np.asarray(ts, dtype=np.int64), t_ns):
            raise ValueError(f"{path}: {topic} is not on the time base of {base}")
        arrays[attr] = _column(ms, fld, dtype)
    if "v_terminal1" in arrays and "v_terminal2" in arrays:
        arrays["v_terminal"] = arrays["v_terminal1"] - arrays["v_terminal2"]
    cap = json.loads(metadata.get("capture", {}).get("summary_json", "{}"))
    pwm_hz = float(cap.get("pwm_hz", "nan"))
    drive = per_topic.get(f"/{wing}/drive")
    if drive is not None and np.isfinite(pwm_hz):
        # One drive message per sample, in the same order, one period (±1 ns of rounding)
        # after the sample's tick.
        d_ns = np.asarray(drive[0], dtype=np.int64)
        step = np.abs(d_ns - t_ns - round(1e9 / pwm_hz)) if d_ns.size == t_ns.size else None
        if step is None or np.any(step > 1):
            raise ValueError(f"{path}: /{wing}/drive is not one period after {base}")
        for _suffix, fld, attr, dtype in _RECORDED_NEXT:
            arrays[attr] = _column(drive[1], fld, dtype)
    return RecordedRun(path, arrays, {}, t_ns, metadata)
