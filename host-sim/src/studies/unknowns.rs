//! The paper's unknowns (issue 12 item 3): κ, the wing's share of the shaft inertia, the
//! loss terms and the winding inductance, fitted to the paper's own reported numbers as one
//! weighted least-squares problem over simulator runs.
//!
//! # Parameters
//!
//! [`Unknowns`]: `dsa.kappa` ∈ [0.05, 0.95]; the wing share `s` of the total shaft inertia,
//! the total held at the lumped-wing robot's (wing 600 + motor 541 g·mm², which sets the
//! resonances; the unknowns are the lumped wing's keys, a blade-element scenario is refused
//! naming `wing.model`): `wing.inertia_g_mm2 = s·I_tot`, `motor.inertia_g_mm2 = (1 − s)·I_tot`,
//! `s` ∈ [0.2, 0.8]; `motor.viscous_n_mm_s_per_rad` ∈ [1e-3, 0.1];
//! `motor.coulomb_n_mm` ∈ [0, 1]; `wing.drag_n_mm_s2_per_rad2` ∈ [1e-4, 2e-3];
//! `motor.inductance_uh` ∈ [10, 300] (the range physics.md §13 calls plausible). The
//! search runs on unbounded coordinates (logit of the bounded ones mapped to their range),
//! so every trial point is inside the bounds.
//!
//! # Claims and weights
//!
//! Each claim ([`Claim`]) is a simulated number against the paper's, as a residual divided
//! by a stated tolerance (the weight is 1/tolerance²); the objective is the sum of the
//! squared weighted residuals (the claims table of `docs/paper-comparison.md`):
//!
//! | claim | paper | tolerance | simulated by |
//! |---|---|---|---|
//! | nominal frequency | 22 Hz (Fig. 3, text) | 0.5 Hz | the nominal run (μ 125, r3 60) |
//! | nominal half amplitude | 68° | 2° | same |
//! | wing-attached resonance | 15.5 Hz (Fig. S3) | 0.3 Hz | peak of the sync drive's amplitude at duty 0.2 (`scenarios/synchronous_resonance.toml`), golden section over 12–19 Hz |
//! | Fig. 4C force ratio, φ* = 22.5° | > 3 (one-sided) | 0.5 | sync/dSA time-mean FIR-filtered collision force (`scenarios/fig4_collision_neutral.toml`; the paper's Fig. 4 caption: "averaged collision force … at steady state") |
//! | Fig. 6C quarter cut, dSA frequency rise | +9 % | 2 % | `damage` study (`scenarios/fig6_damage_intact.toml`) |
//! | Fig. 6D quarter cut, dSA amplitude change | −5 % | 3 % | same |
//! | Fig. 6C half cut, dSA frequency rise | +12.6 % | 3 % | same |
//! | Fig. 6D half cut, dSA amplitude change | ≈ 0 % | 5 % | same |
//!
//! A run that fails (no oscillation, an unstable integration) scores its claims as 10
//! tolerances each, so the search moves away from it.
//!
//! # Search
//!
//! Nelder–Mead ([`nelder_mead`]) on the unbounded coordinates: derivative-free, because the
//! claims are summaries of nonlinear limit cycles (cycle frequency, a golden-section
//! peak, stop contacts) with small jumps a gradient method would trip on. Runs in
//! `make long` (`cargo run --release -p dsa-sim --example fit_unknowns`); the result and
//! the claims that moved are in `docs/paper-comparison.md`. The default robot is not
//! changed by it.

use serde::Serialize;

use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::sim::summarize;
use crate::studies::collision::collision_sweep;
use crate::studies::damage::wing_damage;

/// The fitted unknowns, in the keys' units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Unknowns {
    /// `dsa.kappa`.
    pub kappa: f64,
    /// The wing's share of the total shaft inertia (the rest is `motor.inertia_g_mm2`).
    pub wing_share: f64,
    /// `motor.viscous_n_mm_s_per_rad`.
    pub viscous_n_mm_s_per_rad: f64,
    /// `motor.coulomb_n_mm`.
    pub coulomb_n_mm: f64,
    /// `wing.drag_n_mm_s2_per_rad2`.
    pub drag_n_mm_s2_per_rad2: f64,
    /// `motor.inductance_uh`.
    pub inductance_uh: f64,
}

