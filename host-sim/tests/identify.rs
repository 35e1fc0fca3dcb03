//! `dsa-sim identify` on simulated logs: a 4 s chirp of the default robot with the lumped
//! wing (the model identify fits; with a gearbox Coulomb friction of 0.3 N·mm, so that
//! friction has something to recover) read back from its MCAP file, only the board's topics used (terminal readings, duty, supply; and the
//! period-mean current topic in the first case).
//!
//! Tolerances: I and k within 2 %, b, Γ, τ_c within 10 %, R within 1 % (the issue's).
//! Measured (averaged plant, default ADC noise 0.8 mV ≈ 1 LSB): with the current topic
//! I +0.007 %, k +0.03 %, b +0.9 %, Γ −0.07 %, τ_c −2.2 %, R +0.005 %, L −0.009 %; with R
//! given and no current I +0.17 %, k +0.18 %, b +1.5 %, Γ −0.01 %, τ_c −2.7 %, L −1.1 %.
//! Switching plant (`dsa-sim identify` by hand): current topic I +0.13 %, k +0.10 %,
//! b −0.5 %, R −0.04 %; R given I −0.03 %, k −0.06 %. The remaining error is not
//! differentiation bias (the filtered equation is exact, see `studies/identify.rs`) but
//! noise and quantisation of the back-EMF entering the regressors (errors in variables),
//! the interpolation between readings, and the averaged plant's linearisation of the period
//! current in ω. ADC noise ×4 (3.2 mV): with the current topic I −0.07 %, k −0.07 %,
//! b +2.8 %, Γ −0.65 %, τ_c −3.6 %; with R given and no current I +0.13 %, k +0.14 %,
//! L −1.4 % ± 9.1 % (docs/identify.md has the whole table).

use dsa_sim::config::params::{WingModel, KEY};
use dsa_sim::config::scenario::Scenario;
use dsa_sim::sim::{simulate_with, RunOptions};
use dsa_sim::studies::identify::{identify_file, IdentifyOptions};
use dsa_sim::write_mcap;

/// The default robot with the lumped wing (`wing.model = "lumped"`): the truth of the fit.
fn lumped() -> Scenario {
    let mut s = Scenario::defaults();
    s.edit(|p| p.wing.model = WingModel::Lumped).unwrap();
    s
}

fn log(
    dir: &std::path::Path,
    name: &str,
    edit: impl FnOnce(&mut dsa_sim::config::params::Params),
) -> std::path::PathBuf {
    log_of(lumped(), dir, name, edit)
}

/// An MCAP log in `dir/name` of `base` edited by `edit`.
fn log_of(
    mut s: Scenario,
    dir: &std::path::Path,
    name: &str,
    edit: impl FnOnce(&mut dsa_sim::config::params::Params),
) -> std::path::PathBuf {
    s.edit(edit).unwrap();
    let run = simulate_with(
        &s,
        &RunOptions {
            record: true,
            progress: None,
        },
    )
    .unwrap();
    let path = dir.join(name);
    write_mcap(&run, &path).unwrap();
    path
}

fn chirp(p: &mut dsa_sim::config::params::Params) {
    p.sim.mode = dsa_core::controller::Mode::Sync;
    p.sync.waveform = dsa_core::sync_drive::SyncWaveform::Chirp;
    p.sync.amplitude = 0.3;
    p.sim.duration_s = 4.0;
    p.sim.analysis_window_s = 4.0;
    p.motor.coulomb_n_mm = 0.3;
}

fn value(id: &dsa_sim::studies::identify::Identification, name: &str) -> f64 {
    id.report
        .parameters
        .iter()
        .find(|e| e.name == name)
        .unwrap_or_else(|| panic!("{name}"))
        .value
}

fn check(id: &dsa_sim::studies::identify::Identification) {
    let truth = lumped();
    let p = truth.params();
    let rel = |name: &str, want: f64, tol: f64| {
        let got = value(id, name);
        assert!(
            ((got - want) / want).abs() < tol,
            "{name}: {got} vs {want} (tolerance {tol})"
        );
    };
    rel(
        "inertia_total_g_mm2",
        p.wing.inertia_g_mm2 + p.motor.inertia_g_mm2,
        0.02,
    );
    rel(
        KEY.wing.stiffness_n_mm_per_rad,
        p.wing.stiffness_n_mm_per_rad,
        0.02,
    );
    rel(
        KEY.motor.viscous_n_mm_s_per_rad,
        p.motor.viscous_n_mm_s_per_rad,
        0.10,
    );
    rel(
        KEY.wing.drag_n_mm_s2_per_rad2,
        p.wing.drag_n_mm_s2_per_rad2,
        0.10,
    );
    rel(KEY.motor.coulomb_n_mm, 0.3, 0.10);
    rel(KEY.motor.resistance_ohm, p.motor.resistance_ohm, 0.01);
    assert!(
        id.report.condition_number < 1e3,
        "{}",
        id.report.condition_number
    );
}

