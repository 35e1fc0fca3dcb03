//! Paper Fig. 7F–H: Monte Carlo flight trials in the cage, dSA against the synchronous
//! drive, paired release for release.
//!
//! The paper flew 12 trials per drive, released by hand at the bottom of the hexagonal
//! cage: 9/12 dSA flights and 2/12 synchronous ones reached the top and stayed airborne for
//! 4 s. Here trial `i` of a seed is one [`simulate_flight`] from a release drawn at random
//! over the cage's symmetry (`trials.*` keys):
//!
//! - yaw uniform over `[0, trials.yaw_sector_deg)` (60°: the hexagon repeats every 60°);
//! - the centre of mass uniform over a disk of radius `trials.offset_radius_mm` about the
//!   cage axis (`r = R √u₁`, `θ = 2π u₂`: uniform in area);
//! - roll and pitch each normal, standard deviation `trials.tilt_sd_deg` (Box–Muller);
//! - the ADC noise seed of the trial's wings (`sim.seed` of the flight).
//!
//! The draws come from one xoshiro256++ generator per trial
//! ([`crate::plant::adc::NoiseRng`]) seeded by [`trial_seed`]`(sim.seed, i)`, in the
//! order above: trial `i`'s release depends on the base seed and `i` only, never on the
//! drive (`sim.mode`), the number of trials, the thread count or the order the threads
//! run in. Two calls with the same seed, one per drive, are thus paired trial by trial.
//! The trials run in parallel (rayon) and are returned in index order.
//!
//! The success rate comes with a Wilson score interval ([`wilson`]). Scenario file:
//! `scenarios/fig7_trials_cage.toml` (the cage), `scenarios/fig7_trials_open_air.toml`;
//! CLI `dsa-sim trials`; tests `tests/fig7_trials.rs`, `host-sim/tests/cli_trials.rs`;
//! Python `dsa_wing.trials` and `dsa_wing.figures.fig7`; docs/freeflight.md "Trials".

use std::sync::atomic::{AtomicUsize, Ordering};

use dsa_core::controller::Mode;
use rand::RngCore;
use rayon::prelude::*;
use serde::Serialize;

use crate::config::keys::Choice;
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::io::limits::{check_trials, MAX_TRIALS};
use crate::plant::adc::NoiseRng;
use crate::sim::RunOptions;
use crate::studies::flight::{simulate_flight, FlightOutcome, FlightRun, Release};