/// Bounds of each unknown, in [`Unknowns`] order.
pub const BOUNDS: [(f64, f64); 6] = [
    (0.05, 0.95),
    (0.2, 0.8),
    (1e-3, 0.1),
    (0.0, 1.0),
    (1e-4, 2e-3),
    (10.0, 300.0),
];

impl Unknowns {
    /// The values of a lumped-wing scenario (the default robot with `wing.model =
    /// "lumped"`), and its total shaft inertia in g·mm².
    ///
    /// Errors: a wing that is not the lumped one (naming `wing.model`): the wing share and
    /// the drag are the lumped wing's keys.
    pub fn of(s: &Scenario) -> Result<(Unknowns, f64), SimError> {
        require_lumped(s)?;
        let p = s.params();
        let total = p.wing.inertia_g_mm2 + p.motor.inertia_g_mm2;
        Ok((
            Unknowns {
                kappa: p.dsa.kappa,
                wing_share: p.wing.inertia_g_mm2 / total,
                viscous_n_mm_s_per_rad: p.motor.viscous_n_mm_s_per_rad,
                coulomb_n_mm: p.motor.coulomb_n_mm,
                drag_n_mm_s2_per_rad2: p.wing.drag_n_mm_s2_per_rad2,
                inductance_uh: p.motor.inductance_uh,
            },
            total,
        ))
    }

    fn to_array(self) -> [f64; 6] {
        [
            self.kappa,
            self.wing_share,
            self.viscous_n_mm_s_per_rad,
            self.coulomb_n_mm,
            self.drag_n_mm_s2_per_rad2,
            self.inductance_uh,
        ]
    }

    fn from_array(a: [f64; 6]) -> Unknowns {
        Unknowns {
            kappa: a[0],
            wing_share: a[1],
            viscous_n_mm_s_per_rad: a[2],
            coulomb_n_mm: a[3],
            drag_n_mm_s2_per_rad2: a[4],
            inductance_uh: a[5],
        }
    }

    /// The unbounded search coordinates: `logit((x − lo)/(hi − lo))`.
    #[must_use]
    pub fn to_free(self) -> [f64; 6] {
        let a = self.to_array();
        std::array::from_fn(|i| {
            let (lo, hi) = BOUNDS[i];
            let u = ((a[i] - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6);
            (u / (1.0 - u)).ln()
        })
    }

    /// The unknowns of search coordinates `z` (inside the bounds).
    #[must_use]
    pub fn from_free(z: [f64; 6]) -> Unknowns {
        Unknowns::from_array(std::array::from_fn(|i| {
            let (lo, hi) = BOUNDS[i];
            lo + (hi - lo) / (1.0 + (-z[i]).exp())
        }))
    }

    /// `base` with these unknowns, the total shaft inertia `total_g_mm2` kept.
    ///
    /// Errors: a `base` whose wing is not the lumped one (naming `wing.model`: the
    /// blade-element wing does not read `wing.inertia_g_mm2` and
    /// `wing.drag_n_mm_s2_per_rad2`), or a value the scenario refuses.
    pub fn apply(&self, base: &Scenario, total_g_mm2: f64) -> Result<Scenario, SimError> {
        require_lumped(base)?;
        let mut s = base.clone();
        s.edit(|p| {
            p.dsa.kappa = self.kappa;
            p.wing.inertia_g_mm2 = self.wing_share * total_g_mm2;
            p.motor.inertia_g_mm2 = (1.0 - self.wing_share) * total_g_mm2;
            p.motor.viscous_n_mm_s_per_rad = self.viscous_n_mm_s_per_rad;
            p.motor.coulomb_n_mm = self.coulomb_n_mm;
            p.wing.drag_n_mm_s2_per_rad2 = self.drag_n_mm_s2_per_rad2;
            p.motor.inductance_uh = self.inductance_uh;
        })?;
        Ok(s)
    }
}

/// The unknowns are the lumped wing's keys.
fn require_lumped(s: &Scenario) -> Result<(), SimError> {
    crate::studies::require_lumped(
        s,
        "the paper's unknowns",
        "the wing share and the drag are wing.inertia_g_mm2 and wing.drag_n_mm_s2_per_rad2, \
         which the blade-element wing does not read",
    )
}

/// One claim of the paper against the simulation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Claim {
    /// What it is.
    pub name: &'static str,
    /// The paper's number.
    pub paper: f64,
    /// The simulation's (NaN when the run failed).
    pub simulated: f64,
    /// Tolerance (the residual's unit; weight = 1/tolerance²).
    pub tolerance: f64,
    /// `(simulated − paper)/tolerance` (one-sided claims: 0 when met); 10 when the run
    /// failed.
    pub residual: f64,
}

