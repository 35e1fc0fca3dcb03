//! Issue 14, items 4 and 9: range messages that agree with the checks, and runs that blow
//! up or lose energy ending with a named error (docs/reliability.md).

use dsa_sim::config::keys::Kind;
use dsa_sim::config::params::{KEY, KEYS};
use dsa_sim::config::rules::accepted;
use dsa_sim::{simulate_with, RunOptions, Scenario, SimError, ENERGY_RESIDUAL_MAX};

/// The defaults with the lumped wing (the wing these cases name: `wing.inertia_g_mm2`,
/// `wing.drag_n_mm_s2_per_rad2`) over a 0.4 s run, with `key=value` settings as a user
/// types them.
fn scenario(sets: &[&str]) -> Result<Scenario, SimError> {
    let mut s = Scenario::defaults();
    s.edit(|p| {
        p.wing.model = dsa_sim::config::params::WingModel::Lumped;
        p.sim.duration_s = 0.4;
        p.sim.analysis_window_s = 0.2;
    })?;
    for kv in sets {
        let (k, v) = kv.split_once('=').expect("key=value");
        s.set_from_text(k, v)?;
    }
    s.check_consistency()?;
    Ok(s)
}

fn run(sets: &[&str]) -> Result<dsa_sim::Run, SimError> {
    let s = scenario(sets)?;
    simulate_with(
        &s,
        &RunOptions {
            record: true,
            progress: None,
        },
    )
}

/// Either every recorded φ is finite and the energy balances, or the run ended with one of
/// the named numerical errors (or was refused up front naming `key`).
fn finite_or_named(sets: &[&str], key: &str) {
    match run(sets) {
        Ok(r) => {
            assert!(r.trace.phi.iter().all(|x| x.is_finite()), "{sets:?}");
            assert!(r.summary.amplitude_deg.is_finite());
            assert!(r.summary.power.balance_residual.abs() <= ENERGY_RESIDUAL_MAX);
        }
        Err(SimError::NonFinite { period, .. }) => assert!(period < 800),
        Err(SimError::EnergyBalance {
            residual, bound, ..
        }) => {
            assert!(residual.abs() > bound)
        }
        Err(e @ SimError::InvalidValue { .. }) => {
            let m = e.to_string();
            assert!(m.contains(key) && m.contains("RK4"), "{m}");
        }
        Err(e) => panic!("{sets:?}: unexpected {e}"),
    }
}

#[test]
fn stiff_stop_stays_finite_or_named_error() {
    finite_or_named(
        &["wing.stop_damping_n_mm_s_per_rad=10000", "wing.stop_deg=20"],
        KEY.wing.stop_damping_n_mm_s_per_rad,
    );
    // Sub-stepping keeps it finite: what is left is at most an energy-balance error.
    let e = run(&["wing.stop_damping_n_mm_s_per_rad=10000", "wing.stop_deg=20"]);
    assert!(!matches!(e, Err(SimError::NonFinite { .. })));
}

#[test]
fn tiny_inertia_refused_naming_inertia_keys() {
    let e = scenario(&["wing.inertia_g_mm2=1e-9", "motor.inertia_g_mm2=0"]).unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("wing.inertia_g_mm2 = 1e-9") && m.contains("motor.inertia_g_mm2 = 0"),
        "{m}"
    );
    finite_or_named(
        &["wing.inertia_g_mm2=1e-9", "motor.inertia_g_mm2=0"],
        KEY.wing.inertia_g_mm2,
    );
}

#[test]
fn drag_100_finite_or_named_error() {
    finite_or_named(
        &["wing.drag_n_mm_s2_per_rad2=100"],
        KEY.wing.drag_n_mm_s2_per_rad2,
    );
}

#[test]
fn obstacle_damping_1e6_refused() {
    let e = scenario(&["obstacle.mode=rigid", "obstacle.damping_n_mm_s_per_rad=1e6"]).unwrap_err();
    let m = e.to_string();
    assert!(
        m.starts_with("obstacle.damping_n_mm_s_per_rad = 1000000"),
        "{m}"
    );
    assert!(m.contains("wing.inertia_g_mm2 = 600"), "{m}");
}

#[test]
fn absurd_sensor_filter_refused() {
    let t = std::time::Instant::now();
    let e = scenario(&[
        "sensor.passband_hz=999",
        "sensor.stopband_db=200",
        "sensor.steepness=0.999",
    ])
    .unwrap_err();
    let m = e.to_string();
    for k in [
        KEY.sensor.passband_hz,
        KEY.sensor.stopband_db,
        KEY.sensor.steepness,
    ] {
        assert!(m.contains(k), "{m}");
    }
    assert!(m.contains("10000 allowed"), "{m}");
    assert!(t.elapsed().as_secs_f64() < 1.0);
    // The paper's filter and a steep one still pass.
    scenario(&["sensor.steepness=0.99"]).unwrap();
}

