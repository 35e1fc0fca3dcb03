//! Paper Fig. 7A–D and Fig. 1F: the free-flying robot in open air (`dsa-sim fly`,
//! `scenarios/fig7_open_air_{async,sync}.toml`, docs/freeflight.md).

use dsa_sim::config::params::KEY;
use dsa_sim::plant::blade_element::lift_coefficient;
use dsa_sim::plant::body::{pose, BodyState};
use dsa_sim::plant::wing::{FrameMotion, MechState};
use dsa_sim::sim::RunOptions;
use dsa_sim::studies::flight::{
    flight_aero, simulate_flight, tether_load, wing_load, wing_scenarios, Airframe, FlightOutcome,
    FlightRun, Release, WingPeriod,
};
use dsa_sim::Scenario;
use nalgebra::Vector3;

fn scenario(drive: &str, sets: &[(&str, &str)]) -> Scenario {
    let path = format!(
        "{}/../scenarios/fig7_open_air_{drive}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut s = Scenario::from_toml_file(std::path::Path::new(&path)).expect("scenario");
    for (k, v) in sets {
        s.set_from_text(k, v).expect("key");
    }
    s.check_consistency().expect("consistent");
    s
}

fn fly(s: &Scenario, record: bool) -> FlightRun {
    let r = simulate_flight(
        s,
        &Release::default(),
        &RunOptions {
            record,
            progress: None,
        },
    )
    .expect("flight");
    let sm = &r.summary;
    eprintln!(
        "{}: {:?} at {:?} s, top {:?} s, 1 s climb {:.0} mm, max tilt {:.1}°, lift {:.1} + {:.1} mN, strokes {:.1}° / {:.1}°",
        s.params().sim.name, sm.outcome, sm.failure_time_s, sm.top_time_s, sm.climb_mm_in_1s,
        sm.max_tilt_deg, sm.left_lift_mn, sm.right_lift_mn, sm.left.amplitude_deg, sm.right.amplitude_deg
    );
    r
}

/// Half the peak-to-peak stroke (°) of `phi` over the periods `[a, b)`.
fn amplitude_deg(phi: &[f64], a: usize, b: usize) -> f64 {
    let w = &phi[a..b];
    let (lo, hi) = w
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    0.5 * (hi - lo).to_degrees()
}

fn period_index(t_s: f64) -> usize {
    (t_s / 5e-4).round() as usize
}

// The 6-DoF integrator on the default airframe's mass and inertia (5.0 g from the parts
// list): a torque-free tumble at 0.5 ms steps for 4 s keeps the kinetic energy and the
// world angular momentum (exact invariants) to 1e-8 relative (RK4, O(h⁴); measured
// ≈ 1e-10 at these rates).
#[test]
fn free_body_conserves_energy_and_angular_momentum() {
    let af = Airframe::of(&scenario("async", &[])).expect("airframe");
    assert!(
        (af.body.mass - 5e-3).abs() < 0.05e-3,
        "mass {} (paper 5 g)",
        af.body.mass
    );
    let b = af.body;
    let mut s = BodyState::at_rest(pose(0.0, 0.0, 0.1, 0.2, -0.1, 0.5));
    s.omega = Vector3::new(2.0, -3.0, 8.0);
    s.velocity = Vector3::new(0.3, 0.0, 1.0);
    let (e0, l0) = (b.kinetic_energy(&s), b.angular_momentum(&s));
    for _ in 0..8000 {
        b.step(&mut s, &Vector3::zeros(), &Vector3::zeros(), 5e-4);
    }
    let (e1, l1) = (b.kinetic_energy(&s), b.angular_momentum(&s));
    assert!((e1 / e0 - 1.0).abs() < 1e-8, "energy {e0} → {e1}");
    assert!((l1 - l0).norm() / l0.norm() < 1e-8, "L {l0} → {l1}");
}

fn max_tilt_deg(r: &FlightRun, from_s: f64, to_s: f64) -> f64 {
    r.pose[period_index(from_s)..period_index(to_s)]
        .iter()
        .map(|p| {
            (p.rotation * Vector3::z())
                .z
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees()
        })
        .fold(0.0, f64::max)
}

// Open air, synchronous drive, untethered, released exactly upright on the axis: the robot
// takes off and reaches the 300 mm top (< 0.5 s; measured 0.29 s) climbing 4× the paper's
// ≈ 50 cm in 1 s (1.8× weight of lift and nothing but the wings' own inflow to limit the
// climb; measured 1.87 m, asserted in [1, 3] m), then pitches over (measured at 1.89 s):
// the wings' strokes answer a forward drift by shifting aft, which pitches the body further
// forward (the captive slopes' unstable pitch, `hover_modes`; docs/freeflight.md "The wing
// sees the body's translation"). The release and both wings are mirror-symmetric about the
// body's x–z plane and the sync drive's timing is the clock's, so the roll stays near zero
// (asserted < 1e-4 rad; measured 3.3e-6 rad, from the two wings' independent ADC noise, the
// only asymmetry) and the failure is pitch alone. The paper's open-air hover
// is reproduced on the tether (`tether_below_the_centre_of_mass_holds_both_drives_upright`).
#[test]
fn sync_takes_off_upright_then_pitches_over() {
    let r = fly(&scenario("sync", &[]), true);
    let sm = &r.summary;
    assert!(sm.top_time_s.unwrap() < 0.5, "{:?}", sm.top_time_s);
    assert!(
        (1000.0..3000.0).contains(&sm.climb_mm_in_1s),
        "{}",
        sm.climb_mm_in_1s
    );
    assert_eq!(sm.outcome, FlightOutcome::TipOver);
    assert!(sm.failure_time_s.unwrap() > 1.0, "{:?}", sm.failure_time_s);
    let roll = r
        .pose
        .iter()
        .map(|p| p.rotation.euler_angles().0.abs())
        .fold(0.0, f64::max);
    assert!(roll < 1e-4, "{roll}");
}

// Open air, dSA, untethered: the robot takes off and climbs to the top as fast as the
// synchronous one, upright for the first half second after the release (tilt < 45°, below
// the 60° tip-over; measured 32.5°), then tips over (measured 1.38 s after the
// release): the pitch of the synchronous robot, and the roll the body's flapping-frequency
// yaw drives (docs/freeflight.md "the hover's modes"). The test pins what holds and the
// failure as measured, so a change that fixes it shows up here.
#[test]
fn dsa_takes_off_upright_then_tips_over() {
    let r = fly(&scenario("async", &[]), true);
    let sm = &r.summary;
    assert!(sm.top_time_s.unwrap() < 0.5, "{:?}", sm.top_time_s);
    let tilt = max_tilt_deg(&r, r.release_s, r.release_s + 0.5);
    assert!(tilt < 45.0, "{tilt}");
    assert_eq!(sm.outcome, FlightOutcome::TipOver);
    assert!(sm.failure_time_s.unwrap() > 1.0);
}

// The pitfall of docs/freeflight.md: the string-coupled dSA pair on a fixed body leaves
// its symmetric state (trackway: 54.7° / 72.3° after 6 s); on the free body the wings'
// reaction yaws the body and the yaw feeds back into both stroke equations, which keeps
// the strokes together. Expected, over the last second of the run (3.5–4.5 s): free body,
// strokes within 5° of each other (ours 69.7° / 69.1° since the wing's aerodynamics sees
// the body's velocity at the shaft as well; 68.2° / 72.9° with the yaw rate alone, 68.4° /
// 71.2° before: the bound is the original one, not moved);
// body held by a hand the whole flight (catch, body only), more than 8° apart (ours
// 54.8° / 72.4°).
#[test]
fn free_yaw_keeps_the_dsa_strokes_together() {
    let free = fly(&scenario("async", &[]), true);
    let held = fly(
        &scenario(
            "async",
            &[
                (KEY.catch.t_on_s, "0.5"),
                (KEY.catch.t_off_s, "600"),
                (KEY.flight.catch_holds, "body"),
            ],
        ),
        true,
    );
    let (a, b) = (period_index(3.5), period_index(4.5));
    let diff = |r: &FlightRun| {
        amplitude_deg(&r.left.trace.phi, a, b) - amplitude_deg(&r.right.trace.phi, a, b)
    };
    let (df, dh) = (diff(&free), diff(&held));
    let amp = |r: &FlightRun| {
        (
            amplitude_deg(&r.left.trace.phi, a, b),
            amplitude_deg(&r.right.trace.phi, a, b),
        )
    };
    eprintln!(
        "stroke difference: free {df:.1}° {:.1?}, held {dh:.1}° {:.1?}",
        amp(&free),
        amp(&held)
    );
    assert!(df.abs() < 5.0, "{df}");
    assert!(dh.abs() > 8.0, "{dh}");
}

// Paper Fig. 1F, issue 11 item 5: a hand catches the flying robot (1.0–2.0 s), holding
// the body and both wings: the dSA drive, seeing no stroke velocity, stops (|φ'| below
// 1 rad/s over the last 0.3 s of the hold); the hand lets go of the wings at 2.0 s and
// they restart on their own (strokes above 50° over 2.3–2.5 s); it lets go of the body at
// 2.5 s (upright, where it caught it), the lift exceeds the weight and the robot climbs
// (> 100 mm in 0.5 s). Holding the body alone does not stop a dSA wing: strokes above 50°
// over the hold.
#[test]
fn caught_robot_stops_and_flies_again_when_released() {
    let sets = [
        (KEY.catch.t_on_s, "1.0"),
        (KEY.catch.t_off_s, "2.0"),
        (KEY.flight.duration_s, "3.0"),
    ];
    let r = fly(&scenario("async", &sets), true);
    let stop = period_index(1.7)..period_index(2.0);
    for run in [&r.left, &r.right] {
        let w = run.trace.phi_dot[stop.clone()]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(w < 1.0, "held wing still moving at {w} rad/s");
        let amp = amplitude_deg(&run.trace.phi, period_index(2.3), period_index(2.5));
        assert!(amp > 50.0, "after the release: {amp}°");
    }
    let z = |t: f64| r.pose[period_index(t) - 1].translation.vector.z;
    assert!(z(3.0) - z(2.5) > 0.1, "{} → {}", z(2.5), z(3.0));
    let (a, b) = (period_index(2.5), period_index(3.0));
    let lift = r.lift_n[a..b].iter().map(|l| l[0] + l[1]).sum::<f64>() / (b - a) as f64;
    assert!(lift > r.summary.weight_mn * 1e-3, "{lift} N");

    let mut body_only = sets.to_vec();
    body_only.push((KEY.flight.catch_holds, "body"));
    let b = fly(&scenario("async", &body_only), true);
    for run in [&b.left, &b.right] {
        let amp = amplitude_deg(&run.trace.phi, period_index(1.5), period_index(2.0));
        assert!(amp > 50.0, "body held, wing at {amp}°");
    }
}

// Halving the body step (2 substeps per PWM period) and the wings' RK4 step (250 µs)
// leaves the outcome and the 1 s climb unchanged (within 1 %; measured 0.05 %) for both
// drives; the same scenario and release give the same summary, byte for byte.
#[test]
fn dt_halving_and_determinism() {
    for drive in ["sync", "async"] {
        let base = fly(&scenario(drive, &[]), false).summary;
        let fine = fly(
            &scenario(
                drive,
                &[
                    (KEY.flight.body_substeps, "2"),
                    (KEY.sim.averaged_step_us, "250"),
                ],
            ),
            false,
        )
        .summary;
        assert_eq!(base.outcome, fine.outcome, "{drive}");
        assert!(
            (fine.climb_mm_in_1s / base.climb_mm_in_1s - 1.0).abs() < 0.01,
            "{drive}: {} vs {}",
            base.climb_mm_in_1s,
            fine.climb_mm_in_1s
        );
        let again = fly(&scenario(drive, &[]), false).summary;
        assert_eq!(
            serde_json::to_string(&base).unwrap(),
            serde_json::to_string(&again).unwrap()
        );
    }
}

// The flight loop's wing loads take the quasi-static pitch of the blade-element wing
// (docs/freeflight.md, "What acts on the body"), so a dynamic pitch hinge
// (`wing.pitch_model = dynamic`, physics.md §14) is refused before any flight, naming
// the key; the gear mesh loss alone is accepted (its wing keeps the quasi-static pitch).
#[test]
fn flight_refuses_the_dynamic_pitch_by_name() {
    let opts = RunOptions {
        record: false,
        progress: None,
    };
    let s = scenario("sync", &[(KEY.wing.pitch_model, "dynamic")]);
    let e = simulate_flight(&s, &Release::default(), &opts).unwrap_err();
    assert!(e.to_string().contains(KEY.wing.pitch_model), "{e}");
    let s = scenario(
        "sync",
        &[
            (KEY.motor.gear_mesh_loss, "0.1"),
            (KEY.flight.duration_s, "0.2"),
        ],
    );
    assert!(simulate_flight(&s, &Release::default(), &opts).is_ok());
}

// The flight tether's load (docs/freeflight.md "Open-air attitude"), against the statics
// of a vertical hanging wire: attach point 100 mm below the centre of mass, body's centre
// of mass 1 m above the floor, pull 2.5 mN per metre of height. Upright: the force is
// −pull · 0.9 m ẑ and there is no torque. Rolled by 10° about body x: the attach point
// is at 1 − 0.1 cos 10° m, the force still vertical, and the torque about the centre of
// mass is |F| · 0.1 m · sin 10° about −x (turning the body back upright), exactly.
#[test]
fn tether_pulls_down_and_rights_a_tilted_body() {
    let arm = Vector3::new(0.0, 0.0, -0.1);
    let pull = 2.5e-3;
    let (f, t) = tether_load(&pose(0.0, 0.0, 1.0, 0.0, 0.0, 0.3), &arm, pull);
    assert!(
        (f - Vector3::new(0.0, 0.0, -pull * 0.9)).norm() < 1e-15,
        "{f}"
    );
    assert!(t.norm() < 1e-18, "{t}");
    let roll = 10f64.to_radians();
    let (f, t) = tether_load(&pose(0.0, 0.0, 1.0, roll, 0.0, 0.0), &arm, pull);
    let fz = pull * (1.0 - 0.1 * roll.cos());
    assert!((f.z + fz).abs() < 1e-15 && f.x == 0.0 && f.y == 0.0, "{f}");
    let expected = Vector3::new(-fz * 0.1 * roll.sin(), 0.0, 0.0);
    assert!((t - expected).norm() < 1e-15, "{t} vs {expected}");
    // On the floor (attach point below it) the tether carries nothing.
    let (f, _) = tether_load(&pose(0.0, 0.0, 0.05, 0.0, 0.0, 0.0), &arm, pull);
    assert_eq!(f, Vector3::zeros());
}

// The tethered open-air flight (docs/freeflight.md "Open-air attitude: what stabilises
// it"): a 0.25 g/m tether (the paper's 4 × 39 AWG wires) with a 0.1 mN/mm pull hanging
// from the spine's lower end, 100 mm below the chassis centre. Measured with the CLI
// (default release): both drives succeed, tilt 6.0° (sync) / 17.8° (dSA), 1 s climb
// 578 / 581 mm — the paper's ≈ 50 cm; untethered both climb ≈ 2 m and dSA tips over.
// Asserted: success; tilt < 25°; climb in [400, 800] mm. The control: the same tether
// attached at the chassis centre (no moment arm; the climb as slow) — dSA tips over, so
// the stabilising element is the tether's moment below the centre of mass, not the
// smaller thrust-to-weight.
#[test]
fn tether_below_the_centre_of_mass_holds_both_drives_upright() {
    let tether = [
        (KEY.flight.tether_g_per_m, "0.25"),
        (KEY.flight.tether_stiffness_mn_per_mm, "0.1"),
    ];
    for drive in ["sync", "async"] {
        let r = fly(&scenario(drive, &tether), false);
        let sm = &r.summary;
        assert_eq!(sm.outcome, FlightOutcome::Success, "{drive}");
        assert!(sm.max_tilt_deg < 25.0, "{drive}: {}", sm.max_tilt_deg);
        assert!(
            (400.0..800.0).contains(&sm.climb_mm_in_1s),
            "{drive}: {}",
            sm.climb_mm_in_1s
        );
    }
    let mut at_com = tether.to_vec();
    at_com.push((KEY.flight.tether_attach_mm, "0"));
    let r = fly(&scenario("async", &at_com), false);
    assert_eq!(r.summary.outcome, FlightOutcome::TipOver);
    assert!(
        r.summary.climb_mm_in_1s < 800.0,
        "{}",
        r.summary.climb_mm_in_1s
    );
}

// Issue 11: the wing's own lift and drag are taken at the air-relative stroke rate the wing
// loop held over the period (`WingPeriod::frame`: the body's yaw rate and its velocity at the
// shaft along the blade's motion), so the body load must not add that motion again. With the
// hinges moved onto the yaw axis, a body translating in the stroke plane and yawing moves the
// centre of pressure only in the stroke plane (no climb, so no tilt of the relative wind):
// the body load then keeps the wing's own lift (the vertical force equals it, 1e-12
// relative: rounding of the cancelling ω_eff² − ω_w²), and its moment about the stroke axis
// is the wing's own drag torque at the period ends' air rates plus the rotor reaction
// −c Δφ'/T. The same period recorded without the body's motion (the wing saw φ' only) gets
// the motion once through the body load: the closed-form lift correction
// ½ρS₂C_L(α)(ω_eff² − ω²), α at the period's mean ω, with ω_eff = ω + Ω_z + v·ê/r_cp
// computed here from the geometry (ê = the stroke axis × the span at the period's mean φ).
#[test]
fn wing_load_counts_the_body_motion_once() {
    let s = scenario("sync", &[]);
    let mut af = Airframe::of(&s).expect("airframe");
    af.hinge = [Vector3::zeros(); 2];
    let (ls, _) = wing_scenarios(&s).expect("wings");
    let qs = flight_aero(&ls).expect("blade element");
    let period = s.period_s();
    let (a0, a1) = (
        MechState {
            phi: 0.2,
            omega: 150.0,
        },
        MechState {
            phi: 0.28,
            omega: 152.0,
        },
    );
    let v = Vector3::new(0.4, -0.7, 0.0);
    let yaw = 4.0;
    let body_yaw = Vector3::new(0.0, 0.0, yaw);
    let r_cp = af.pressure_centre.radius;
    for i in 0..2 {
        let wp = WingPeriod {
            lift: 0.05,
            frame: af.frame_motion(i, &v, &body_yaw),
            start: a0,
            end: a1,
        };
        let (_, t, fz) = wing_load(&af, i, &qs, &wp, &v, &body_yaw, period);
        assert!(
            (fz / wp.lift - 1.0).abs() < 1e-12,
            "wing {i}: {fz} vs {}",
            wp.lift
        );
        let air = |m: MechState| wp.frame.air_rate(m.phi, m.omega);
        let drag = 0.5 * (qs.drag_torque(air(a0)) + qs.drag_torque(air(a1)));
        let reaction = -af.rotor_coupling * (a1.omega - a0.omega) / period;
        let tz = -drag + reaction;
        assert!((t.z / tz - 1.0).abs() < 1e-9, "wing {i}: {} vs {tz}", t.z);
        let seen_none = WingPeriod {
            frame: FrameMotion::default(),
            ..wp
        };
        let (_, _, fz0) = wing_load(&af, i, &qs, &seen_none, &v, &body_yaw, period);
        let w = 0.5 * (a0.omega + a1.omega);
        let phi = 0.5 * (a0.phi + a1.phi);
        let rs = af.stroke_frame(i);
        let span = rs * Vector3::new(phi.cos(), phi.sin(), 0.0);
        let e = (rs * Vector3::z()).cross(&span);
        let w_eff = w + yaw + v.dot(&e) / r_cp;
        let once = wp.lift
            + qs.half_rho_s2 * lift_coefficient(qs.angle_of_attack(w)) * (w_eff * w_eff - w * w);
        assert!(
            (fz0 / once - 1.0).abs() < 1e-12,
            "wing {i}: {fz0} vs {once}"
        );
    }
}

// Untethered open air with the stroke plane 25 mm above the chassis centre instead of 15
// (`scenarios/fig7_trials_open_air_stroke_plane_25.toml`; docs/freeflight.md "The stroke
// plane: an untethered dSA hover"): from the default release spread (tilt s.d. 2°, yaw
// over the 60° sector, 10 mm offsets; seed 1) the dSA robot holds its attitude for the
// 4 s in every one of 10 paired trials (measured 10/10; 50/50 for seeds 1, 2 and 3), the
// synchronous robot mostly tips over (measured 1/10; 1–4 of 50). Asserted: the two Wilson
// 95 % intervals do not overlap, the paper's criterion for its 9/12 against 2/12.
#[test]
fn higher_stroke_plane_gives_an_untethered_dsa_hover_that_sync_lacks() {
    use dsa_core::controller::Mode;
    use dsa_sim::studies::trials::{run_trials, TrialOptions};
    let path = format!(
        "{}/../scenarios/fig7_trials_open_air_stroke_plane_25.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let s = Scenario::from_toml_file(std::path::Path::new(&path)).expect("scenario");
    let o = TrialOptions::default();
    let dsa = run_trials(&s, Mode::Async, 10, &o).expect("dSA trials");
    let sync = run_trials(&s, Mode::Sync, 10, &o).expect("sync trials");
    eprintln!(
        "stroke plane 25 mm: dSA {}/10 {:?}, sync {}/10 {:?}",
        dsa.successes, dsa.wilson95, sync.successes, sync.wilson95
    );
    assert!(
        dsa.wilson95[0] > sync.wilson95[1],
        "dSA {:?} vs sync {:?}",
        dsa.wilson95,
        sync.wilson95
    );
}