/// The scenarios the claims are simulated from.
#[derive(Clone, Debug)]
pub struct ClaimScenarios {
    /// The nominal robot (μ 125, r3 60).
    pub nominal: Scenario,
    /// The synchronous resonance run (`scenarios/synchronous_resonance.toml`).
    pub resonance: Scenario,
    /// The Fig. 4 collision base (`scenarios/fig4_collision_neutral.toml`).
    pub collision: Scenario,
    /// The Fig. 6 intact wing (`scenarios/fig6_damage_intact.toml`).
    pub damage: Scenario,
}

/// Failed-run residual (tolerances).
const FAILED: f64 = 10.0;

fn claim(name: &'static str, paper: f64, simulated: f64, tolerance: f64) -> Claim {
    let residual = if simulated.is_finite() {
        (simulated - paper) / tolerance
    } else {
        FAILED
    };
    Claim {
        name,
        paper,
        simulated,
        tolerance,
        residual,
    }
}

/// The frequency (Hz) of the largest synchronous-drive amplitude of `s` over 12–19 Hz
/// (golden section on the amplitude, 0.01 Hz).
fn resonance_hz(s: &Scenario) -> Result<f64, SimError> {
    let amp = |f: f64| -> Result<f64, SimError> {
        let mut r = s.clone();
        r.edit(|p| p.sync.frequency_hz = f)?;
        Ok(summarize(&r)?.amplitude_deg)
    };
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (12.0, 19.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (amp(c)?, amp(d)?);
    while b - a > 0.01 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = amp(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = amp(d)?;
        }
    }
    Ok(0.5 * (a + b))
}

/// Every claim for the unknowns `u` (the total shaft inertia `total_g_mm2` kept).
pub fn claims(sc: &ClaimScenarios, u: &Unknowns, total_g_mm2: f64) -> Vec<Claim> {
    let nan = f64::NAN;
    let nominal = u
        .apply(&sc.nominal, total_g_mm2)
        .and_then(|s| summarize(&s))
        .ok()
        .filter(|m| m.oscillating);
    let (f0, a0) = nominal.as_ref().map_or((nan, nan), |m| {
        (m.frequency_hz.unwrap_or(nan), m.amplitude_deg)
    });
    let res = u
        .apply(&sc.resonance, total_g_mm2)
        .and_then(|s| resonance_hz(&s))
        .unwrap_or(nan);
    let ratio = u
        .apply(&sc.collision, total_g_mm2)
        .and_then(|s| collision_sweep(&s, &[22.5]))
        .ok()
        .and_then(|c| {
            let f = |m: &str| {
                c.points
                    .iter()
                    .find(|p| p.mode == m)
                    .map(|p| p.mean_force_n)
            };
            Some(f("sync")? / f("async")?)
        })
        .unwrap_or(nan);
    let dmg = u
        .apply(&sc.damage, total_g_mm2)
        .and_then(|s| wing_damage(&s, &[0.25, 0.5]))
        .ok();
    let cut = |i: usize, rise: bool| {
        dmg.as_ref().and_then(|d| d.points.get(i)).map_or(nan, |p| {
            if rise {
                p.frequency_rise_pct
            } else {
                p.amplitude_change_pct
            }
        })
    };
    let mut v = vec![
        claim("nominal frequency (Hz)", 22.0, f0, 0.5),
        claim("nominal half amplitude (°)", 68.0, a0, 2.0),
        claim("wing-attached resonance (Hz)", 15.5, res, 0.3),
        claim("Fig. 4C sync/dSA mean force at 22.5°", 3.0, ratio, 0.5),
        claim(
            "Fig. 6C quarter cut: dSA frequency rise (%)",
            9.0,
            cut(0, true),
            2.0,
        ),
        claim(
            "Fig. 6D quarter cut: dSA amplitude change (%)",
            -5.0,
            cut(0, false),
            3.0,
        ),
        claim(
            "Fig. 6C half cut: dSA frequency rise (%)",
            12.6,
            cut(1, true),
            3.0,
        ),
        claim(
            "Fig. 6D half cut: dSA amplitude change (%)",
            0.0,
            cut(1, false),
            5.0,
        ),
    ];
    // The force ratio is one-sided: more than 3× meets it.
    if v[3].residual.is_finite() && v[3].residual > 0.0 && v[3].residual < FAILED {
        v[3].residual = 0.0;
    }
    v
}

