//! Cross-key rules: what a value must satisfy given the values of other keys, checked
//! before the scenario reaches dsa-core so that every message names all the keys a rule
//! involves, with the values the user gave; and the ranges `dsa-sim keys` lists, which are
//! what is accepted at the defaults of the other keys.
//!
//! The rules (SI inside, key units in the messages):
//!
//! | rule | keys |
//! |---|---|
//! | dSA poles `r3`, `κ r3` within `[1e-4, 0.5] × f_PWM` (dsa-core [`MIN_POLE_TIMES_PERIOD`], [`MAX_POLE_TIMES_PERIOD`]) | `dsa.r3_per_s`, `dsa.kappa`, `control.pwm_hz` |
//! | synchronised: blanking, spacing, guard each ≤ the PWM period | the key, `control.pwm_hz` |
//! | synchronised: `duty_max ≤ 1 − (blanking + guard + (samples − 1) spacing) f_PWM` | `mapper.duty_max`, `estimator.blanking_us`, `estimator.guard_us`, `estimator.spacing_us`, `estimator.samples`, `control.pwm_hz` |
//! | free-running: rate ≥ 2 f_PWM, gap ≥ the period, `duty_max ≤ 1 − f_PWM / rate` | `adc.free_running_hz`, `estimator.max_gap_us`, `mapper.duty_max`, `control.pwm_hz` |
//! | `deadband < duty_max` | `mapper.deadband`, `mapper.duty_max` |
//! | the lumped wing's inertia and drag left at their defaults on the blade-element wing (they would be ignored) | `wing.model`, `wing.inertia_g_mm2`, `wing.drag_n_mm_s2_per_rad2` |
//! | supply window, analysis window, obstacle times, sensor Nyquist | the two keys |
//! | force-sensor FIR order ≤ [`MAX_ORDER`] | `sensor.passband_hz`, `sensor.stopband_db`, `sensor.steepness`, `control.pwm_hz` |
//! | stiffest mode: ≤ [`MAX_SUBSTEPS_PER_PERIOD`] stable RK4 steps per period | the inertia keys (the blade-element wing's geometry and densities) and the stiff terms' keys |
//! | with a cage: the same for a rigid pole contact at the wing tip ([`check_cage_stiffness`]) | `cage.contact_stiffness_n_per_mm`, `cage.contact_damping_n_s_per_m`, the inertia keys, `control.pwm_hz` |
//!
//! dsa-core checks the same rules in `f32` afterwards; its errors are translated by
//! [`crate::config::core_error`].

use dsa_core::dsa::{MAX_POLE_TIMES_PERIOD, MIN_POLE_TIMES_PERIOD};

use crate::config::keys::{fmt_num, KeySpec, Kind, Value};
use crate::config::params::RlCompensationMode;
use crate::config::params::{spec, EstimatorMethod, PitchModel, WingModel, KEY, KEYS};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::plant::cage::{PoleStop, PoleStops, WingYield};
use crate::plant::force_sensor::{kaiser_order, MAX_ORDER};
use crate::plant::wing::{Load, MechState};
use crate::plant::MAX_SUBSTEPS_PER_PERIOD;

/// The label `dsa-sim keys` shows for the keys of the stable-step rule, instead of listing
/// them all.
pub const STIFFNESS_KEYS: &str = "the inertia, stiffness and damping keys (stable RK4 step)";

