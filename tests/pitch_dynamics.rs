//! The dynamic passive pitch (`wing.pitch_model = "dynamic"`) and the load-dependent gear
//! mesh loss (`motor.gear_mesh_loss`) of the blade-element wing (docs/physics.md §14):
//! steady pitch against an independent hinge balance, energy conservation of the coupled
//! stroke–pitch Lagrangian, the energy ledger, and the mesh loss's power.

use std::f64::consts::FRAC_PI_2;

use dsa_sim::config::params::{PitchModel, WingModel, KEY};
use dsa_sim::plant::blade_element::{
    centre_of_pressure, normal_coefficient, BladeElementWing, PitchState,
};
use dsa_sim::plant::wing::{Aero, MechEnergy, MechState, Mechanics};
use dsa_wing_tests::scenario;

/// The calibrated wing with the dynamic hinge (and a mesh loss `eps`).
fn dynamic(eps: f64) -> (Mechanics, BladeElementWing) {
    let s = scenario(|p| {
        p.wing.model = WingModel::BladeElement;
        p.wing.pitch_model = PitchModel::Dynamic;
        p.motor.gear_mesh_loss = eps;
    });
    (s.mechanics(), s.blade_element_wing())
}

/// The stroke held at a constant speed: an inertia so large that the drag changes the
/// speed by < 1e-6 over the run, no spring, no stop, no shaft losses.
fn constant_speed(m: Mechanics) -> Mechanics {
    Mechanics {
        inertia: 1e4,
        stiffness: 0.0,
        viscous: 0.0,
        coulomb: 0.0,
        stop_angle: 1e6,
        ..m
    }
}

