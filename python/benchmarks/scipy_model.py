"""The averaged wing + dSA loop written directly with numpy/scipy: the independent check
of ``dsa_wing.simulate`` (python/tests/test_scipy_reference.py) and the baseline of the
benchmarks (python/benchmarks/bench_vs_scipy.py).

Nothing here calls the simulator: parameters are read from a plain dict of scenario keys
of the lumped wing (``wing.model = "lumped"``, e.g. the packaged ``nominal`` scenario's
``to_flat()``; another wing model is refused) and converted to SI with the
factors of docs/units.md. The equations are the documented ones (README, docs/units.md,
docs/core-api.md, host-sim/src/plant/wing.rs and plant/motor.rs module docs):

- wing:   ``I φ'' + b φ' + Γ|φ'|φ' + τ_c tanh(φ'/0.5) + k φ + τ_stop = K_t ī``
- motor (ideal PWM-period average of drive/coast): ``ī = |d| (sign(d) V_s − K_e φ')/R``
- dSA:    ``τ'' + r3(1+κ) τ' + κ r3² τ = −b0 v``, ``b0`` raw (``κ r3²``) or
  peak-normalised (a unit step of stretch peaks at 1; found here numerically)
- duty:   ``d = clip(gain · μ · τ, ±duty_max)`` (voltage mapping)

Two controller timings:

``continuous``
    the paper's model: ``v = φ'`` (true velocity, no delay), ``d`` follows ``τ`` at once.
    One ``solve_ivp`` call for the whole run.
``sampled``
    the timing of docs/core-api.md: PWM period ``T``; the command decided at the end of
    period k−1 is held through period k (period 0 coasts); the speed estimate of period k
    is the mean of ``φ'`` at the synchronised sample instants (a burst of
    ``estimator.samples`` spaced ``estimator.spacing_us``, centred in
    ``[|d|T + blanking, T − guard]``); the dSA filter sees that estimate held over the
    period (exact zero-order-hold step, matrix exponential) and its output at the period
    end sets the next duty. One ``solve_ivp`` call per period.

Steady frequency and half amplitude are measured on a dense 20 kHz resampling of the last
``sim.analysis_window_s``: upward crossings of ``φ − mean`` (linear interpolation) give
the frequency, the per-cycle ``(max − min)/2`` (parabola-refined) the amplitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import minimize_scalar

G_MM2 = 1e-9
N_MM = 1e-3
DEG = math.pi / 180.0
US = 1e-6
COULOMB_SMOOTHING_RAD_S = 0.5


@dataclass(frozen=True)
class Params:
    """SI parameters of the averaged model."""

    inertia: float
    stiffness: float
    drag: float
    viscous: float
    coulomb: float
    stop_angle: float
    stop_stiffness: float
    stop_damping: float
    resistance: float
    ke: float
    kt: float
    supply_v: float
    mu: float
    r3: float
    kappa: float
    b0: float
    gain: float
    duty_max: float
    deadband: float
    pwm_hz: float
    blanking_s: float
    samples: int
    spacing_s: float
    guard_s: float
    phi0: float
    omega0: float
    duration_s: float
    window_s: float

    @property
    def alpha2(self) -> float:
        return self.r3 * (1.0 + self.kappa)

    @property
    def alpha3(self) -> float:
        return self.kappa * self.r3 * self.r3


def peak_normalized_b0(r3: float, kappa: float) -> float:
    """The numerator that makes the response to a unit step of stretch peak at 1,
    found numerically: that response is the impulse response of
    ``1/((s + r3)(s + κ r3))``, ``(e^{−κ r3 t} − e^{−r3 t}) / (r3 (1 − κ))``."""
    a, c = r3, kappa * r3
    if abs(a - c) < 1e-9 * a:
        h = lambda t: t * math.exp(-a * t)  # noqa: E731  (double pole)
    else:
        h = lambda t: (math.exp(-c * t) - math.exp(-a * t)) / (a - c)  # noqa: E731
    t_hi = 50.0 / min(a, c)
    r = minimize_scalar(lambda t: -h(t), bounds=(0.0, t_hi), method="bounded",
                        options={"xatol": 1e-14 * t_hi, "maxiter": 500})
    return 1.0 / h(float(r.x))


def params_from_keys(flat: dict[str, Any]) -> Params:
    """SI parameters from flat scenario keys (``"wing.inertia_g_mm2"`` → kg·m², ...)."""
    g = lambda k: float(flat[k])  # noqa: E731
    if flat["mapper.mode"] != "voltage":
        raise ValueError("the reference model implements the voltage mapping only")
    if flat["wing.model"] != "lumped":
        raise ValueError(
            f'wing.model = "{flat["wing.model"]}": the reference model is the lumped wing '
            '(wing.inertia_g_mm2, drag Γ); use wing.model = "lumped"'
        )
    r3, kappa = g("dsa.r3_per_s"), g("dsa.kappa")
    b0 = kappa * r3 * r3 if flat["dsa.numerator"] == "raw" else peak_normalized_b0(r3, kappa)
    return Params(
        inertia=(g("wing.inertia_g_mm2") + g("motor.inertia_g_mm2")) * G_MM2,
        stiffness=g("wing.stiffness_n_mm_per_rad") * N_MM,
        drag=g("wing.drag_n_mm_s2_per_rad2") * N_MM,
        viscous=g("motor.viscous_n_mm_s_per_rad") * N_MM,
        coulomb=g("motor.coulomb_n_mm") * N_MM,
        stop_angle=g("wing.stop_deg") * DEG,
        stop_stiffness=g("wing.stop_stiffness_n_mm_per_rad") * N_MM,
        stop_damping=g("wing.stop_damping_n_mm_s_per_rad") * N_MM,
        resistance=g("motor.resistance_ohm"),
        ke=g("motor.ke_v_s_per_rad"),
        kt=g("motor.kt_n_mm_per_a") * N_MM,
        supply_v=g("bridge.supply_v"),
        mu=g("dsa.mu"),
        r3=r3,
        kappa=kappa,
        b0=b0,
        gain=g("mapper.gain_per_unit"),
        duty_max=g("mapper.duty_max"),
        deadband=g("mapper.deadband"),
        pwm_hz=g("control.pwm_hz"),
        blanking_s=g("estimator.blanking_us") * US,
        samples=int(g("estimator.samples")),
        spacing_s=g("estimator.spacing_us") * US,
        guard_s=g("estimator.guard_us") * US,
        phi0=g("sim.initial_phi_deg") * DEG,
        omega0=g("sim.initial_phi_dot_deg_per_s") * DEG,
        duration_s=g("sim.duration_s"),
        window_s=g("sim.analysis_window_s"),
    )


def duty_of(p: Params, tau: float) -> float:
    d = p.gain * p.mu * tau
    mag = abs(d)
    if mag <= p.deadband or mag == 0.0:
        return 0.0
    return math.copysign(min(mag, p.duty_max), d)


def wing_accel(p: Params, phi: float, omega: float, duty: float) -> float:
    """φ'' under the ideal averaged drive at signed duty ``duty``."""
    i = 0.0 if duty == 0.0 else abs(duty) * (math.copysign(p.supply_v, duty) - p.ke * omega) / p.resistance
    passive = p.viscous * omega + p.drag * abs(omega) * omega + p.stiffness * phi
    if p.coulomb > 0.0:
        passive += p.coulomb * math.tanh(omega / COULOMB_SMOOTHING_RAD_S)
    over = abs(phi) - p.stop_angle
    if over > 0.0:
        passive += math.copysign(p.stop_stiffness * over, phi) + p.stop_damping * omega
    return (p.kt * i - passive) / p.inertia


# ---------------------------------------------------------------------------- continuous
def run_continuous(p: Params, rtol: float = 1e-8) -> tuple[np.ndarray, np.ndarray]:
    """The paper's continuous-time loop; returns ``(t, phi)`` resampled at 20 kHz."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        phi, omega, tau, dtau = y
        d = duty_of(p, tau)
        return [omega, wing_accel(p, phi, omega, d), dtau, -p.alpha2 * dtau - p.alpha3 * tau - p.b0 * omega]

    sol = solve_ivp(rhs, (0.0, p.duration_s), [p.phi0, p.omega0, 0.0, 0.0], method="RK45",
                    rtol=rtol, atol=1e-10, max_step=1e-3, dense_output=True)
    if not sol.success:
        raise RuntimeError(sol.message)
    t = np.arange(0.0, p.duration_s, 1.0 / 20000.0)
    return t, sol.sol(t)[0]