/// The groups of keys that rules tie together (what `dsa-sim keys` lists as "depends on");
/// the last one is the stable-step rule ([`STIFFNESS_KEYS`]).
pub const RULE_KEYS: &[&[&str]] = &[
    &[KEY.dsa.r3_per_s, KEY.dsa.kappa, KEY.control.pwm_hz],
    &[
        KEY.mapper.duty_max,
        KEY.estimator.blanking_us,
        KEY.estimator.guard_us,
        KEY.estimator.spacing_us,
        KEY.estimator.samples,
        KEY.control.pwm_hz,
    ],
    &[
        KEY.mapper.duty_max,
        KEY.adc.free_running_hz,
        KEY.estimator.max_gap_us,
        KEY.control.pwm_hz,
        KEY.estimator.method,
    ],
    &[KEY.mapper.deadband, KEY.mapper.duty_max],
    &[
        KEY.motor.inductance_uh,
        KEY.motor.resistance_ohm,
        KEY.mapper.duty_max,
        KEY.control.pwm_hz,
        KEY.mapper.rl_compensation,
    ],
    &[KEY.control.supply_min_v, KEY.control.supply_max_v],
    &[KEY.sim.analysis_window_s, KEY.sim.duration_s],
    &[KEY.obstacle.t_on_s, KEY.obstacle.t_off_s],
    &[KEY.catch.t_on_s, KEY.catch.t_off_s],
    &[
        KEY.wing.model,
        KEY.wing.pitch_model,
        KEY.motor.gear_mesh_loss,
    ],
    &[
        KEY.wing.model,
        KEY.wing.inertia_g_mm2,
        KEY.wing.drag_n_mm_s2_per_rad2,
    ],
    &[
        KEY.sensor.passband_hz,
        KEY.sensor.stopband_db,
        KEY.sensor.steepness,
        KEY.control.pwm_hz,
    ],
    &[
        KEY.wing.inertia_g_mm2,
        KEY.motor.inertia_g_mm2,
        KEY.wing.cut_fraction,
        KEY.wing.stiffness_n_mm_per_rad,
        KEY.wing.stop_stiffness_n_mm_per_rad,
        KEY.wing.stop_damping_n_mm_s_per_rad,
        KEY.motor.viscous_n_mm_s_per_rad,
        KEY.motor.coulomb_n_mm,
        KEY.obstacle.stiffness_n_mm_per_rad,
        KEY.obstacle.damping_n_mm_s_per_rad,
        KEY.control.pwm_hz,
        KEY.wing.model,
        KEY.wing.planform,
        KEY.wing.span_mm,
        KEY.wing.root_offset_mm,
        KEY.wing.chord_mm,
        KEY.wing.membrane_g_per_m2,
        KEY.wing.spar_g_per_m,
        KEY.wing.hub_inertia_g_mm2,
        KEY.wing.air_density_kg_m3,
        KEY.wing.elements,
        KEY.wing.hinge_viscous_n_mm_s_per_rad,
        KEY.wing.hinge_coulomb_n_mm,
        KEY.wing.pitch_model,
        KEY.wing.pitch_stop_stiffness_n_mm_per_rad,
        KEY.wing.pitch_stop_damping_n_mm_s_per_rad,
        KEY.motor.gear_mesh_loss,
        KEY.cage.layout,
        KEY.cage.contact_stiffness_n_per_mm,
        KEY.cage.contact_damping_n_s_per_m,
    ],
];

/// The keys a key's accepted range depends on, in declaration order; the keys of the
/// stable-step rule that no other rule shares are shown as [`STIFFNESS_KEYS`], once.
#[must_use]
pub fn depends_on(key: &str) -> Vec<&'static str> {
    let (stiff, rest) = RULE_KEYS.split_last().unwrap_or((&RULE_KEYS[0], &[]));
    let mut out: Vec<&'static str> = KEYS
        .iter()
        .map(|s| s.key)
        .filter(|k| *k != key && rest.iter().any(|g| g.contains(&key) && g.contains(k)))
        .collect();
    if stiff.contains(&key) {
        out.push(STIFFNESS_KEYS);
    }
    out
}

/// `key = value` as the user wrote it (the scenario's stored value).
fn shown(s: &Scenario, key: &str) -> String {
    s.user_value(key)
        .map_or_else(|| "?".into(), |v| v.to_string())
}

/// A violated cross-key rule: led by the first of `keys` that is not at its default (the
/// one the user most likely changed), the others listed with their values.
fn cross(s: &Scenario, keys: &[&str], rule: impl std::fmt::Display) -> SimError {
    let at_default = |k: &str| {
        let d = spec(k).map(|sp| sp.default);
        match (s.user_value(k), d) {
            (Some(Value::Num(x)), Some(crate::config::keys::DefaultValue::Num(y))) => x == y,
            (Some(Value::Text(t)), Some(crate::config::keys::DefaultValue::Str(y))) => t == y,
            _ => true,
        }
    };
    let lead = keys
        .iter()
        .copied()
        .find(|k| !at_default(k))
        .unwrap_or(keys[0]);
    let others: Vec<String> = keys
        .iter()
        .filter(|k| **k != lead)
        .map(|k| format!("{k} = {}", shown(s, k)))
        .collect();
    SimError::InvalidValue {
        key: lead.to_string(),
        value: shown(s, lead),
        allowed: format!("with {}: {rule}", others.join(", ")),
    }
}

/// Six significant digits, for derived bounds in messages.
fn g(x: f64) -> String {
    fmt_num(round6(x))
}

