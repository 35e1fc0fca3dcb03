//! `make claims-table` (part of `make long`): the whole claims table of
//! `docs/paper-comparison.md` (`dsa_sim::studies::claims_table`) for the default robot and
//! for the fitted unknowns of `fit_unknowns` (its JSON, `fitted` field), printed as a
//! Markdown table with the verdict per row and for the whole table.
//!
//! ```text
//! cargo run --release -p dsa-sim --example claims_table -- --fitted out/unknowns_fit.json [--out FILE.md]
//! ```
//!
//! Without `--fitted` only the default robot's column is printed. `--out` writes the
//! table atomically.

use std::path::{Path, PathBuf};

use dsa_sim::config::scenario::Scenario;
use dsa_sim::io::atomic::{write_atomic, Partial};
use dsa_sim::studies::claims_table::{claims_table, Kind, Row, TableScenarios};
use dsa_sim::studies::unknowns::{ClaimScenarios, Unknowns};

fn scenario(dir: &Path, name: &str) -> Result<Scenario, String> {
    Scenario::from_toml_file(&dir.join(name)).map_err(|e| format!("{name}: {e}"))
}

/// The `fitted` set of a `fit_unknowns --out` JSON file.
fn read_fitted(path: &Path) -> Result<Unknowns, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let f = |k: &str| {
        v["fitted"][k]
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{}: fitted.{k} missing or not a number", path.display()))
    };
    Ok(Unknowns {
        kappa: f("kappa")?,
        wing_share: f("wing_share")?,
        viscous_n_mm_s_per_rad: f("viscous_n_mm_s_per_rad")?,
        coulomb_n_mm: f("coulomb_n_mm")?,
        drag_n_mm_s2_per_rad2: f("drag_n_mm_s2_per_rad2")?,
        inductance_uh: f("inductance_uh")?,
    })
}

fn cell(r: &Row) -> String {
    if !r.simulated.is_finite() {
        return "fails".into();
    }
    match r.kind {
        Kind::Holds => if r.simulated >= 0.5 { "yes" } else { "no" }.into(),
        _ => format!("{:.3}", r.simulated),
    }
}

fn paper(r: &Row) -> String {
    match r.kind {
        Kind::Holds => "yes".into(),
        Kind::AtLeast => format!("≥ {} (±{})", r.paper, r.tolerance),
        Kind::Near => format!("{:.3} (±{})", r.paper, r.tolerance),
    }
}

fn main() -> Result<(), String> {
    let mut fitted_path: Option<PathBuf> = None;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--fitted" => fitted_path = Some(args.next().ok_or("--fitted: a JSON path")?.into()),
            "--out" => out = Some(args.next().ok_or("--out: a path")?.into()),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let sc = TableScenarios {
        claims: ClaimScenarios {
            nominal: scenario(&dir, "nominal.toml")?,
            resonance: scenario(&dir, "synchronous_resonance.toml")?,
            collision: scenario(&dir, "fig4_collision_neutral.toml")?,
            damage: scenario(&dir, "fig6_damage_intact.toml")?,
        },
        beam: scenario(&dir, "fig3f_inertia_beam.toml")?,
        pair: scenario(&dir, "fig5_coupled_wings.toml")?,
        inertia_ratio: scenario(&dir, "fig5gh_inertia_ratio.toml")?,
    };
    // The lumped-wing robot's own values (nominal.toml is the default robot with
    // wing.model = "lumped"): the table's rows were derived with that wing.
    let (default, total) = Unknowns::of(&sc.claims.nominal).map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let d = claims_table(&sc, &default, total);
    let f = match &fitted_path {
        Some(p) => {
            let u = read_fitted(p)?;
            Some((u, claims_table(&sc, &u, total)))
        }
        None => None,
    };
    let mut s = String::new();
    match &f {
        Some((u, rows)) => {
            s.push_str(&format!("default {default:?}\nfitted  {u:?}\n\n"));
            s.push_str("| claim | paper (tolerance) | default | fitted | miss default → fitted | verdict |\n|---|---|---|---|---|---|\n");
            let (mut better, mut worse, mut sd, mut sf) = (0, 0, 0.0, 0.0);
            for (a, b) in d.iter().zip(rows) {
                let v = if b.miss < a.miss - 0.1 {
                    better += 1;
                    "better"
                } else if b.miss > a.miss + 0.1 {
                    worse += 1;
                    "worse"
                } else {
                    "same"
                };
                sd += a.miss * a.miss;
                sf += b.miss * b.miss;
                s.push_str(&format!(
                    "| {} | {} | {} | {} | {:.2} → {:.2} | {v} |\n",
                    a.claim,
                    paper(a),
                    cell(a),
                    cell(b),
                    a.miss,
                    b.miss
                ));
            }
            s.push_str(&format!(
                "\n{} rows: {better} better, {worse} worse, {} same; Σ miss² {sd:.2} (default) → {sf:.2} (fitted)\n",
                d.len(),
                d.len() - better - worse
            ));
        }
        None => {
            s.push_str("| claim | paper (tolerance) | default | miss |\n|---|---|---|---|\n");
            for a in &d {
                s.push_str(&format!(
                    "| {} | {} | {} | {:.2} |\n",
                    a.claim,
                    paper(a),
                    cell(a),
                    a.miss
                ));
            }
        }
    }
    print!("{s}");
    eprintln!("claims_table: {:.1} s", t0.elapsed().as_secs_f64());
    if let Some(p) = out {
        write_atomic(&p, Partial::Appended, s.as_bytes()).map_err(|e| e.to_string())?;
    }
    Ok(())
}