/// The standard normal quantile of a two-sided 95 % interval, `Φ⁻¹(0.975)`.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `k` successes in `n` trials at the normal quantile `z`.
///
/// With `p̂ = k/n`, the interval is the set of `p` whose score test accepts `p̂`,
/// `|p̂ − p| ≤ z √(p(1−p)/n)`; its ends are
///
/// ```text
///            p̂ + z²/2n  ±  z √( p̂(1−p̂)/n + z²/4n² )
///   p± =  ───────────────────────────────────────────
///                        1 + z²/n
/// ```
///
/// (Wilson 1927; Brown, Cai & DasGupta 2001). Unlike the normal (Wald) interval it stays
/// inside `[0, 1]` and is not empty at `k = 0` or `k = n`, where the paper's 2/12 and a
/// small simulated series live. `n = 0` gives `(0, 1)`: no information. At `k = 0` the
/// lower end is exactly 0 and at `k = n` the upper end exactly 1 (there the two terms of
/// the numerator are equal); elsewhere the ends are clamped to `[0, 1]` against rounding.
///
/// ```
/// use dsa_sim::studies::trials::{wilson, Z95};
/// // The paper's dSA result, 9 of 12 flights: 75 %, 95 % interval 46.8–91.1 %.
/// let (lo, hi) = wilson(9, 12, Z95);
/// assert!((lo - 0.4677).abs() < 1e-4 && (hi - 0.9111).abs() < 1e-4);
/// ```
#[must_use]
pub fn wilson(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = k.min(n) as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    // At k = 0 (k = n) the lower (upper) end is exactly 0 (1): centre = half there.
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k >= n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// The seed of trial `index`'s generator from the base seed `seed` (`sim.seed`): the
/// SplitMix64 finaliser of `seed + (index + 1)·γ` (γ = 2⁶⁴/φ, Steele, Lea & Flood 2014),
/// which spreads neighbouring indices and seeds over the whole `u64` range.
#[must_use]
pub fn trial_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed.wrapping_add(index.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A uniform draw in `[0, 1)` from the top 53 bits.
fn unit(rng: &mut NoiseRng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// What trial `index` starts from: its release and its wings' noise seed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TrialDraw {
    /// The trial's index (0-based).
    pub index: u64,
    /// `sim.seed` of the trial's flight (the ADC noise of both wings).
    pub noise_seed: u64,
    /// The release (SI).
    pub release: Release,
}

/// Trial `index`'s draw for the scenario's `sim.seed` and `trials.*` spreads (see the
/// module doc for the distributions and their order). The drive mode plays no part.
#[must_use]
pub fn draw(s: &Scenario, index: u64) -> TrialDraw {
    let t = s.trials();
    let mut rng = NoiseRng::seed_from_u64(trial_seed(s.params().sim.seed, index));
    // The noise seed within the keys' integer range (2⁵³ − 1, exact in a JSON number).
    let noise_seed = rng.next_u64() >> 11;
    let yaw = t.yaw_sector * unit(&mut rng);
    let r = t.offset_radius * unit(&mut rng).sqrt();
    let theta = std::f64::consts::TAU * unit(&mut rng);
    // Box–Muller: two independent standard normals from two uniforms (1 − u ∈ (0, 1]).
    let (u1, u2) = (1.0 - unit(&mut rng), unit(&mut rng));
    let rho = (-2.0 * u1.ln()).sqrt();
    let (n1, n2) = (
        rho * (std::f64::consts::TAU * u2).cos(),
        rho * (std::f64::consts::TAU * u2).sin(),
    );
    TrialDraw {
        index,
        noise_seed,
        release: Release {
            x_m: r * theta.cos(),
            y_m: r * theta.sin(),
            yaw_rad: yaw,
            roll_rad: t.tilt_sd * n1,
            pitch_rad: t.tilt_sd * n2,
        },
    }
}

/// A drive mode for the trials: `async` (dSA) or `sync`; anything else is refused naming
/// `name` (the CLI's `--mode`, Python's `mode`).
pub fn parse_mode(name: &str, word: &str) -> Result<Mode, SimError> {
    match Mode::from_word(word) {
        Some(m @ (Mode::Async | Mode::Sync)) => Ok(m),
        _ => Err(SimError::invalid(name, word, "must be one of async, sync")),
    }
}

/// The flight scenario of trial `d` under drive `mode`: the base with `sim.mode = mode`
/// and `sim.seed = d.noise_seed`, checked.
pub fn trial_scenario(s: &Scenario, mode: Mode, d: &TrialDraw) -> Result<Scenario, SimError> {
    let mut t = s.clone();
    t.edit(|p| {
        p.sim.mode = mode;
        p.sim.seed = d.noise_seed;
    })?;
    Ok(t)
}

/// Trial `index` of a scenario under `mode`, flown (recorded if `record`): what
/// `dsa-sim trials` computes for that index, for a closer look at one flight.
pub fn fly_trial(
    s: &Scenario,
    mode: Mode,
    index: u64,
    record: bool,
) -> Result<(TrialDraw, FlightRun), SimError> {
    let d = draw(s, index);
    let sc = trial_scenario(s, mode, &d)?;
    let run = simulate_flight(
        &sc,
        &d.release,
        &RunOptions {
            record,
            progress: None,
        },
    )?;
    Ok((d, run))
}

/// One trial's result: its draw and what its flight did (mm, °, s after the release).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialResult {
    /// The trial's index.
    pub index: u64,
    /// `sim.seed` of its flight.
    pub noise_seed: u64,
    /// Release conditions (SI).
    pub release: Release,
    /// How the flight ended.
    pub outcome: FlightOutcome,
    /// When a failure happened (`null` for a success).
    pub failure_time_s: Option<f64>,
    /// When the top was first reached (`null`: never).
    pub top_time_s: Option<f64>,
    /// Highest rise of the centre of mass above the release height.
    pub max_height_mm: f64,
    /// Rise at the end.
    pub final_height_mm: f64,
    /// Largest tilt from the vertical.
    pub max_tilt_deg: f64,
    /// Largest distance from the cage axis.
    pub max_radius_mm: f64,
    /// Mean yaw rate about world z.
    pub mean_yaw_rate_deg_per_s: f64,
    /// Both wings' mean force along the stroke axis (mN).
    pub lift_mn: f64,
}

impl TrialResult {
    /// The result of trial `d`'s flight `run`.
    #[must_use]
    pub fn of(d: &TrialDraw, run: &FlightRun) -> TrialResult {
        let sm = &run.summary;
        TrialResult {
            index: d.index,
            noise_seed: d.noise_seed,
            release: d.release,
            outcome: sm.outcome,
            failure_time_s: sm.failure_time_s,
            top_time_s: sm.top_time_s,
            max_height_mm: sm.max_height_mm,
            final_height_mm: sm.final_height_mm,
            max_tilt_deg: sm.max_tilt_deg,
            max_radius_mm: sm.max_radius_mm,
            mean_yaw_rate_deg_per_s: sm.mean_yaw_rate_deg_per_s,
            lift_mn: sm.lift_mn,
        }
    }
}

/// The failures of a series, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Failures {
    /// Tilted beyond `flight.tip_over_deg`.
    pub tip_over: u64,
    /// Below the release height after `flight.sinking_after_s`, or never at the top.
    pub sinking: u64,
    /// Beyond `flight.escape_radius_mm` from the cage axis.
    pub escape: u64,
}

