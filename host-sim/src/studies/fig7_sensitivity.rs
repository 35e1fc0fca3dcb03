//! Paper Fig. 7F–H, issue 11 item 4: which parameter flips the cage contrast.
//!
//! One-at-a-time variations about a trials scenario (`scenarios/fig7_trials_cage.toml`):
//! for every setting both drives fly the same `n` paired trials ([`run_trials`] with the
//! scenario's `sim.seed`, so trial `i` has the same release and noise seed in both rows),
//! and the table gives each drive's successes with the Wilson 95 % interval, the failures
//! by cause, how many flights reached the top, the median lift and the median highest
//! rise. The factors ([`Factor`]):
//!
//! - wing compliance: `cage.spar_diameter_mm` (EI ∝ d⁴);
//! - contact friction: `cage.friction`;
//! - damper size: both dampers' sail area, scaled through `damper.sail_width_mm` (height,
//!   position and mass kept);
//! - thrust-to-weight: the load-cell lift of both wings, [`LOAD_CELL_LIFT_N`], over the
//!   robot's weight, set through `body.chassis_g` (the wings, motors and drive untouched;
//!   the chassis box's inertia changes with its mass);
//! - cage spacing: `cage.spacing_mm`, and open air (`cage.layout = none`, with
//!   `flight.top_height_mm` set to the cage's top above the release height so that "the
//!   top" is the same height);
//! - the dSA gain κ (`dsa.kappa`), with the Fig. 4 collision-force metric it moves: the
//!   synchronous over the dSA mean collision force against a rigid obstacle at
//!   φ* = [`FIG4_ANGLE_DEG`], from [`collision_sweep`] on a Fig. 4 scenario with that κ.
//!
//! Example `host-sim/examples/fig7_sensitivity.rs` (`make freeflight-sensitivity`);
//! test `tests/fig7_sensitivity.rs`; results in docs/freeflight.md "Sensitivity (cage)".

use std::path::Path;

use dsa_core::controller::Mode;
use serde::Serialize;

use crate::config::keys::Choice;
use crate::config::params::{CageLayout, KEY};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::io::atomic::{write_atomic, Partial};
use crate::io::limits::check_trials;
use crate::plant::trackway::G;
use crate::studies::collision::collision_sweep;
use crate::studies::flight::{Airframe, FlightOutcome};
use crate::studies::trials::{run_trials, TrialOptions, TrialsReport};

/// Both wings' lift on the load cell at the nominal dSA setting, 91.96 mN: what this model
/// measures (docs/physics.md §14, calibration table; the paper's 91.2 mN). The thrust of
/// the thrust-to-weight factor.
pub const LOAD_CELL_LIFT_N: f64 = 0.091_96;

/// The obstacle angle of the Fig. 4 force metric (°): the paper's φ* = 22.5°, where the
/// docs compare the drives' collision forces (docs/physics.md §9).
pub const FIG4_ANGLE_DEG: f64 = 22.5;

/// A parameter varied one at a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Factor {
    /// `cage.spar_diameter_mm` (mm).
    SparDiameter,
    /// `cage.friction` (Coulomb coefficient).
    Friction,
    /// Damper sail area over the scenario's (through `damper.sail_width_mm`).
    DamperArea,
    /// Load-cell lift over weight (through `body.chassis_g`).
    ThrustToWeight,
    /// `cage.spacing_mm` (mm); no value = open air.
    CageSpacing,
    /// `dsa.kappa`.
    Kappa,
}

impl Factor {
    /// The table's parameter column: what is varied and through which key.
    #[must_use]
    pub fn label(self) -> String {
        match self {
            Factor::SparDiameter => format!("wing compliance: `{}`", KEY.cage.spar_diameter_mm),
            Factor::Friction => format!("contact friction: `{}`", KEY.cage.friction),
            Factor::DamperArea => {
                format!("damper area ×, via `{}`", KEY.damper.sail_width_mm)
            }
            Factor::ThrustToWeight => format!("thrust/weight, via `{}`", KEY.body.chassis_g),
            Factor::CageSpacing => format!("cage spacing: `{}`", KEY.cage.spacing_mm),
            Factor::Kappa => format!("dSA gain κ: `{}`", KEY.dsa.kappa),
        }
    }

