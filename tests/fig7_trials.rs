//! Paper Fig. 7F–H: Monte Carlo flight trials (`dsa-sim trials`,
//! `dsa_sim::studies::trials`, `scenarios/fig7_trials_open_air.toml`, docs/freeflight.md
//! "Trials"): reproducible, paired between the drives, independent of the thread count,
//! with the Wilson interval of the paper's 9/12 and 2/12, and bad input refused by name.
//!
//! The flights are shortened (0.2 s held, 0.3 s of flight) to keep this under a few
//! seconds: these tests are about the bookkeeping of the trials, not their physics.

use dsa_core::controller::Mode;
use dsa_sim::config::params::KEY;
use dsa_sim::studies::trials::{
    draw, parse_mode, run_range, run_trials, wilson, TrialOptions, TrialsReport, Z95,
};
use dsa_sim::Scenario;

fn scenario() -> Scenario {
    let path = format!(
        "{}/../scenarios/fig7_trials_open_air.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut s = Scenario::from_toml_file(std::path::Path::new(&path)).expect("scenario");
    s.edit(|p| {
        p.flight.release_s = 0.2;
        p.flight.duration_s = 0.3;
        p.sim.analysis_window_s = 0.2;
        p.sim.seed = 7;
    })
    .expect("short flights");
    s
}

fn on(threads: usize, f: impl FnOnce() -> TrialsReport + Send) -> TrialsReport {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn trials(s: &Scenario, mode: Mode, n: u64) -> TrialsReport {
    run_trials(s, mode, n, &TrialOptions::default()).expect("trials")
}

// Same seed, same JSON, byte for byte; one thread or two, the same report (each trial's
// generator is seeded from (seed, index) alone and the results are put in index order).
#[test]
fn same_seed_same_report_whatever_the_thread_count() {
    let s = scenario();
    let one = on(1, || trials(&s, Mode::Async, 4));
    let two = on(2, || trials(&s, Mode::Async, 4));
    let again = on(2, || trials(&s, Mode::Async, 4));
    let json = |r: &TrialsReport| serde_json::to_string_pretty(r).unwrap();
    assert_eq!(json(&one), json(&two));
    assert_eq!(json(&two), json(&again));
    assert_eq!(one.trials.len(), 4);
    assert!(one
        .trials
        .iter()
        .enumerate()
        .all(|(i, t)| t.index == i as u64));
    // Counts add up: every trial is a success or one failure cause.
    let f = one.failures;
    assert_eq!(one.successes + f.tip_over + f.sinking + f.escape, one.n);
    // A different seed draws different releases.
    let mut other = s.clone();
    other.edit(|p| p.sim.seed = 8).unwrap();
    let b = trials(&other, Mode::Async, 1);
    assert_ne!(b.trials[0].release, one.trials[0].release);
}

// Paired: trial i of the dSA series and trial i of the synchronous series start from the
// same release and the same ADC noise seed; they are different flights (the drives differ).
// Trial i does not depend on how many trials are run, or on which range a worker runs
// (the Python executor path runs index ranges).
#[test]
fn releases_are_paired_between_the_drives_and_ranges_agree() {
    let s = scenario();
    let a = trials(&s, Mode::Async, 3);
    let y = trials(&s, Mode::Sync, 3);
    assert_eq!((a.mode, y.mode), ("async", "sync"));
    for (p, q) in a.trials.iter().zip(&y.trials) {
        assert_eq!(p.release, q.release);
        assert_eq!(p.noise_seed, q.noise_seed);
        assert_eq!(draw(&s, p.index).release, p.release);
    }
    assert!(
        a.trials
            .iter()
            .zip(&y.trials)
            .any(|(p, q)| p.lift_mn != q.lift_mn),
        "the two drives flew the same flights"
    );
    let tail = run_range(&s, Mode::Async, 1, 2, "n", &TrialOptions::default()).unwrap();
    assert_eq!(tail, a.trials[1..]);
}

// The paper's counts, 9/12 (dSA) and 2/12 (synchronous). Expected values computed here
// independently of `wilson`: the interval ends are the roots of the score test's
// quadratic (1 + z²/n) p² − (2p̂ + z²/n) p + p̂² = 0 (Wilson 1927); tabulated, 9/12 →
// [0.4677, 0.9111] and 2/12 → [0.0470, 0.4480]. The paper's two intervals just do not
// overlap (0.448 < 0.468): the contrast the issue asks the simulation to match.
#[test]
fn wilson_interval_of_the_papers_counts() {
    let roots = |k: f64, n: f64| {
        let (p, z2) = (k / n, Z95 * Z95);
        let (a, b, c) = (1.0 + z2 / n, -(2.0 * p + z2 / n), p * p);
        let d = (b * b - 4.0 * a * c).sqrt();
        ((-b - d) / (2.0 * a), (-b + d) / (2.0 * a))
    };
    for (k, n) in [(9u64, 12u64), (2, 12)] {
        let (lo, hi) = wilson(k, n, Z95);
        let (r1, r2) = roots(k as f64, n as f64);
        assert!(
            (lo - r1).abs() < 1e-12 && (hi - r2).abs() < 1e-12,
            "{k}/{n}"
        );
    }
    let (d_lo, d_hi) = wilson(9, 12, Z95);
    let (s_lo, s_hi) = wilson(2, 12, Z95);
    assert!((d_lo - 0.4677).abs() < 5e-5 && (d_hi - 0.9111).abs() < 5e-5);
    assert!((s_lo - 0.0470).abs() < 5e-5 && (s_hi - 0.4480).abs() < 5e-5);
    assert!(s_hi < d_lo);
    // The report carries the interval of its own counts.
    let r = trials(&scenario(), Mode::Sync, 2);
    let (lo, hi) = wilson(r.successes, r.n, Z95);
    assert_eq!(r.wilson95, [lo, hi]);
    assert_eq!(r.success_rate, r.successes as f64 / 2.0);
}

// Bad input is refused before any flight, naming the argument and the allowed range.
#[test]
fn bad_input_is_refused_by_name() {
    let s = scenario();
    let opts = TrialOptions::default();
    for n in [0, 10_001, u64::MAX] {
        let e = run_trials(&s, Mode::Async, n, &opts)
            .unwrap_err()
            .to_string();
        assert_eq!(e, format!("--n = {n}: must be an integer in [1, 10000]"));
    }
    let e = run_range(&s, Mode::Async, 9_999, 2, "n", &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("first + n must be at most 10000"), "{e}");
    for word in ["off", "Async", "dsa", ""] {
        let e = parse_mode("--mode", word).unwrap_err().to_string();
        assert_eq!(e, format!("--mode = {word}: must be one of async, sync"));
    }
    // The lumped wing cannot fly: named before the pool starts.
    let e = run_trials(&dsa_wing_tests::lumped(), Mode::Async, 2, &opts)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(KEY.wing.model), "{e}");
}