/// The release spreads a series was drawn with (key units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spreads {
    /// `trials.yaw_sector_deg`.
    pub yaw_sector_deg: f64,
    /// `trials.offset_radius_mm`.
    pub offset_radius_mm: f64,
    /// `trials.tilt_sd_deg`.
    pub tilt_sd_deg: f64,
}

/// A series of trials of one drive: what `dsa-sim trials --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialsReport {
    /// `sim.name` of the scenario.
    pub scenario: String,
    /// The drive: `"async"` (dSA) or `"sync"`.
    pub mode: &'static str,
    /// The base seed (`sim.seed`) the releases are drawn from.
    pub seed: u64,
    /// Number of trials.
    pub n: u64,
    /// Successes: top reached and airborne, upright and inside to the end.
    pub successes: u64,
    /// `successes / n`.
    pub success_rate: f64,
    /// Wilson 95 % score interval of the success rate `[low, high]`.
    pub wilson95: [f64; 2],
    /// Failures by cause.
    pub failures: Failures,
    /// The spreads of the releases.
    pub release_spread: Spreads,
    /// Every trial, in index order.
    pub trials: Vec<TrialResult>,
}

impl TrialsReport {
    /// The report of `trials` (any order; sorted by index here) flown under `mode` from
    /// scenario `s`.
    #[must_use]
    pub fn of(s: &Scenario, mode: Mode, mut trials: Vec<TrialResult>) -> TrialsReport {
        trials.sort_by_key(|t| t.index);
        let n = trials.len() as u64;
        let mut failures = Failures::default();
        let mut successes = 0;
        for t in &trials {
            match t.outcome {
                FlightOutcome::Success => successes += 1,
                FlightOutcome::TipOver => failures.tip_over += 1,
                FlightOutcome::Sinking => failures.sinking += 1,
                FlightOutcome::Escape => failures.escape += 1,
            }
        }
        let (lo, hi) = wilson(successes, n, Z95);
        let p = s.params();
        TrialsReport {
            scenario: p.sim.name.clone(),
            mode: mode.word(),
            seed: p.sim.seed,
            n,
            successes,
            success_rate: if n > 0 {
                successes as f64 / n as f64
            } else {
                0.0
            },
            wilson95: [lo, hi],
            failures,
            release_spread: Spreads {
                yaw_sector_deg: p.trials.yaw_sector_deg,
                offset_radius_mm: p.trials.offset_radius_mm,
                tilt_sd_deg: p.trials.tilt_sd_deg,
            },
            trials,
        }
    }
}