#[test]
fn identify_recovers_the_simulated_robot_from_a_chirp() {
    let dir = tempfile::tempdir().unwrap();
    let path = log(dir.path(), "chirp.mcap", chirp);
    // With the current topic: R and L from the electrical equation.
    let id = identify_file(&path, &IdentifyOptions::default()).unwrap();
    assert_eq!(id.report.electrical, "current topic");
    check(&id);
    // A lumped log: no note about a blade-element wing.
    assert!(
        !id.report.notes.iter().any(|n| n.contains("blade_element")),
        "{:?}",
        id.report.notes
    );
    // The robot file simulates: its chirp response matches the log's robot.
    let robot = id.robot.expect("physical parameters");
    let back = Scenario::from_toml_str(&robot.to_toml()).unwrap();
    assert_eq!(back, robot);
    // Board only, R given.
    let o = IdentifyOptions {
        use_current: false,
        resistance_ohm: Some(9.0),
        ..IdentifyOptions::default()
    };
    let id = identify_file(&path, &o).unwrap();
    assert_eq!(id.report.electrical, "resistance given");
    check(&id);
    // L from the mechanical fit, with its interval (joint covariance with the mechanical
    // parameters): the true 200 µH lies within it (measured 197.9 ± 5.3 µH).
    let l = estimate(&id, KEY.motor.inductance_uh);
    let l_true = lumped().params().motor.inductance_uh;
    assert!(l.ci95 > 0.0 && (l.value - l_true).abs() <= l.ci95, "{l:?}");
    // Board only, no R: the groups, and no robot.
    let o = IdentifyOptions {
        use_current: false,
        ..IdentifyOptions::default()
    };
    let id = identify_file(&path, &o).unwrap();
    assert!(!id.report.physical && id.robot.is_none());
    let p = lumped();
    let (m, w) = (&p.params().motor, &p.params().wing);
    let ir =
        (w.inertia_g_mm2 + m.inertia_g_mm2) * 1e-9 * m.resistance_ohm / m.ke_v_s_per_rad.powi(2);
    let got = id.report.parameters[0].value;
    assert!(((got - ir) / ir).abs() < 0.02, "I·R/Ke²: {got} vs {ir}");
}

// A log of the default robot's blade-element wing (a 2 s chirp, as firmware/ci.sh's PIL
// run): identify fits its lumped model and says so; the robot file it writes is the
// lumped wing (`wing.model = "lumped"`, whose keys the identified I and Γ are), never the
// blade-element wing that would not read them. The frequency response of the fitted lumped
// robot is not checked here (the blade-element drag is not Γ|ω|ω exactly).
#[test]
fn identify_on_a_blade_element_log_writes_a_lumped_robot() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(
        Scenario::defaults().params().wing.model,
        WingModel::BladeElement
    );
    let path = log_of(Scenario::defaults(), dir.path(), "blade.mcap", |p| {
        chirp(p);
        p.sim.duration_s = 2.0;
        p.sim.analysis_window_s = 2.0;
        p.sync.chirp_duration_s = 2.0;
    });
    let id = identify_file(&path, &IdentifyOptions::default()).unwrap();
    let robot = id.robot.expect("physical parameters");
    assert_eq!(robot.params().wing.model, WingModel::Lumped);
    assert!(
        id.report
            .notes
            .iter()
            .any(|n| n.contains(KEY.wing.model) && n.contains("blade_element")),
        "{:?}",
        id.report.notes
    );
}