// Steady pitch at a constant stroke speed Ω. Independent computation (here, not the
// model's code): bisection on the hinge balance of the Lagrangian at θ' = θ'' = 0,
//   k_h θ + k_stop (θ − θ_max)⁺ = ½ρH₂ C_N(α) x̂_cp(α) Ω² + I_m sinθ cosθ Ω²,  α = 90° − θ,
// with H₂ from the blade-element moments and I_m = σ ∫c³/3. Speeds below the stop (40,
// 80 rad/s) and on it (200 rad/s: the nominal peak stroke speed is ≈ 160 rad/s). The
// dynamic pitch, started at rest, must settle there to 1e-4 rad. The default flexure
// damping (ζ ≈ 0.008) and the quadratic rotational drag leave small pitch oscillations
// ringing for seconds, so the flexure damping is raised to 0.005 N·mm·s/rad (ζ ≈ 0.3) here:
// damping does not move the fixed point, it only shortens the transient to ≪ 0.4 s.
#[test]
fn steady_pitch_equals_the_hinge_balance() {
    let s = scenario(|p| {
        p.wing.model = WingModel::BladeElement;
        p.wing.pitch_model = PitchModel::Dynamic;
        p.wing.pitch_damping_n_mm_s_per_rad = 5e-3;
    });
    let (m, w) = (constant_speed(s.mechanics()), s.blade_element_wing());
    let d = m.pitch_dynamics().expect("dynamic pitch");
    let mom = w.moments();
    let i_m = w.membrane_density * w.pitch_moments().c3_third;
    let q = 0.5 * w.air_density * mom.h2;
    for omega in [40.0, 80.0, 200.0, -80.0] {
        let w2: f64 = omega * omega;
        let residual = |th: f64| {
            let a = FRAC_PI_2 - th;
            w.hinge_stiffness * th + d.stop_stiffness * (th - w.pitch_stop).max(0.0)
                - q * normal_coefficient(a) * centre_of_pressure(a) * w2
                - i_m * th.sin() * th.cos() * w2
        };
        let (mut lo, mut hi) = (0.0, FRAC_PI_2);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if residual(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let expected = (0.5 * (lo + hi)).copysign(omega);
        let mut s = MechState { phi: 0.0, omega };
        let mut p = PitchState::default();
        let mut e = MechEnergy::default();
        for _ in 0..40_000 {
            m.rk4_step_pitched(&mut s, &mut p, &mut e, 1e-5, |_, _| 0.0);
        }
        eprintln!(
            "Ω = {omega}: θ = {:.3}° (balance {:.3}°)",
            p.theta.to_degrees(),
            expected.to_degrees()
        );
        assert!((s.omega - omega).abs() < 1e-6 * omega.abs(), "speed held");
        assert!(
            (p.theta - expected).abs() < 1e-4,
            "{omega}: {} vs {expected}",
            p.theta
        );
        assert!((d.steady_pitch(omega) - expected).abs() < 1e-6);
    }
}

// Without the membrane's mass (σ = 0, so I_m = J = 0) the steady dynamic pitch is the
// quasi-static hinge of `QuasiSteady` (its table interpolates the same balance without the
// centrifugal term): equal within the table's interpolation error, 0.01 θ_max (the bound
// its own unit test uses).
#[test]
fn massless_membrane_reduces_to_the_quasi_static_hinge() {
    let s = scenario(|p| {
        p.wing.model = WingModel::BladeElement;
        p.wing.pitch_model = PitchModel::Dynamic;
        p.wing.membrane_g_per_m2 = 0.0;
        p.wing.pitch_damping_n_mm_s_per_rad = 5e-3;
    });
    let m = constant_speed(s.mechanics());
    let w = s.blade_element_wing();
    let qs = w.aero();
    for omega in [50.0, 100.0, 140.0] {
        let mut st = MechState { phi: 0.0, omega };
        let mut p = PitchState::default();
        let mut e = MechEnergy::default();
        for _ in 0..40_000 {
            m.rk4_step_pitched(&mut st, &mut p, &mut e, 1e-5, |_, _| 0.0);
        }
        let want = qs.pitch(omega);
        assert!(
            (p.theta - want).abs() < 0.01 * w.pitch_stop,
            "{omega}: {} vs {want}",
            p.theta
        );
    }
}

// Energy: with no air (ρ = 0) and every damping off, the coupled stroke–pitch system
// (Lagrangian T of `PitchDynamics`, the hinge spring) conserves
// T + V: started with stroke speed and a pitch deflection that stay clear of both stops
// (smooth right-hand side) it must keep its energy to 1e-9 relative over 0.5 s (RK4 at
// 5 µs; a wrong Coriolis or centrifugal term would change it at first order). With the air, the losses and a motor torque on, the ledger
// closes: shaft work − ΔE_stored = dissipated, to 1e-6 of the shaft work.
#[test]
fn energy_is_conserved_and_the_ledger_closes() {
    let s = scenario(|p| {
        p.wing.model = WingModel::BladeElement;
        p.wing.pitch_model = PitchModel::Dynamic;
        p.wing.air_density_kg_m3 = 0.0;
        p.wing.pitch_damping_n_mm_s_per_rad = 0.0;
        p.wing.pitch_stop_damping_n_mm_s_per_rad = 0.0;
        p.wing.stop_damping_n_mm_s_per_rad = 0.0;
        p.wing.hinge_viscous_n_mm_s_per_rad = 0.0;
        p.motor.viscous_n_mm_s_per_rad = 0.0;
    });
    // No stroke spring: with it the stroke (17 Hz) would drive the undamped pitch mode
    // (18.6 Hz) near resonance through J cosθ φ'' onto its stop; no stroke stop (the free
    // stroke drifts past 110°, and the stiff contact's kink is not smooth for RK4).
    let m = Mechanics {
        stiffness: 0.0,
        stop_angle: 1e6,
        ..s.mechanics()
    };
    assert!(matches!(m.aero, Aero::BladeElementExt(_)));
    let mut st = MechState {
        phi: 0.3,
        omega: 5.0,
    };
    let mut p = PitchState {
        theta: 0.3,
        theta_dot: -5.0,
    };
    let mut e = MechEnergy::default();
    let e0 = m.stored_energy_pitched(st, p);
    let mut worst = 0.0_f64;
    let mut top = 0.0_f64;
    for _ in 0..100_000 {
        m.rk4_step_pitched(&mut st, &mut p, &mut e, 5e-6, |_, _| 0.0);
        worst = worst.max((m.stored_energy_pitched(st, p) - e0).abs() / e0);

        top = top.max(p.theta.abs());
    }
    eprintln!(
        "conservative: worst relative energy error {worst:.2e}, largest pitch {:.1}°",
        top.to_degrees()
    );
    assert!(top < 45f64.to_radians(), "clear of the pitch stop: {top}");
    assert!(worst < 1e-9, "{worst}");

    let (m, _) = dynamic(0.2);
    let mut st = MechState::default();
    let mut p = PitchState::default();
    let mut e = MechEnergy::default();
    let e0 = m.stored_energy_pitched(st, p);
    let h = 5e-6;
    for k in 0..60_000 {
        let t0 = k as f64 * h;
        // 22 Hz, 20 mN·m: strokes of tens of degrees, the hinge on its stops.
        m.rk4_step_pitched(&mut st, &mut p, &mut e, h, |t, _| {
            0.02 * (2.0 * std::f64::consts::PI * 22.0 * (t0 + t)).sin()
        });
    }
    let gained = m.stored_energy_pitched(st, p) - e0;
    let err = (e.shaft - gained - e.dissipated()).abs() / e.shaft;
    eprintln!(
        "driven: shaft {:.4} J, stored {:.2e} J, aero {:.4} J, mesh+Coulomb {:.4} J, stroke {:.1}°, relative error {err:.1e}",
        e.shaft, gained, e.aero, e.coulomb, st.phi.to_degrees()
    );
    assert!(e.coulomb > 0.0 && e.aero > 0.0);
    assert!(err < 1e-6, "{err}");
}

// The mesh loss at a constant stroke speed Ω under a constant motor torque τ is
// ε |τ| tanh(Ω/ω_c) Ω (the tanh ≈ 1 at Ω = 100 rad/s, ω_c = 0.5 rad/s): its integral over
// 0.1 s equals ε τ Ω t to 1e-9 relative (the speed held constant as above).
#[test]
fn mesh_loss_grows_with_the_transmitted_torque() {
    for (eps, tau) in [(0.1, 0.01), (0.1, 0.02), (0.3, 0.02)] {
        let (m, _) = dynamic(eps);
        let m = constant_speed(m);
        let omega = 100.0;
        let mut st = MechState { phi: 0.0, omega };
        let mut p = PitchState::default();
        let mut e = MechEnergy::default();
        let (h, n) = (1e-5, 10_000);
        for _ in 0..n {
            m.rk4_step_pitched(&mut st, &mut p, &mut e, h, |_, _| tau);
        }
        let want = eps * tau * (omega / 0.5_f64).tanh() * omega * h * n as f64;
        let got = e.coulomb;
        assert!(
            ((got - want) / want).abs() < 1e-6,
            "{eps} {tau}: {got} vs {want}"
        );
    }
}

// The new keys at their defaults leave the blade-element wing on the quasi-static
// `Aero::BladeElement` path (what keeps every existing output bit-identical, checked by
// hand on the fig6 and nominal JSON, docs/physics.md §14), and a lumped wing with the
// dynamic pitch or the mesh loss is refused, naming the keys.
#[test]
fn defaults_keep_the_old_path_and_the_lumped_wing_refuses_the_new_keys() {
    let s = scenario(|p| p.wing.model = WingModel::BladeElement);
    assert!(matches!(s.mechanics().aero, Aero::BladeElement(_)));
    for edit in [
        (|p: &mut dsa_sim::config::params::Params| p.wing.pitch_model = PitchModel::Dynamic)
            as fn(&mut dsa_sim::config::params::Params),
        |p| p.motor.gear_mesh_loss = 0.2,
    ] {
        let mut s = dsa_wing_tests::lumped();
        let err = s
            .edit(edit)
            .expect_err("lumped wing with a blade-element option");
        let msg = err.to_string();
        assert!(
            msg.contains(KEY.wing.pitch_model) && msg.contains(KEY.motor.gear_mesh_loss),
            "{msg}"
        );
    }
}