/// The objective: Σ residual².
#[must_use]
pub fn objective(c: &[Claim]) -> f64 {
    c.iter().map(|x| x.residual * x.residual).sum()
}

/// Nelder–Mead minimisation of `f` from `x0` with initial simplex steps `step`, at most
/// `max_evals` evaluations (standard coefficients: reflection 1, expansion 2, contraction
/// ½, shrink ½); stops when the simplex's values agree within `ftol`. Returns the best
/// point, its value and the evaluations used.
pub fn nelder_mead<const N: usize>(
    mut f: impl FnMut(&[f64; N]) -> f64,
    x0: [f64; N],
    step: f64,
    max_evals: usize,
    ftol: f64,
) -> ([f64; N], f64, usize) {
    let mut pts: Vec<([f64; N], f64)> = Vec::with_capacity(N + 1);
    pts.push((x0, f(&x0)));
    for i in 0..N {
        let mut x = x0;
        x[i] += step;
        pts.push((x, f(&x)));
    }
    let mut evals = N + 1;
    let comb = |a: &[f64; N], b: &[f64; N], t: f64| -> [f64; N] {
        std::array::from_fn(|i| a[i] + t * (b[i] - a[i]))
    };
    while evals < max_evals {
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        if (pts[N].1 - pts[0].1).abs() <= ftol * (1.0 + pts[0].1.abs()) {
            break;
        }
        let centroid: [f64; N] =
            std::array::from_fn(|i| pts[..N].iter().map(|p| p.0[i]).sum::<f64>() / N as f64);
        let worst = pts[N];
        let xr = comb(&centroid, &worst.0, -1.0);
        let fr = f(&xr);
        evals += 1;
        if fr < pts[0].1 {
            let xe = comb(&centroid, &worst.0, -2.0);
            let fe = f(&xe);
            evals += 1;
            pts[N] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < pts[N - 1].1 {
            pts[N] = (xr, fr);
        } else {
            let xc = if fr < worst.1 {
                comb(&centroid, &xr, 0.5)
            } else {
                comb(&centroid, &worst.0, 0.5)
            };
            let fc = f(&xc);
            evals += 1;
            if fc < worst.1.min(fr) {
                pts[N] = (xc, fc);
            } else {
                let best = pts[0].0;
                for p in pts.iter_mut().skip(1) {
                    p.0 = comb(&best, &p.0, 0.5);
                    p.1 = f(&p.0);
                    evals += 1;
                }
            }
        }
    }
    pts.sort_by(|a, b| a.1.total_cmp(&b.1));
    (pts[0].0, pts[0].1, evals)
}

/// The fit's result.
#[derive(Clone, Debug, Serialize)]
pub struct UnknownsFit {
    /// The start (the lumped-wing robot's values).
    pub start: Unknowns,
    /// Its claims.
    pub start_claims: Vec<Claim>,
    /// Its objective.
    pub start_objective: f64,
    /// The best point found.
    pub fitted: Unknowns,
    /// Its claims.
    pub fitted_claims: Vec<Claim>,
    /// Its objective.
    pub fitted_objective: f64,
    /// Objective evaluations (each: the nominal run, ≈ 20 resonance runs, a collision
    /// sweep at 22.5°, a damage study at two cuts).
    pub evaluations: usize,
}

/// Fits the unknowns from the start `start` (total shaft inertia `total_g_mm2`) with at
/// most `max_evals` objective evaluations; `progress(evals, best objective)` after each.
pub fn fit_unknowns(
    sc: &ClaimScenarios,
    start: Unknowns,
    total_g_mm2: f64,
    max_evals: usize,
    mut progress: impl FnMut(usize, f64),
) -> UnknownsFit {
    let start_claims = claims(sc, &start, total_g_mm2);
    let start_objective = objective(&start_claims);
    let mut best = f64::INFINITY;
    let mut n = 0;
    let (z, _, evaluations) = nelder_mead(
        |z| {
            let v = objective(&claims(sc, &Unknowns::from_free(*z), total_g_mm2));
            n += 1;
            best = best.min(v);
            progress(n, best);
            v
        },
        start.to_free(),
        0.5,
        max_evals,
        1e-4,
    );
    let fitted = Unknowns::from_free(z);
    let fitted_claims = claims(sc, &fitted, total_g_mm2);
    UnknownsFit {
        start,
        fitted_objective: objective(&fitted_claims),
        start_claims,
        start_objective,
        fitted,
        fitted_claims,
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Nelder–Mead finds the minimum of the Rosenbrock function (1, 1), value 0, from
    // (−1.2, 1), the classical start.
    #[test]
    fn nelder_mead_minimises_rosenbrock() {
        let rosen = |x: &[f64; 2]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let (x, v, n) = nelder_mead(rosen, [-1.2, 1.0], 0.5, 2000, 1e-14);
        assert!(
            (x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 1e-3,
            "{x:?} {v} {n}"
        );
        assert!(n <= 2000);
    }

    // The free coordinates map back to the same unknowns, and any free point lands inside
    // the bounds.
    #[test]
    fn free_coordinates_round_trip_inside_the_bounds() {
        let mut lumped = Scenario::defaults();
        lumped
            .edit(|p| p.wing.model = crate::config::params::WingModel::Lumped)
            .unwrap();
        let (u, total) = Unknowns::of(&lumped).unwrap();
        assert!((total - 1141.0).abs() < 1e-9);
        // Exact up to the clamp of a value at its bound (Coulomb friction 0) to 1e-6 of
        // the range.
        let back = Unknowns::from_free(u.to_free()).to_array();
        for ((a, b), (lo, hi)) in back.iter().zip(u.to_array()).zip(BOUNDS) {
            assert!(
                (a - b).abs() <= 2e-6 * (hi - lo) + 1e-9 * b.abs(),
                "{a} vs {b}"
            );
        }
        let far = Unknowns::from_free([40.0, -40.0, 40.0, -40.0, 40.0, -40.0]).to_array();
        for (x, (lo, hi)) in far.iter().zip(BOUNDS) {
            assert!(*x >= lo && *x <= hi, "{x} not in [{lo}, {hi}]");
        }
    }

    // The unknowns are lumped-wing keys: the default robot's blade-element wing is
    // refused by both ends, naming wing.model.
    #[test]
    fn blade_element_wing_refused() {
        let blade = Scenario::defaults();
        let e = Unknowns::of(&blade).unwrap_err().to_string();
        assert!(e.contains(crate::config::params::KEY.wing.model), "{e}");
        let mut lumped = blade.clone();
        lumped
            .edit(|p| p.wing.model = crate::config::params::WingModel::Lumped)
            .unwrap();
        let (u, total) = Unknowns::of(&lumped).unwrap();
        let e = u.apply(&blade, total).unwrap_err().to_string();
        assert!(e.contains(crate::config::params::KEY.wing.model), "{e}");
        assert!(u.apply(&lumped, total).is_ok());
    }

    // A one-sided claim met is 0, missed is its weighted shortfall; a failed run is 10.
    #[test]
    fn claim_residuals() {
        assert_eq!(claim("x", 22.0, 22.5, 0.5).residual, 1.0);
        assert_eq!(claim("x", 22.0, f64::NAN, 0.5).residual, FAILED);
    }
}