#[test]
fn identify_refuses_logs_that_do_not_excite() {
    let dir = tempfile::tempdir().unwrap();
    let sine = log(dir.path(), "sine.mcap", |p| {
        p.sim.mode = dsa_core::controller::Mode::Sync;
        p.sync.frequency_hz = 15.5;
        p.sync.amplitude = 0.3;
        p.sim.duration_s = 1.5;
    });
    let e = identify_file(&sine, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("one frequency only") && e.contains("sync.waveform=chirp"),
        "{e}"
    );
    let short = log(dir.path(), "short.mcap", |p| {
        chirp(p);
        p.sim.duration_s = 0.4;
        p.sim.analysis_window_s = 0.4;
    });
    let e = identify_file(&short, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("too short"), "{e}");
    let still = log(dir.path(), "still.mcap", |p| {
        p.sim.mode = dsa_core::controller::Mode::Off;
        p.sim.initial_phi_deg = 0.0;
        p.sim.duration_s = 1.2;
        p.sim.analysis_window_s = 1.0;
    });
    let e = identify_file(&still, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no motion"), "{e}");
    // The CLI writes nothing and exits 2; a truncated file is an error too.
    let out = dir.path().join("robot.toml");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_dsa-sim"))
        .args([
            "identify",
            sine.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(!out.exists() && !dir.path().join("robot.toml.partial").exists());
    let bytes = std::fs::read(&short).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let e = identify_file(&cut, &IdentifyOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("cut.mcap"), "{e}");
}

fn estimate(
    id: &dsa_sim::studies::identify::Identification,
    name: &str,
) -> dsa_sim::studies::identify::Estimate {
    id.report
        .parameters
        .iter()
        .find(|e| e.name == name)
        .cloned()
        .unwrap_or_else(|| panic!("{name}"))
}

// 95 % intervals of R and L (issue 12), current topic: the larger of the electrical fit's
// residual covariance (the joint (1/R, L/R) Jacobian, Newey–West inflated) and a
// delete-a-block jackknife over 10 blocks of the log. Chirp logs (the 2 s sweep of
// `chirp()`) with ADC noise ×4 (3.2 mV): on the 2 s log the true R (9 Ω) and L (200 µH)
// lie within value ± ci95; the 6 s log (the sweep three times) narrows both intervals by
// about √3 (asserted: by more than 1.4×). The intervals hold what varies — noise, and
// model error that varies along the log — not the identifier's constant model-error
// floor: R +0.005 % to +0.011 %, L −0.01 % to −0.04 % on the averaged plant (R −0.04 %,
// L −0.03 % switching), measured on 2, 4 and 6 s logs; on the 6 s log that floor exceeds
// the interval, so there the truth is asserted within ci95 plus the floor's bound (R 2e-4,
// L 1e-3 relative). Measured: 2 s R 9.00047 ± 0.00116 Ω, L 199.953 ± 0.120 µH; 6 s
// R 9.00100 ± 0.00062 Ω, L 199.917 ± 0.067 µH.
#[test]
fn r_and_l_intervals_hold_the_truth_and_shrink_with_a_longer_log() {
    let dir = tempfile::tempdir().unwrap();
    let truth = lumped();
    let (r_true, l_true) = (
        truth.params().motor.resistance_ohm,
        truth.params().motor.inductance_uh,
    );
    let mut widths = Vec::new();
    for (seconds, r_floor, l_floor) in [(2.0, 0.0, 0.0), (6.0, 2e-4, 1e-3)] {
        let path = log(dir.path(), &format!("chirp{seconds}.mcap"), |p| {
            chirp(p);
            p.sync.chirp_duration_s = 2.0;
            p.sim.duration_s = seconds;
            p.sim.analysis_window_s = seconds;
            p.adc.noise_mv = 3.2;
        });
        let id = identify_file(&path, &IdentifyOptions::default()).unwrap();
        let (r, l) = (
            estimate(&id, KEY.motor.resistance_ohm),
            estimate(&id, KEY.motor.inductance_uh),
        );
        assert!(r.ci95 > 0.0 && l.ci95 > 0.0 && !l.at_bound);
        assert!(
            (r.value - r_true).abs() <= r.ci95 + r_floor * r_true,
            "{seconds} s: R {r:?}"
        );
        assert!(
            (l.value - l_true).abs() <= l.ci95 + l_floor * l_true,
            "{seconds} s: L {l:?}"
        );
        widths.push((r.ci95, l.ci95));
    }
    assert!(widths[0].0 > 1.4 * widths[1].0, "R: {widths:?}");
    assert!(widths[0].1 > 1.4 * widths[1].1, "L: {widths:?}");
}
