//! Issue 11's single-wing measurement: one blade-element wing on a fixed body striking a
//! cage pole every stroke, rigid against compliant, dSA against the synchronous drive at
//! the dSA's free frequency (`dsa_sim::studies::pole_strike`, scenario
//! `scenarios/pole_strike.toml`; table in docs/freeflight.md).

use dsa_sim::config::params::{CageWing, ObstacleMode, WingModel, KEY};
use dsa_sim::studies::pole_strike::{
    fixed_wing_frame, pole_strike, strike_cage, strike_run, PolePlace, StrikeTable,
};
use dsa_sim::Scenario;

fn base() -> Scenario {
    Scenario::from_toml_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/pole_strike.toml"
    )))
    .expect("scenario")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-12)
}

// Rigid limit: a rigid wing against a pole at 45 mm, azimuth 20°, is Fig. 4's obstacle
// (plant/contact.rs through the scenario's obstacle event, an independent implementation)
// at the pole's contact angle with stiffness k_c g² and damping c_c g², g = 45 mm. The two
// torque laws are the same function up to rounding (plant/cage.rs unit test, 1e-12); the
// impacting loop amplifies rounding (moving the obstacle alone by 1e-14 of its angle
// changes its own run's frequency by 6e-5 and lift by 3e-4, measured), so the runs agree
// to that level: frequency 1e-4, half amplitude 1e-3, lift 2e-3 relative (measured
// 1.5e-5, 2.4e-5, 2.6e-4 for dSA; 2.8e-5, 6.2e-5, 3.8e-4 for sync).
#[test]
fn rigid_pole_is_the_figure4_obstacle() {
    let place = PolePlace {
        distance: 0.045,
        azimuth: 20f64.to_radians(),
        t_on: 0.5,
    };
    for mode in [
        dsa_core::controller::Mode::Async,
        dsa_core::controller::Mode::Sync,
    ] {
        let mut s = base();
        s.edit(|p| {
            p.cage.wing = CageWing::Rigid;
            p.sim.mode = mode;
        })
        .unwrap();
        let pole = strike_run(&s, Some(&place)).expect("pole run");
        let cage = strike_cage(&s, &place);
        let w = fixed_wing_frame(&s);
        let st = cage.wing_stops(
            &w,
            -1.0,
            &dsa_sim::plant::cage::PoleStops::empty(cage.law, cage.wing),
        );
        let st = st.stops()[0];
        let k = cage.law.stiffness * st.lever * st.lever;
        let c = cage.law.damping * st.lever * st.lever;
        let mut o = s.clone();
        o.edit(|p| {
            p.obstacle.mode = ObstacleMode::Rigid;
            p.obstacle.angle_deg = st.angle.to_degrees();
            p.obstacle.t_on_s = place.t_on;
            p.obstacle.stiffness_n_mm_per_rad = k * 1e3;
            p.obstacle.damping_n_mm_s_per_rad = c * 1e3;
        })
        .unwrap();
        let obst = strike_run(&o, None).expect("obstacle run");
        let (fp, fo) = (
            pole.summary.frequency_hz.expect("flaps"),
            obst.summary.frequency_hz.expect("flaps"),
        );
        assert!(rel(fp, fo) < 1e-4, "{mode:?}: {fp} vs {fo} Hz");
        assert!(
            rel(pole.summary.amplitude_deg, obst.summary.amplitude_deg) < 1e-3,
            "{mode:?}: {} vs {}°",
            pole.summary.amplitude_deg,
            obst.summary.amplitude_deg
        );
        assert!(
            rel(pole.lift_mn, obst.lift_mn) < 2e-3,
            "{mode:?}: {} vs {} mN",
            pole.lift_mn,
            obst.lift_mn
        );
        assert!(pole.contact_fraction > 0.0, "the wing strikes the pole");
    }
}

fn pt<'a>(
    t: &'a StrikeTable,
    d: f64,
    wing: &str,
    mode: &str,
) -> &'a dsa_sim::studies::pole_strike::StrikePoint {
    t.point(d, wing, mode).expect("point")
}