# ------------------------------------------------------------------------------- sampled
def _zoh(p: Params, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact step of ``x' = A x + B v`` over one period with ``v`` held:
    ``x = [τ, τ']``, returns ``(Ad, Bd)``."""
    a = np.array([[0.0, 1.0], [-p.alpha3, -p.alpha2]])
    b = np.array([0.0, -p.b0])
    m = np.zeros((3, 3))
    m[:2, :2] = a
    m[:2, 2] = b
    e = expm(m * period)
    return e[:2, :2], e[:2, 2]


def sample_offsets(p: Params, duty: float, period: float) -> np.ndarray:
    """Where the synchronised estimator samples a period driven at ``duty``: a burst
    centred in the coast window ``[|d|T + blanking, T − guard]``, as many as fit."""
    start = abs(duty) * period + p.blanking_s
    window = period - p.guard_s - start
    if window < 0.0:
        return np.empty(0)
    fit = int(window / p.spacing_s) + 1 if p.spacing_s > 0.0 else p.samples
    count = min(fit, p.samples)
    span = (count - 1) * p.spacing_s
    return start + 0.5 * (window - span) + p.spacing_s * np.arange(count)


def run_sampled(p: Params, rtol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """The loop with the controller's PWM-period timing; returns ``(t, phi)`` at 20 kHz."""
    period = 1.0 / p.pwm_hz
    n = int(round(p.duration_s / period))
    ad, bd = _zoh(p, period)
    x = np.zeros(2)
    omega_hold = 0.0
    duty = 0.0  # period 0 coasts
    y = np.array([p.phi0, p.omega0])
    per_fine = 10  # 20 kHz at 2 kHz PWM
    fine = np.linspace(0.0, period, per_fine, endpoint=False)
    ts, phis = [], []
    for k in range(n):
        t0 = k * period
        d = duty
        sol = solve_ivp(lambda _t, s: [s[1], wing_accel(p, s[0], s[1], d)], (0.0, period), y,
                        method="RK45", rtol=rtol, atol=1e-12, dense_output=True)
        offs = sample_offsets(p, d, period)
        if offs.size:
            omega_hold = float(np.mean(sol.sol(offs)[1]))
        ts.append(t0 + fine)
        phis.append(sol.sol(fine)[0])
        y = sol.y[:, -1]
        x = ad @ x + bd * omega_hold
        duty = duty_of(p, float(x[0]))
    return np.concatenate(ts), np.concatenate(phis)


# ------------------------------------------------------------------------------ analysis
def steady(t: np.ndarray, phi: np.ndarray, window_s: float) -> tuple[float, float]:
    """``(frequency_hz, half_amplitude_deg)`` over the last ``window_s``."""
    sel = t >= t[-1] - window_s
    t, phi = t[sel], phi[sel]
    y = phi - phi.mean()
    i = np.nonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))[0]
    if i.size < 3:
        return float("nan"), float(np.degrees(np.max(np.abs(phi))))
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    freq = (i.size - 1) / (tc[-1] - tc[0])

    def vertex(seg: np.ndarray, j: int) -> float:
        if j == 0 or j == seg.size - 1:
            return float(seg[j])
        a, b, c = seg[j - 1], seg[j], seg[j + 1]
        den = a - 2 * b + c
        return float(b) if den == 0 else float(b - 0.125 * (a - c) ** 2 / den)

    amps = []
    for a, b in zip(i[:-1], i[1:]):
        seg = y[a : b + 2]
        amps.append(0.5 * (vertex(seg, int(np.argmax(seg))) - vertex(seg, int(np.argmin(seg)))))
    return float(freq), float(np.degrees(np.mean(amps)))


def frequency_amplitude(flat: dict[str, Any], timing: str = "sampled") -> tuple[float, float]:
    """Steady ``(frequency_hz, half_amplitude_deg)`` of the scenario keys ``flat``."""
    p = params_from_keys(flat)
    t, phi = run_sampled(p) if timing == "sampled" else run_continuous(p)
    return steady(t, phi, p.window_s)