    /// The factor's value in scenario `s` (`None`: open air for the cage spacing).
    pub fn value_in(self, s: &Scenario) -> Result<Option<f64>, SimError> {
        let p = s.params();
        Ok(match self {
            Factor::SparDiameter => Some(p.cage.spar_diameter_mm),
            Factor::Friction => Some(p.cage.friction),
            Factor::DamperArea => Some(1.0),
            Factor::ThrustToWeight => Some(LOAD_CELL_LIFT_N / (Airframe::of(s)?.body.mass * G)),
            Factor::CageSpacing => match p.cage.layout {
                CageLayout::None => None,
                CageLayout::Hexagon => Some(p.cage.spacing_mm),
            },
            Factor::Kappa => Some(p.dsa.kappa),
        })
    }
}

/// One setting of one factor; `value: None` only for [`Factor::CageSpacing`] (open air).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Variation {
    /// What is varied.
    pub factor: Factor,
    /// Its value (key units; a ratio for the damper area and thrust-to-weight).
    pub value: Option<f64>,
}

impl Variation {
    /// The table's value column (`open air` for the cage spacing without a value).
    #[must_use]
    pub fn value_label(&self) -> String {
        match (self.factor, self.value) {
            (_, None) => "open air".into(),
            (Factor::DamperArea, Some(v)) => format!("×{v}"),
            (Factor::ThrustToWeight, Some(v)) => format!("{v:.2}"),
            (_, Some(v)) => format!("{v}"),
        }
    }

    /// The scenario `base` with this setting (checked).
    pub fn apply(&self, base: &Scenario) -> Result<Scenario, SimError> {
        let mut s = base.clone();
        let need = |v: Option<f64>| {
            v.ok_or_else(|| {
                SimError::invalid(
                    "sensitivity value",
                    "none",
                    "only the cage spacing may be open air",
                )
            })
        };
        match self.factor {
            Factor::SparDiameter => {
                let v = need(self.value)?;
                s.edit(|p| p.cage.spar_diameter_mm = v)?;
            }
            Factor::Friction => {
                let v = need(self.value)?;
                s.edit(|p| p.cage.friction = v)?;
            }
            Factor::DamperArea => {
                let v = need(self.value)?;
                s.edit(|p| p.damper.sail_width_mm *= v)?;
            }
            Factor::ThrustToWeight => {
                let tw = need(self.value)?;
                if !(tw.is_finite() && tw > 0.0) {
                    return Err(SimError::invalid(
                        "thrust-to-weight",
                        tw,
                        "must be a positive number",
                    ));
                }
                let mass = Airframe::of(base)?.body.mass;
                let target = LOAD_CELL_LIFT_N / (G * tw);
                let chassis_g = base.params().body.chassis_g + (target - mass) * 1e3;
                if chassis_g <= 0.0 {
                    return Err(SimError::invalid(
                        "thrust-to-weight",
                        tw,
                        format!(
                            "must leave a positive {} (at most {:.2} here)",
                            KEY.body.chassis_g,
                            LOAD_CELL_LIFT_N / (G * (mass - base.params().body.chassis_g * 1e-3))
                        ),
                    ));
                }
                s.edit(|p| p.body.chassis_g = chassis_g)?;
            }
            Factor::CageSpacing => match self.value {
                Some(v) => s.edit(|p| {
                    p.cage.layout = CageLayout::Hexagon;
                    p.cage.spacing_mm = v;
                })?,
                None => {
                    // The same top as the cage's: its height above the release height of
                    // the upright body (its lowest point on the floor).
                    let foot_mm = Airframe::of(base)?.foot * 1e3;
                    let top = base.params().cage.height_mm - foot_mm;
                    s.edit(|p| {
                        p.cage.layout = CageLayout::None;
                        p.flight.top_height_mm = top;
                    })?;
                }
            },
            Factor::Kappa => {
                let v = need(self.value)?;
                s.edit(|p| p.dsa.kappa = v)?;
            }
        }
        s.check_consistency()?;
        Ok(s)
    }
}