// The table of docs/freeflight.md (pole at azimuth 20°: every stroke strikes it before
// the stroke's end; the free half amplitude is ≈ 70°). Expected values are this model's
// measurements (docs/freeflight.md), asserted with margins that test the physics:
// - root contact (15 mm) blocks: compliance changes it little (the local contact
//   dominates the series compliance, plant/cage.rs), dSA keeps < 10 % of its lift
//   (measured 2 %), sync < 60 % (44 %);
// - mid-span (45 mm) and tip (70 mm): the bending spar keeps ≥ 1.3× the rigid wing's lift
//   for both drives (measured 1.4–2.8×) and the tip contact is softer than the mid-span
//   one (peak force ratio < 0.6, measured 0.44–0.52; the spar's stiffness ∝ 1/L³);
// - at 75 mm (2.5 mm overlap) the synchronous wing's tip slips past the pole twice per
//   stroke: slips/s = 2 f within 5 % (measured 45.0 vs 44.2); the rigid wing never slips;
// - with a pole in the stroke the dSA wing keeps a smaller share of its lift than the
//   synchronous wing at every position (its collision-triggered stroke suppression, Fig. 4:
//   the "sinking" failure of the independent model).
#[test]
fn compliance_and_position_decide_the_lift_kept() {
    let t = pole_strike(
        &base(),
        20f64.to_radians(),
        &[0.015, 0.045, 0.070, 0.075],
        0.5,
    )
    .expect("table");
    eprintln!("{:?}\n{}", t.free, t.to_markdown());
    let f0 = t.free[0].frequency_hz.expect("free dSA flaps");
    let kept = |d, w, m| pt(&t, d, w, m).lift_kept_pct;
    assert!(kept(15.0, "compliant", "async") < 10.0);
    assert!(kept(15.0, "compliant", "sync") < 60.0);
    assert!((kept(15.0, "compliant", "async") - kept(15.0, "rigid", "async")).abs() < 5.0);
    for d in [45.0, 70.0] {
        for m in ["async", "sync"] {
            let (c, r) = (pt(&t, d, "compliant", m), pt(&t, d, "rigid", m));
            assert!(
                c.lift_mn > 1.3 * r.lift_mn,
                "{d} mm {m}: {} vs {}",
                c.lift_mn,
                r.lift_mn
            );
            assert!(r.peak_force_mn > 3.0 * c.peak_force_mn, "{d} mm {m}");
        }
    }
    for m in ["async", "sync"] {
        let ratio =
            pt(&t, 70.0, "compliant", m).peak_force_mn / pt(&t, 45.0, "compliant", m).peak_force_mn;
        assert!(ratio < 0.6, "{m}: tip/mid peak force {ratio}");
    }
    let slips = pt(&t, 75.0, "compliant", "sync").slips_per_s;
    assert!(
        rel(slips, 2.0 * f0) < 0.05,
        "{slips} slips/s vs 2f = {}",
        2.0 * f0
    );
    for p in &t.points {
        if p.wing == "rigid" || p.distance_mm == 15.0 {
            assert_eq!(p.slips_per_s, 0.0, "{p:?}");
        }
        assert!(p.lift_kept_low_pct <= p.lift_kept_pct + 1e-9, "{p:?}");
        if p.mode == "async" {
            let sync = pt(&t, p.distance_mm, &p.wing, "sync");
            assert!(p.lift_kept_pct < sync.lift_kept_pct, "{p:?} vs {sync:?}");
        }
    }
}

// Bad input names the field and its allowed range; the default scenario has no cage
// (open air: every existing output unchanged).
#[test]
fn strike_errors_name_the_field() {
    assert!(Scenario::defaults().cage().is_none());
    let mut lumped = base();
    lumped.edit(|p| p.wing.model = WingModel::Lumped).unwrap();
    let e = strike_run(&lumped, None).unwrap_err().to_string();
    assert!(
        e.contains(KEY.wing.model) && e.contains("blade_element"),
        "{e}"
    );
    let bad = PolePlace {
        distance: -0.01,
        azimuth: 0.3,
        t_on: 0.5,
    };
    let e = strike_run(&base(), Some(&bad)).unwrap_err().to_string();
    assert!(
        e.contains("pole distance") && e.contains("(0, 1000]"),
        "{e}"
    );
    let late = PolePlace {
        t_on: 1.0,
        ..PolePlace {
            distance: 0.05,
            azimuth: 0.3,
            t_on: 0.0,
        }
    };
    let e = strike_run(&base(), Some(&late)).unwrap_err().to_string();
    assert!(e.contains("t_on") && e.contains("[0, 0.6"), "{e}");
    // A contact too stiff to integrate is refused before the run, naming the key.
    let mut stiff = base();
    stiff
        .edit(|p| p.cage.contact_damping_n_s_per_m = 1e5)
        .unwrap();
    let ok = PolePlace {
        distance: 0.05,
        azimuth: 0.3,
        t_on: 0.5,
    };
    let e = strike_run(&stiff, Some(&ok)).unwrap_err().to_string();
    assert!(
        e.contains(KEY.cage.contact_damping_n_s_per_m) && e.contains("RK4"),
        "{e}"
    );
    // The hexagon of cage.*: six poles on the circumradius 95/√3 mm.
    let mut hex = base();
    hex.edit(|p| p.cage.layout = dsa_sim::config::params::CageLayout::Hexagon)
        .unwrap();
    let cage = hex.cage().expect("a cage");
    assert_eq!(cage.poles.len(), 6);
    for p in &cage.poles {
        assert!((p[0].hypot(p[1]) - 0.095 / 3f64.sqrt()).abs() < 1e-12);
    }
    let e = hex
        .edit(|p| p.cage.contact_damping_n_s_per_m = 1e5)
        .unwrap_err()
        .to_string();
    assert!(e.contains(KEY.cage.contact_damping_n_s_per_m), "{e}");
    let mut s = base();
    let e = s
        .edit(|p| p.cage.spacing_mm = -1.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(KEY.cage.spacing_mm) && e.contains("(0, 10000]"),
        "{e}"
    );
}
