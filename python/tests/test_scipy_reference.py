"""Independent check: the averaged model's equations integrated with scipy's solve_ivp
(python/benchmarks/scipy_model.py, written from the documented equations, calling nothing
of the simulator) against ``dsa_wing.simulate`` at several parameter points.

The comparison uses the ideal PWM average ``ī = |d|(sign(d)V_s − K_e φ')/R``
(``sim.averaged_model = "ideal"``), the uncompensated mapper (``mapper.rl_compensation =
"off"``: the ideal drive has no RL rise) and an ideal converter (no noise, 24 bits), so
that the controller's speed estimate is the true back-EMF at its sample instants.

Tolerances:
- ``sampled`` reference (the controller's PWM-period timing of docs/core-api.md, exact
  ZOH dSA step): steady frequency and half amplitude within 5e-5 relative. Measured
  agreement is 1e-5 or better; what remains is the f32 control path and RK4 with one
  step per 500 µs PWM period in the simulator.
- ``continuous`` reference (the paper's Eqs. 1–2 with the true velocity and no delay):
  frequency within 1.5 %, amplitude within 5 %, and in the direction the measurement lag
  of the sampled loop must push them (lower frequency, larger amplitude; PHYSICS-NOTES §3:
  a 0.25 ms lag lowers the frequency ≈ 1 % and raises the amplitude ≈ 4 %). Measured:
  +0.4…0.7 % and −1.6…−3 %.
"""

from __future__ import annotations

import pytest
from scipy_model import frequency_amplitude

import dsa_wing

# The lumped wing: the model of the reference (the default robot's is blade_element).
IDEAL = {"wing": {"model": "lumped"}, "sim": {"averaged_model": "ideal"},
         "mapper": {"rl_compensation": "off"}, "adc": {"noise_mv": 0.0, "bits": 24}}

POINTS = [
    {"dsa": {"mu": 125, "r3_per_s": 60}},
    {"dsa": {"mu": 90, "r3_per_s": 45}},
    {"dsa": {"mu": 180, "r3_per_s": 100}},
    {"dsa": {"mu": 60, "r3_per_s": 30, "kappa": 0.3},
     "wing": {"inertia_g_mm2": 850, "drag_n_mm_s2_per_rad2": 6e-4}},
]


def _ids(p: dict) -> str:
    return ",".join(f"{k}={v}" for sec in p.values() for k, v in sec.items())


@pytest.fixture(scope="module", params=POINTS, ids=_ids)
def point(request):
    sc = dsa_wing.scenario(dsa_wing.scenario(**IDEAL), **request.param)
    s = dsa_wing.simulate(sc).summary()
    assert s["converged"], s
    return sc.to_flat(), s["frequency_hz"], s["amplitude_deg"]


def test_the_reference_refuses_another_wing_model():
    # The reference is the lumped wing's equation: the default robot's blade-element wing
    # (whose inertia and drag are not wing.inertia_g_mm2, Γ) is refused naming the key.
    from scipy_model import params_from_keys

    with pytest.raises(ValueError, match="wing.model"):
        params_from_keys(dsa_wing.Scenario().to_flat())
    params_from_keys(dsa_wing.scenario("nominal").to_flat())


def test_sampled_reference_matches(point):
    flat, f_sim, a_sim = point
    f_ref, a_ref = frequency_amplitude(flat, "sampled")
    assert f_sim == pytest.approx(f_ref, rel=5e-5)
    assert a_sim == pytest.approx(a_ref, rel=5e-5)


def test_continuous_paper_model_is_close_and_leads(point):
    flat, f_sim, a_sim = point
    f_ref, a_ref = frequency_amplitude(flat, "continuous")
    assert f_sim == pytest.approx(f_ref, rel=0.015)
    assert a_sim == pytest.approx(a_ref, rel=0.05)
    assert f_sim < f_ref and a_sim > a_ref