#[test]
fn coulomb_100_energy_residual_flagged() {
    // With the step within RK4's stability limit the ledger balances; without it (the
    // old single 500 µs step) it was off by 15 % while the run said "converged".
    match run(&["motor.coulomb_n_mm=100"]) {
        Ok(r) => assert!(
            r.summary.power.balance_residual.abs() <= ENERGY_RESIDUAL_MAX,
            "{}",
            r.summary.power.balance_residual
        ),
        Err(SimError::EnergyBalance { .. }) => {}
        Err(e) => panic!("{e}"),
    }
    let m = SimError::EnergyBalance {
        first_period: 2000,
        last_period: 3999,
        residual: -0.154,
        bound: ENERGY_RESIDUAL_MAX,
    }
    .to_string();
    assert!(
        m.starts_with("periods 2000–3999: energy balance residual -1.540e-1"),
        "{m}"
    );
}

#[test]
fn r3_range_message_matches_check() {
    scenario(&["dsa.r3_per_s=1000"]).unwrap();
    scenario(&["dsa.r3_per_s=0.4"]).unwrap();
    let m = scenario(&["dsa.r3_per_s=1001"]).unwrap_err().to_string();
    assert!(
        m.contains("dsa.kappa = 0.5") && m.contains("control.pwm_hz = 2000"),
        "{m}"
    );
    assert!(m.contains("[0.4, 1000]"), "{m}");
    let listed = accepted(dsa_sim::config::params::spec(KEY.dsa.r3_per_s).unwrap());
    assert!(
        listed.starts_with("a number in [0.4, 1000] at the defaults"),
        "{listed}"
    );
}

#[test]
fn pwm_50k_names_keys() {
    let m = scenario(&["control.pwm_hz=50000"]).unwrap_err().to_string();
    assert!(
        m.starts_with("control.pwm_hz = 50000: with mapper.duty_max = 0.7"),
        "{m}"
    );
    for k in [
        "estimator.blanking_us = 20",
        "estimator.guard_us = 10",
        "estimator.samples = 4",
        "estimator.spacing_us = 5",
    ] {
        assert!(m.contains(k), "{m}");
    }
    assert!(!m.contains("0.699999"), "{m}");
}

#[test]
fn pwm_100_and_kappa_100_blame_what_changed() {
    let m = scenario(&["control.pwm_hz=100"]).unwrap_err().to_string();
    assert!(
        m.starts_with("control.pwm_hz = 100: with dsa.r3_per_s = 60, dsa.kappa = 0.5"),
        "{m}"
    );
    let m = scenario(&["dsa.kappa=100"]).unwrap_err().to_string();
    assert!(
        m.starts_with("dsa.kappa = 100: with dsa.r3_per_s = 60, control.pwm_hz = 2000"),
        "{m}"
    );
}

#[test]
fn tiny_value_not_printed_as_zero() {
    let m = scenario(&["dsa.r3_per_s=5e-324"]).unwrap_err().to_string();
    assert!(m.starts_with("dsa.r3_per_s = 5e-324:"), "{m}");
    // A dsa-core error shows the user's value, not its f32 round trip.
    let m = scenario(&["mapper.duty_max=5e-324"])
        .unwrap_err()
        .to_string();
    assert!(m.starts_with("mapper.duty_max = 5e-324:"), "{m}");
}

/// Every real key's listed range at the defaults: its closed ends are accepted, its open
/// ends are not, and just inside either end is.
#[test]
fn listed_ranges_are_accepted() {
    for s in KEYS {
        let Kind::Real { .. } = s.kind else { continue };
        let text = accepted(s);
        let r = text.trim_start_matches("a number in ");
        let (lo_in, rest) = (r.starts_with('['), &r[1..]);
        let (lo, rest) = rest.split_once(", ").unwrap();
        let end = rest.find([']', ')']).unwrap();
        let (hi, hi_in) = (&rest[..end], &rest[end..].starts_with(']'));
        let (lo, hi): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
        let ok = |x: f64| {
            let mut sc = Scenario::defaults();
            sc.set_from_value(s.key, dsa_sim::config::keys::Value::Num(x))
                .is_ok()
                && sc.check_consistency().is_ok()
        };
        let eps = |x: f64| x.abs().max(1e-30) * 1e-6;
        if lo_in {
            assert!(ok(lo), "{}: {text}", s.key);
        } else if lo != 0.0 {
            assert!(!ok(lo), "{}: {text}", s.key);
        }
        if *hi_in {
            assert!(ok(hi), "{}: {text}", s.key);
        } else {
            assert!(!ok(hi), "{}: {text}", s.key);
        }
        // A point range (e.g. catch.t_off_s = 600 when the default catch.t_on_s = 600
        // disables the catch) has no inside to probe.
        if hi > lo {
            assert!(ok(lo + eps(lo).max(eps(hi) * 1e-3)), "{}: {text}", s.key);
            assert!(ok(hi - eps(hi)), "{}: {text}", s.key);
        }
        assert!(
            !ok(hi + eps(hi) * 10.0) || hi == f64::MAX,
            "{}: {text} (wider than listed?)",
            s.key
        );
    }
}