/// Checks every cross-key rule (see the module docs) on `s`.
pub fn check(s: &Scenario) -> Result<(), SimError> {
    let p = s.params();
    let f = p.control.pwm_hz;
    let period_us = 1e6 / f;

    let (r3, kappa) = (p.dsa.r3_per_s, p.dsa.kappa);
    let (fast, slow) = (kappa.max(1.0), kappa.min(1.0));
    let (lo, hi) = (
        f64::from(MIN_POLE_TIMES_PERIOD) * f / slow,
        f64::from(MAX_POLE_TIMES_PERIOD) * f / fast,
    );
    if !(r3 >= lo * (1.0 - 1e-9) && r3 <= hi * (1.0 + 1e-9)) {
        return Err(cross(
            s,
            &[KEY.dsa.r3_per_s, KEY.dsa.kappa, KEY.control.pwm_hz],
            format_args!(
                "the dSA poles r3 and κ·r3 must lie in [{}, {}] × control.pwm_hz, so r3 must be in [{}, {}]",
                MIN_POLE_TIMES_PERIOD,
                MAX_POLE_TIMES_PERIOD,
                g(lo),
                g(hi)
            ),
        ));
    }

    if p.wing.model != WingModel::BladeElement
        && (p.wing.pitch_model == PitchModel::Dynamic || p.motor.gear_mesh_loss > 0.0)
    {
        return Err(cross(
            s,
            &[KEY.wing.model, KEY.wing.pitch_model, KEY.motor.gear_mesh_loss],
            format_args!(
                "wing.pitch_model = \"dynamic\" and motor.gear_mesh_loss > 0 need wing.model = \"blade_element\" (the lumped wing has neither a pitch hinge nor the mesh loss)"
            ),
        ));
    }

    if p.wing.model == WingModel::BladeElement {
        let d = crate::config::params::Params::default();
        if p.wing.inertia_g_mm2 != d.wing.inertia_g_mm2
            || p.wing.drag_n_mm_s2_per_rad2 != d.wing.drag_n_mm_s2_per_rad2
        {
            return Err(cross(
                s,
                &[
                    KEY.wing.model,
                    KEY.wing.inertia_g_mm2,
                    KEY.wing.drag_n_mm_s2_per_rad2,
                ],
                format_args!(
                    "wing.inertia_g_mm2 and wing.drag_n_mm_s2_per_rad2 belong to wing.model = \"lumped\" and would be ignored: the blade-element wing's inertia and drag follow from its geometry (wing.span_mm, wing.chord_mm, wing.membrane_g_per_m2, …); set wing.model = \"lumped\" to use them, or leave them at their defaults ({} g·mm², {} N·mm·s²/rad²)",
                    g(d.wing.inertia_g_mm2),
                    g(d.wing.drag_n_mm_s2_per_rad2)
                ),
            ));
        }
    }

    let e = &p.estimator;
    match e.method {
        EstimatorMethod::Synchronized => {
            for key in [
                KEY.estimator.blanking_us,
                KEY.estimator.spacing_us,
                KEY.estimator.guard_us,
            ] {
                let v = match key {
                    k if k == KEY.estimator.blanking_us => e.blanking_us,
                    k if k == KEY.estimator.spacing_us => e.spacing_us,
                    _ => e.guard_us,
                };
                if v > period_us {
                    return Err(cross(
                        s,
                        &[key, KEY.control.pwm_hz],
                        format_args!(
                            "must be ≤ the PWM period 1e6/control.pwm_hz = {} µs",
                            g(period_us)
                        ),
                    ));
                }
            }
            let window = e.blanking_us + e.guard_us + f64::from(e.samples - 1) * e.spacing_us;
            let max = 1.0 - window / period_us;
            if p.mapper.duty_max > max * (1.0 + 1e-9) {
                return Err(cross(
                    s,
                    &[
                        KEY.mapper.duty_max,
                        KEY.estimator.blanking_us,
                        KEY.estimator.guard_us,
                        KEY.estimator.samples,
                        KEY.estimator.spacing_us,
                        KEY.control.pwm_hz,
                    ],
                    format_args!(
                        "the sampling window blanking + guard + (samples − 1)·spacing = {} µs must fit after the ON time of every period, so mapper.duty_max must be ≤ 1 − window × control.pwm_hz = {}{}",
                        g(window),
                        g(max),
                        if max <= 0.0 { " (no duty fits: shorten the window or lower control.pwm_hz)" } else { "" }
                    ),
                ));
            }
        }
        EstimatorMethod::FreeRunning => {
            let rate = p.adc.free_running_hz;
            if rate < 2.0 * f {
                return Err(cross(
                    s,
                    &[
                        KEY.adc.free_running_hz,
                        KEY.control.pwm_hz,
                        KEY.estimator.method,
                    ],
                    format_args!("must be ≥ 2 × control.pwm_hz = {}", g(2.0 * f)),
                ));
            }
            if e.max_gap_us < period_us * (1.0 - 1e-9) {
                return Err(cross(
                    s,
                    &[
                        KEY.estimator.max_gap_us,
                        KEY.control.pwm_hz,
                        KEY.estimator.method,
                    ],
                    format_args!(
                        "must be ≥ the PWM period 1e6/control.pwm_hz = {} µs",
                        g(period_us)
                    ),
                ));
            }
            let max = 1.0 - f / rate;
            if p.mapper.duty_max > max * (1.0 + 1e-9) {
                return Err(cross(
                    s,
                    &[
                        KEY.mapper.duty_max,
                        KEY.adc.free_running_hz,
                        KEY.control.pwm_hz,
                        KEY.estimator.method,
                    ],
                    format_args!(
                        "a free-running sample must fall in the off time of every period, so mapper.duty_max must be ≤ 1 − control.pwm_hz / adc.free_running_hz = {}",
                        g(max)
                    ),
                ));
            }
        }
    }
    // The RL on-time compensation (dsa-core `RlCompensation::validate`) needs the winding's
    // current to decay within the coast of the longest pulse: L/R ≤ (1 − duty_max)·T/2.
    if p.mapper.rl_compensation == RlCompensationMode::On {
        let tau_us = p.motor.inductance_uh / p.motor.resistance_ohm;
        let max_us = (1.0 - p.mapper.duty_max) * period_us / 2.0;
        if tau_us > max_us * (1.0 + 1e-6) {
            return Err(cross(
                s,
                &[
                    KEY.motor.inductance_uh,
                    KEY.motor.resistance_ohm,
                    KEY.mapper.duty_max,
                    KEY.control.pwm_hz,
                    KEY.mapper.rl_compensation,
                ],
                format_args!(
                    "the RL compensation needs the winding current to decay within the coast of the longest pulse: L/R = {} µs must be ≤ (1 − mapper.duty_max)·T/2 = {} µs (or set mapper.rl_compensation = \"off\")",
                    g(tau_us),
                    g(max_us)
                ),
            ));
        }
    }
    if p.mapper.deadband >= p.mapper.duty_max {
        return Err(cross(
            s,
            &[KEY.mapper.deadband, KEY.mapper.duty_max],
            "mapper.deadband must be below mapper.duty_max",
        ));
    }
    let order = kaiser_order(
        f,
        p.sensor.passband_hz,
        p.sensor.stopband_db,
        p.sensor.steepness,
    );
    // NaN (a degenerate design) is refused too.
    if order.is_nan() || order > MAX_ORDER as f64 {
        return Err(cross(
            s,
            &[
                KEY.sensor.passband_hz,
                KEY.sensor.stopband_db,
                KEY.sensor.steepness,
                KEY.control.pwm_hz,
            ],
            format_args!(
                "the force sensor's Kaiser FIR would need order {} (sample rate control.pwm_hz, transition width (1 − steepness)(pwm_hz/2 − passband)), more than the {} allowed: lower the attenuation or the steepness, or the passband edge",
                g(order),
                MAX_ORDER
            ),
        ));
    }

    check_stiffness(s)?;
    if s.cage().is_some() {
        check_cage_stiffness(s)?;
    }
    Ok(())
}