/// The variations of the issue about the default robot: spar 0.4/0.5/0.6/0.9 mm, friction
/// 0/0.3/0.6, damper area ×0.5/×1/×2, thrust-to-weight 1.2/1.5/1.8/2.2, spacing
/// 95/120/140 mm and open air, κ 0.2/0.5/0.8. Settings equal to the base's are flown once
/// (as the default row).
#[must_use]
pub fn default_variations() -> Vec<Variation> {
    let v = |factor, value: f64| Variation {
        factor,
        value: Some(value),
    };
    let mut out = Vec::new();
    for d in [0.4, 0.5, 0.6, 0.9] {
        out.push(v(Factor::SparDiameter, d));
    }
    for f in [0.0, 0.3, 0.6] {
        out.push(v(Factor::Friction, f));
    }
    for a in [0.5, 1.0, 2.0] {
        out.push(v(Factor::DamperArea, a));
    }
    for t in [1.2, 1.5, 1.8, 2.2] {
        out.push(v(Factor::ThrustToWeight, t));
    }
    for sp in [95.0, 120.0, 140.0] {
        out.push(v(Factor::CageSpacing, sp));
    }
    out.push(Variation {
        factor: Factor::CageSpacing,
        value: None,
    });
    for k in [0.2, 0.5, 0.8] {
        out.push(v(Factor::Kappa, k));
    }
    out
}

/// One drive's series in one row, with the numbers the table prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DriveSeries {
    /// Flights that reached the top at some time (successful or not).
    pub reached_top: u64,
    /// Median of the trials' mean lift of both wings (mN).
    pub median_lift_mn: Option<f64>,
    /// Median of the trials' highest rise above the release height (mm).
    pub median_max_height_mm: Option<f64>,
    /// Median failure time after the release over the failed trials (s).
    pub median_failure_time_s: Option<f64>,
    /// The series itself (`dsa-sim trials --json`), every trial with its release.
    pub series: TrialsReport,
}

/// The median of `xs` (`None` when empty).
fn median(mut xs: Vec<f64>) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    let m = xs.len() / 2;
    Some(if xs.len() % 2 == 1 {
        xs[m]
    } else {
        0.5 * (xs[m - 1] + xs[m])
    })
}

impl DriveSeries {
    /// The table's numbers of a series.
    #[must_use]
    pub fn of(series: TrialsReport) -> DriveSeries {
        let t = &series.trials;
        DriveSeries {
            reached_top: t.iter().filter(|r| r.top_time_s.is_some()).count() as u64,
            median_lift_mn: median(t.iter().map(|r| r.lift_mn).collect()),
            median_max_height_mm: median(t.iter().map(|r| r.max_height_mm).collect()),
            median_failure_time_s: median(
                t.iter()
                    .filter(|r| r.outcome != FlightOutcome::Success)
                    .filter_map(|r| r.failure_time_s)
                    .collect(),
            ),
            series,
        }
    }

    /// `k/n [lo, hi %]`, the table's success cell.
    #[must_use]
    pub fn success_cell(&self) -> String {
        let s = &self.series;
        format!(
            "{}/{} [{:.1}, {:.1} %]",
            s.successes,
            s.n,
            100.0 * s.wilson95[0],
            100.0 * s.wilson95[1]
        )
    }

    /// `tip_over / sinking / escape`, the table's failure cell.
    #[must_use]
    pub fn failure_cell(&self) -> String {
        let f = &self.series.failures;
        format!("{} / {} / {}", f.tip_over, f.sinking, f.escape)
    }
}