/// A flight's consumer: called once per trial with its draw and its flight, from the
/// worker thread that flew it (e.g. to write its MCAP); an error stops the series.
pub type OnFlight<'a> = &'a (dyn Fn(&TrialDraw, &FlightRun) -> Result<(), SimError> + Sync);

/// How [`run_trials`] runs.
#[derive(Clone, Copy, Default)]
pub struct TrialOptions<'a> {
    /// Record each flight's series (for `on_flight`; costs memory while it runs).
    pub record: bool,
    /// Called after each flight (see [`OnFlight`]).
    pub on_flight: Option<OnFlight<'a>>,
    /// Called after each flight with the number done so far.
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
}

/// Flies trials `first .. first + count` of scenario `s` under `mode`, in parallel on the
/// current rayon pool, and returns their results in index order. `first + count` must not
/// exceed [`MAX_TRIALS`] (`count` is checked as `n`, named `name`).
pub fn run_range(
    s: &Scenario,
    mode: Mode,
    first: u64,
    count: u64,
    name: &str,
    opts: &TrialOptions<'_>,
) -> Result<Vec<TrialResult>, SimError> {
    check_trials(name, count)?;
    if first.saturating_add(count) > MAX_TRIALS {
        return Err(SimError::invalid(
            "first trial index",
            first,
            format!("first + n must be at most {MAX_TRIALS}"),
        ));
    }
    // The scenario's own checks (a flight needs the blade-element wing) before the pool.
    crate::studies::flight::wing_scenarios(&trial_scenario(s, mode, &draw(s, first))?)?;
    let done = AtomicUsize::new(0);
    (first..first + count)
        .into_par_iter()
        .map(|i| {
            let (d, run) = fly_trial(s, mode, i, opts.record)?;
            if let Some(f) = opts.on_flight {
                f(&d, &run)?;
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = opts.progress {
                p(n);
            }
            Ok(TrialResult::of(&d, &run))
        })
        .collect()
}

/// Flies `n` trials (indices `0 .. n`) of scenario `s` under `mode` (`sim.mode` of `s` is
/// replaced), in parallel on the current rayon pool: `dsa-sim trials`. `n` is checked
/// against [`MAX_TRIALS`] and named `--n` in the error.
pub fn run_trials(
    s: &Scenario,
    mode: Mode,
    n: u64,
    opts: &TrialOptions<'_>,
) -> Result<TrialsReport, SimError> {
    let trials = run_range(s, mode, 0, n, "--n", opts)?;
    Ok(TrialsReport::of(s, mode, trials))
}

/// The name of trial `index`'s MCAP in a `--mcap-dir` (`trial_0007.mcap`).
#[must_use]
pub fn mcap_name(index: u64) -> String {
    format!("trial_{index:04}.mcap")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Wilson interval against the roots of its defining quadratic, solved here
    /// independently: `(p̂ − p)² = z² p(1−p)/n` ⇔
    /// `(1 + z²/n) p² − (2p̂ + z²/n) p + p̂² = 0`.
    #[test]
    fn wilson_is_the_score_test_inversion() {
        for (k, n) in [
            (9, 12),
            (2, 12),
            (0, 12),
            (12, 12),
            (50, 100),
            (1, 1),
            (3, 7),
        ] {
            let (lo, hi) = wilson(k, n, Z95);
            let (p, nf, z2) = (k as f64 / n as f64, n as f64, Z95 * Z95);
            let (a, b, c) = (1.0 + z2 / nf, -(2.0 * p + z2 / nf), p * p);
            let disc = (b * b - 4.0 * a * c).sqrt();
            let (r1, r2) = ((-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a));
            assert!((lo - r1.max(0.0)).abs() < 1e-12, "{k}/{n}: {lo} vs {r1}");
            assert!((hi - r2.min(1.0)).abs() < 1e-12, "{k}/{n}: {hi} vs {r2}");
        }
    }

    /// Tabulated values: Brown, Cai & DasGupta (2001) and any statistics package give the
    /// 95 % Wilson interval of 9/12 as [0.4677, 0.9111], of 2/12 as [0.0470, 0.4480] and
    /// of 0/10 as [0, 0.2775].
    #[test]
    fn wilson_matches_tabulated_values() {
        let close = |(lo, hi): (f64, f64), (a, b): (f64, f64)| {
            (lo - a).abs() < 5e-5 && (hi - b).abs() < 5e-5
        };
        assert!(close(wilson(9, 12, Z95), (0.4677, 0.9111)));
        assert!(close(wilson(2, 12, Z95), (0.0470, 0.4480)));
        assert!(close(wilson(0, 10, Z95), (0.0, 0.2775)));
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn draws_follow_the_spreads() {
        // 4000 draws: the sample statistics of the stated distributions, within ≈ 4
        // standard errors (yaw uniform on [0, 60°): mean 30°, sd 60/√12 = 17.3°; radius
        // uniform in area on a 10 mm disk: mean 2R/3 = 6.67 mm, all ≤ R; tilt normal,
        // sd 2°).
        let s = Scenario::defaults();
        let n = 4000;
        let ds: Vec<TrialDraw> = (0..n).map(|i| draw(&s, i)).collect();
        let mean = |f: &dyn Fn(&TrialDraw) -> f64| ds.iter().map(f).sum::<f64>() / n as f64;
        let yaw = mean(&|d| d.release.yaw_rad.to_degrees());
        assert!(
            (yaw - 30.0).abs() < 4.0 * 17.32 / (n as f64).sqrt(),
            "{yaw}"
        );
        assert!(ds
            .iter()
            .all(|d| (0.0..60.0).contains(&d.release.yaw_rad.to_degrees())));
        let r = |d: &TrialDraw| d.release.x_m.hypot(d.release.y_m) * 1e3;
        assert!(ds.iter().all(|d| r(d) <= 10.0));
        // sd of r for the area-uniform disk: R √(1/2 − 4/9) = 2.36 mm.
        assert!((mean(&r) - 20.0 / 3.0).abs() < 4.0 * 2.36 / (n as f64).sqrt());
        for f in [
            |d: &TrialDraw| d.release.roll_rad.to_degrees(),
            |d: &TrialDraw| d.release.pitch_rad.to_degrees(),
        ] {
            let m = mean(&f);
            let sd = (mean(&|d| (f(d) - m).powi(2))).sqrt();
            assert!(m.abs() < 4.0 * 2.0 / (n as f64).sqrt(), "{m}");
            // sd of the sample sd ≈ σ/√(2n).
            assert!(
                (sd - 2.0).abs() < 4.0 * 2.0 / (2.0 * n as f64).sqrt(),
                "{sd}"
            );
        }
    }

    #[test]
    fn a_draw_depends_on_the_seed_and_index_only() {
        let s = Scenario::defaults();
        let mut sync = s.clone();
        sync.edit(|p| p.sim.mode = Mode::Sync).unwrap();
        assert_eq!(draw(&s, 5), draw(&sync, 5));
        assert_ne!(draw(&s, 5), draw(&s, 6));
        let mut other = s.clone();
        other.edit(|p| p.sim.seed = 2).unwrap();
        assert_ne!(draw(&s, 5).release, draw(&other, 5).release);
    }

    #[test]
    fn modes_other_than_async_and_sync_are_refused() {
        assert_eq!(parse_mode("--mode", "sync").unwrap(), Mode::Sync);
        let e = parse_mode("--mode", "off").unwrap_err().to_string();
        assert_eq!(e, "--mode = off: must be one of async, sync");
        assert!(parse_mode("--mode", "fast").is_err());
    }
}