/// The stiffest pole contact a wing can meet — rigid, at the tip (lever `r_tip`: stiffness
/// `k_c r_tip²`, damping `c_c r_tip²`) — must be integrable within
/// [`MAX_SUBSTEPS_PER_PERIOD`] stable RK4 steps per period. Checked for `cage.layout =
/// "hexagon"` and by the pole-strike study (which uses the `cage.*` contact without the
/// layout).
pub fn check_cage_stiffness(s: &Scenario) -> Result<(), SimError> {
    let mut m = s.plant_model();
    let w = s.blade_element_wing();
    let r_tip = w.root_offset + w.length;
    let mut stops = PoleStops::empty(s.contact_law(), WingYield::Rigid);
    stops.push(PoleStop {
        lever: r_tip,
        ..PoleStop::default()
    });
    m.mech.load = Load::Poles {
        stops,
        strings: None,
    };
    let h = m.stable_step(MechState::default(), true);
    let need = s.period_s() / h;
    if need <= MAX_SUBSTEPS_PER_PERIOD as f64 {
        return Ok(());
    }
    Err(cross(
        s,
        &[
            KEY.cage.contact_damping_n_s_per_m,
            KEY.cage.contact_stiffness_n_per_mm,
            KEY.control.pwm_hz,
        ],
        format_args!(
            "a rigid pole contact at the wing tip ({} mm) needs RK4 steps ≤ {} s to stay stable, {} per PWM period, more than the {} allowed",
            g(r_tip * 1e3),
            g(h),
            g(need.ceil()),
            MAX_SUBSTEPS_PER_PERIOD
        ),
    ))
}