/// Which drive wins a row: the 95 % intervals do not overlap.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Contrast {
    /// dSA's interval lies above sync's (the paper's Fig. 7 result).
    DsaAbove,
    /// Sync's interval lies above dSA's.
    SyncAbove,
    /// The intervals overlap.
    Overlap,
}

impl Contrast {
    fn of(dsa: &TrialsReport, sync: &TrialsReport) -> Contrast {
        if dsa.wilson95[0] > sync.wilson95[1] {
            Contrast::DsaAbove
        } else if sync.wilson95[0] > dsa.wilson95[1] {
            Contrast::SyncAbove
        } else {
            Contrast::Overlap
        }
    }

    /// The table's word.
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Contrast::DsaAbove => "**dSA > sync**",
            Contrast::SyncAbove => "sync > dSA",
            Contrast::Overlap => "overlap",
        }
    }
}

/// One row of the table: a setting and both drives' paired series.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The parameter column ([`Factor::label`]).
    pub parameter: String,
    /// The setting.
    pub variation: Variation,
    /// The value column ([`Variation::value_label`], `(default)` appended for the base).
    pub value: String,
    /// Whether this is the base scenario's own setting.
    pub is_default: bool,
    /// For κ rows: the Fig. 4 sync/dSA mean collision force at φ* = 22.5° with this κ.
    pub fig4_force_ratio: Option<f64>,
    /// The dSA drive.
    pub dsa: DriveSeries,
    /// The synchronous drive, same releases.
    pub sync: DriveSeries,
    /// Whether the intervals separate the drives.
    pub contrast: Contrast,
}

/// The whole table: what `out/freeflight-sensitivity.{md,json}` hold.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensitivityReport {
    /// `sim.name` of the base scenario.
    pub scenario: String,
    /// `sim.seed` (the releases).
    pub seed: u64,
    /// Trials per drive and row.
    pub n: u64,
    /// `sim.name` of the Fig. 4 scenario of the κ rows (`None`: not computed).
    pub fig4_scenario: Option<String>,
    /// The rows, factor by factor in the order given, each factor's settings by value.
    pub rows: Vec<Row>,
}

/// How [`run_sensitivity`] runs.
#[derive(Clone, Copy)]
pub struct SensitivityOptions<'a> {
    /// Trials per drive and setting (1 to `io::limits::MAX_TRIALS`, named `--n`).
    pub n: u64,
    /// The Fig. 4 collision scenario (`scenarios/fig4_collision_22deg.toml`) for the κ
    /// rows' force ratio; `None` leaves the column empty.
    pub fig4: Option<&'a Scenario>,
    /// Called after each setting is flown with its row (e.g. a progress line).
    pub on_row: Option<&'a dyn Fn(&Row)>,
}

/// The Fig. 4 metric at φ* = [`FIG4_ANGLE_DEG`]: synchronous over dSA mean collision
/// force with `dsa.kappa = kappa` (`None` if the dSA wing does not touch the obstacle).
pub fn fig4_force_ratio(fig4: &Scenario, kappa: f64) -> Result<Option<f64>, SimError> {
    let mut s = fig4.clone();
    s.edit(|p| p.dsa.kappa = kappa)?;
    let sw = collision_sweep(&s, &[FIG4_ANGLE_DEG])?;
    let force = |m: &str| {
        sw.points
            .iter()
            .find(|p| p.mode == m)
            .map_or(0.0, |p| p.mean_force_n)
    };
    let (a, y) = (force(Mode::Async.word()), force(Mode::Sync.word()));
    Ok((a > 0.0 && y.is_finite()).then(|| y / a))
}