/// The stiffest mode of the mechanics (in contact with the stop and the obstacle, at rest)
/// must be integrable within [`MAX_SUBSTEPS_PER_PERIOD`] stable RK4 steps per period.
fn check_stiffness(s: &Scenario) -> Result<(), SimError> {
    let mut m = s.plant_model();
    let obstacle = s.obstacle_event().map(|(o, _, _)| o);
    if let Some(o) = obstacle {
        m.mech.load = Load::Obstacle(o);
    }
    let h = m.stable_step(MechState::default(), true);
    let period = s.period_s();
    let need = period / h;
    if need <= MAX_SUBSTEPS_PER_PERIOD as f64 {
        return Ok(());
    }
    // The terms of the bound, to name the ones that make it stiff.
    let mech = &m.mech;
    let i = mech.inertia;
    // The blade-element wing's inertia comes from its geometry and densities, its hinge
    // losses add to the gearbox's.
    let blade = s.params().wing.model == WingModel::BladeElement;
    let mut keys = if blade {
        vec![
            KEY.wing.model,
            KEY.wing.chord_mm,
            KEY.wing.span_mm,
            KEY.wing.membrane_g_per_m2,
            KEY.wing.spar_g_per_m,
            KEY.wing.hub_inertia_g_mm2,
            KEY.motor.inertia_g_mm2,
        ]
    } else {
        vec![KEY.wing.inertia_g_mm2, KEY.motor.inertia_g_mm2]
    };
    let (viscous, coulomb) = if blade {
        (
            KEY.wing.hinge_viscous_n_mm_s_per_rad,
            KEY.wing.hinge_coulomb_n_mm,
        )
    } else {
        (KEY.motor.viscous_n_mm_s_per_rad, KEY.motor.coulomb_n_mm)
    };
    let mut terms: Vec<(&str, f64)> = vec![
        (viscous, mech.viscous / i),
        (coulomb, mech.coulomb / 0.5 / i),
        (KEY.wing.stop_damping_n_mm_s_per_rad, mech.stop_damping / i),
        (KEY.wing.stiffness_n_mm_per_rad, (mech.stiffness / i).sqrt()),
        (
            KEY.wing.stop_stiffness_n_mm_per_rad,
            (mech.stop_stiffness / i).sqrt(),
        ),
    ];
    if let Some(o) = obstacle {
        terms.push((KEY.obstacle.damping_n_mm_s_per_rad, o.damping / i));
        terms.push((
            KEY.obstacle.stiffness_n_mm_per_rad,
            (o.stiffness / i).sqrt(),
        ));
    }
    let total: f64 = terms.iter().map(|t| t.1).sum();
    for (k, v) in &terms {
        if *v >= 0.1 * total {
            keys.push(k);
        }
    }
    keys.push(KEY.control.pwm_hz);
    Err(cross(
        s,
        &keys,
        format_args!(
            "the stiffest mode of the wing (|λ| up to {} 1/s in contact) needs RK4 steps ≤ {} s to stay stable, {} per PWM period, more than the {} allowed",
            g(crate::plant::wing::RK4_STABLE_H_LAMBDA / h),
            g(h),
            g(need.ceil()),
            MAX_SUBSTEPS_PER_PERIOD
        ),
    ))
}

/// Whether `key = x`, all other keys at their defaults, is accepted.
fn accepted_at_defaults(key: &str, x: f64) -> bool {
    let mut s = Scenario::defaults();
    s.set_from_value(key, Value::Num(x)).is_ok() && s.check_consistency().is_ok()
}

/// `x` rounded to 6 significant digits.
fn round6(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{x:.5e}").parse().unwrap_or(x)
}