/// Flies every setting of `variations` about `base` (see the module docs): the base's own
/// setting of each factor is flown once, as the default row, and appears in every factor's
/// group; each factor's rows are sorted by value (open air last).
pub fn run_sensitivity(
    base: &Scenario,
    variations: &[Variation],
    opts: &SensitivityOptions<'_>,
) -> Result<SensitivityReport, SimError> {
    check_trials("--n", opts.n)?;
    base.check_consistency()?;
    // Factors in the order given, with their settings; the base's own setting added.
    let mut groups: Vec<(Factor, Vec<Option<f64>>)> = Vec::new();
    for v in variations {
        // Validate now, before any flight.
        v.apply(base)?;
        match groups.iter_mut().find(|(f, _)| *f == v.factor) {
            Some((_, vals)) => vals.push(v.value),
            None => groups.push((v.factor, vec![v.value])),
        }
    }
    let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * x.abs().max(1.0),
        (None, None) => true,
        _ => false,
    };
    for (f, vals) in &mut groups {
        let d = f.value_in(base)?;
        // (The base's thrust-to-weight, 1.87, is not a round number: a row of its own.)
        if !vals.iter().any(|v| close(*v, d)) {
            vals.push(d);
        }
        vals.sort_by(|a, b| match (a, b) {
            (Some(x), Some(y)) => x.total_cmp(y),
            (None, None) => std::cmp::Ordering::Equal,
            (None, _) => std::cmp::Ordering::Greater,
            (_, None) => std::cmp::Ordering::Less,
        });
        vals.dedup_by(|a, b| close(*a, *b));
    }
    let fly = |s: &Scenario| -> Result<(DriveSeries, DriveSeries), SimError> {
        let o = TrialOptions::default();
        let dsa = run_trials(s, Mode::Async, opts.n, &o)?;
        let sync = run_trials(s, Mode::Sync, opts.n, &o)?;
        Ok((DriveSeries::of(dsa), DriveSeries::of(sync)))
    };
    let mut default_run: Option<(DriveSeries, DriveSeries)> = None;
    let mut rows = Vec::new();
    for (factor, vals) in &groups {
        let d = factor.value_in(base)?;
        for &value in vals {
            let variation = Variation {
                factor: *factor,
                value,
            };
            let is_default = close(value, d);
            let (dsa, sync) = if is_default {
                match &default_run {
                    Some(pair) => pair.clone(),
                    None => {
                        let pair = fly(base)?;
                        default_run = Some(pair.clone());
                        pair
                    }
                }
            } else {
                fly(&variation.apply(base)?)?
            };
            let fig4_force_ratio = match (factor, value, opts.fig4) {
                (Factor::Kappa, Some(k), Some(f4)) => fig4_force_ratio(f4, k)?,
                _ => None,
            };
            let mut label = variation.value_label();
            if is_default {
                label.push_str(" (default)");
            }
            let row = Row {
                parameter: factor.label(),
                variation,
                value: label,
                is_default,
                fig4_force_ratio,
                contrast: Contrast::of(&dsa.series, &sync.series),
                dsa,
                sync,
            };
            if let Some(f) = opts.on_row {
                f(&row);
            }
            rows.push(row);
        }
    }
    let p = base.params();
    Ok(SensitivityReport {
        scenario: p.sim.name.clone(),
        seed: p.sim.seed,
        n: opts.n,
        fig4_scenario: opts.fig4.map(|s| s.params().sim.name.clone()),
        rows,
    })
}

/// A number or `—`.
fn or_dash(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "—".into(), |v| format!("{v:.digits$}"))
}

impl SensitivityReport {
    /// The table's column headers.
    pub const COLUMNS: [&'static str; 11] = [
        "parameter",
        "value",
        "dSA k/n [Wilson 95 %]",
        "sync k/n [Wilson 95 %]",
        "contrast",
        "dSA fail tip/sink/esc",
        "sync fail tip/sink/esc",
        "top reached dSA / sync",
        "median lift dSA / sync (mN)",
        "median max rise dSA / sync (mm)",
        "Fig. 4 force sync/dSA at 22.5°",
    ];