/// `x` rounded to 6 significant digits towards `to`.
fn round6_towards(x: f64, to: f64) -> f64 {
    let r = round6(x);
    if (r - x) * (to - x) >= 0.0 {
        return r;
    }
    // One unit of the sixth digit back towards `to`.
    let unit = 10f64.powi(x.abs().log10().floor() as i32 - 5);
    round6(r + unit * (to - x).signum())
}

/// One end of the accepted interval of a real key at the defaults, between the accepted
/// `inside` and the declared end `end`: `(shown bound, inclusive)`. The bound shown has 6
/// significant digits: the limit itself when it is such a number (inclusive when it is
/// accepted, exclusive when it is not but everything just inside is), else the nearest
/// accepted such number inside.
fn real_end(key: &str, inside: f64, end: f64, end_ok: bool) -> (f64, bool) {
    if end_ok {
        return (end, true);
    }
    let (mut a, mut b) = (inside, end); // a accepted, b rejected
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m == a || m == b {
            break;
        }
        if accepted_at_defaults(key, m) {
            a = m;
        } else {
            b = m;
        }
    }
    let c = round6(b);
    let toward = inside - c;
    if accepted_at_defaults(key, c) {
        (c, true)
    } else if accepted_at_defaults(key, c + toward * 1e-9) && accepted_at_defaults(key, a) {
        let just_inside = c + (inside - c).signum() * c.abs().max(1e-300) * 1e-9;
        if accepted_at_defaults(key, just_inside) {
            (c, false)
        } else {
            (round6_towards(a, inside), true)
        }
    } else {
        (round6_towards(a, inside), true)
    }
}

/// What a key accepts, as `dsa-sim keys` lists it: the declared range where no rule ties
/// the key to others; otherwise the range accepted at the defaults of the other keys and
/// the keys it depends on (and the declared range when that is wider).
///
/// ```
/// use dsa_sim::config::params::spec;
/// use dsa_sim::config::rules::accepted;
/// assert_eq!(accepted(spec("dsa.mu").unwrap()), "a number in [0, 10000]");
/// let r3 = accepted(spec("dsa.r3_per_s").unwrap());
/// assert!(r3.starts_with("a number in [0.4, 1000] at the defaults (depends on control.pwm_hz, dsa.kappa"), "{r3}");
/// ```
#[must_use]
pub fn accepted(s: &KeySpec) -> String {
    let deps = depends_on(s.key);
    if deps.is_empty() {
        return s.kind.describe();
    }
    let default = match s.default {
        crate::config::keys::DefaultValue::Num(x) => x,
        _ => {
            return format!("{} (depends on {})", s.kind.describe(), deps.join(", "));
        }
    };
    let range = match s.kind {
        Kind::Real { min, max, min_open } => {
            let lo_probe = if min_open {
                // Values below f32's smallest normal number reach dsa-core as 0.
                if min == 0.0 {
                    f64::from(f32::MIN_POSITIVE)
                } else {
                    min + min.abs() * 1e-12
                }
            } else {
                min
            };
            let (hi, hi_in) = real_end(s.key, default, max, accepted_at_defaults(s.key, max));
            let lo_ok = accepted_at_defaults(s.key, lo_probe);
            let (lo, lo_in) = if lo_ok {
                (min, !min_open)
            } else {
                real_end(s.key, default, lo_probe, false)
            };
            let widened = (lo, hi) != (min, max) || lo_in == min_open || !hi_in;
            let r = format!(
                "a number in {}{}, {}{}",
                if lo_in { "[" } else { "(" },
                fmt_num(lo),
                fmt_num(hi),
                if hi_in { "]" } else { ")" }
            );
            if widened {
                format!(
                    "{r} at the defaults (depends on {}; never outside {})",
                    deps.join(", "),
                    s.kind.describe().trim_start_matches("a number in ")
                )
            } else {
                format!("{r} (depends on {})", deps.join(", "))
            }
        }
        Kind::Integer { min, max } => {
            let ok = |n: i64| accepted_at_defaults(s.key, n as f64);
            let d = default as i64;
            let mut hi = max;
            while hi > d && !ok(hi) {
                hi -= 1;
            }
            let mut lo = min;
            while lo < d && !ok(lo) {
                lo += 1;
            }
            if (lo, hi) == (min, max) {
                format!("{} (depends on {})", s.kind.describe(), deps.join(", "))
            } else {
                format!(
                    "an integer in [{lo}, {hi}] at the defaults (depends on {}; never outside [{min}, {max}])",
                    deps.join(", ")
                )
            }
        }
        _ => format!("{} (depends on {})", s.kind.describe(), deps.join(", ")),
    };
    range
}