    /// One row's cells, in [`Self::COLUMNS`] order.
    #[must_use]
    pub fn cells(row: &Row) -> [String; 11] {
        [
            row.parameter.clone(),
            row.value.clone(),
            row.dsa.success_cell(),
            row.sync.success_cell(),
            row.contrast.word().into(),
            row.dsa.failure_cell(),
            row.sync.failure_cell(),
            format!("{} / {}", row.dsa.reached_top, row.sync.reached_top),
            format!(
                "{} / {}",
                or_dash(row.dsa.median_lift_mn, 1),
                or_dash(row.sync.median_lift_mn, 1)
            ),
            format!(
                "{} / {}",
                or_dash(row.dsa.median_max_height_mm, 0),
                or_dash(row.sync.median_max_height_mm, 0)
            ),
            or_dash(row.fig4_force_ratio, 2),
        ]
    }

    /// The table in Markdown: a line naming the scenario, seed and `n`, then the table.
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut out = format!(
            "Scenario `{}`, seed {}, n = {} paired trials per drive and row{}.\n\n",
            self.scenario,
            self.seed,
            self.n,
            self.fig4_scenario
                .as_ref()
                .map_or(String::new(), |f| format!(
                    "; Fig. 4 force ratio from `{f}`"
                ))
        );
        out.push_str(&format!("| {} |\n", Self::COLUMNS.join(" | ")));
        out.push_str(&format!("|{}\n", "---|".repeat(Self::COLUMNS.len())));
        for r in &self.rows {
            out.push_str(&format!("| {} |\n", Self::cells(r).join(" | ")));
        }
        out
    }

    /// The JSON twin (pretty-printed, every trial of every row with its release).
    pub fn to_json(&self) -> Result<String, SimError> {
        serde_json::to_string_pretty(self)
            .map_err(|e| SimError::Request(format!("sensitivity JSON: {e}")))
    }

    /// Writes the Markdown table to `md` and the JSON to `json`, each atomically.
    pub fn write(&self, md: &Path, json: &Path) -> Result<(), SimError> {
        let j = self.to_json()?;
        write_atomic(md, Partial::Appended, self.to_markdown().as_bytes())?;
        write_atomic(json, Partial::Appended, j.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(vec![]), None);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
    }

    #[test]
    fn thrust_to_weight_sets_the_mass_it_names() {
        // T/W = LOAD_CELL_LIFT_N / (m g): the airframe's mass after the edit, computed
        // from the parts list, must give back the requested ratio to rounding.
        let base = Scenario::defaults();
        for tw in [1.2, 1.5, 2.2] {
            let s = Variation {
                factor: Factor::ThrustToWeight,
                value: Some(tw),
            }
            .apply(&base)
            .unwrap();
            let got = Factor::ThrustToWeight.value_in(&s).unwrap().unwrap();
            assert!((got - tw).abs() < 1e-9, "{tw}: {got}");
        }
        let e = Variation {
            factor: Factor::ThrustToWeight,
            value: Some(50.0),
        }
        .apply(&base)
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("thrust-to-weight") && e.contains(KEY.body.chassis_g),
            "{e}"
        );
    }

    #[test]
    fn open_air_keeps_the_cage_top() {
        // Open air: the top is the cage's height above the release (the upright body's
        // centre of mass at its foot height above the floor).
        let mut base = Scenario::defaults();
        base.edit(|p| p.cage.layout = CageLayout::Hexagon).unwrap();
        let s = Variation {
            factor: Factor::CageSpacing,
            value: None,
        }
        .apply(&base)
        .unwrap();
        let foot = Airframe::of(&base).unwrap().foot * 1e3;
        assert_eq!(s.params().cage.layout, CageLayout::None);
        assert!((s.params().flight.top_height_mm - (300.0 - foot)).abs() < 1e-9);
        let e = Variation {
            factor: Factor::Friction,
            value: None,
        }
        .apply(&base)
        .unwrap_err()
        .to_string();
        assert!(e.contains("open air"), "{e}");
    }
}
