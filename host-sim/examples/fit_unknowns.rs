//! `make long`: fit the paper's unknowns (κ, the wing's share of the shaft inertia, gearbox
//! viscous and Coulomb friction, wing drag, winding inductance) to the paper's reported
//! numbers (`dsa_sim::studies::unknowns`), starting from the default robot.
//!
//! ```text
//! cargo run --release -p dsa-sim --example fit_unknowns -- [--max-evals N] [--out FILE.json]
//! ```
//!
//! Prints the claims at the start and at the fit, the objective and the fitted values;
//! `--out` writes the whole result as JSON (atomically). The default robot is not changed.

use std::path::{Path, PathBuf};

use dsa_sim::config::scenario::Scenario;
use dsa_sim::io::atomic::{write_atomic, Partial};
use dsa_sim::studies::unknowns::{fit_unknowns, ClaimScenarios, Unknowns, UnknownsFit};

fn scenario(dir: &Path, name: &str) -> Result<Scenario, String> {
    Scenario::from_toml_file(&dir.join(name)).map_err(|e| e.to_string())
}

fn table(fit: &UnknownsFit) -> String {
    let mut s = String::from(
        "| claim | paper | start | fitted | residual start → fitted |\n|---|---|---|---|---|\n",
    );
    for (a, b) in fit.start_claims.iter().zip(&fit.fitted_claims) {
        s.push_str(&format!(
            "| {} | {} | {:.3} | {:.3} | {:+.2} → {:+.2} |\n",
            a.name, a.paper, a.simulated, b.simulated, a.residual, b.residual
        ));
    }
    s
}

fn main() -> Result<(), String> {
    let mut max_evals = 300usize;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--max-evals" => {
                max_evals = args
                    .next()
                    .and_then(|v| v.parse().ok())
                    .filter(|n| *n >= 8)
                    .ok_or("--max-evals: an integer ≥ 8")?;
            }
            "--out" => out = Some(args.next().ok_or("--out: a path")?.into()),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let sc = ClaimScenarios {
        // The default robot with the lumped wing, whose keys the unknowns are.
        nominal: scenario(&dir, "nominal.toml")?,
        resonance: scenario(&dir, "synchronous_resonance.toml")?,
        collision: scenario(&dir, "fig4_collision_neutral.toml")?,
        damage: scenario(&dir, "fig6_damage_intact.toml")?,
    };
    let (start, total) = Unknowns::of(&sc.nominal).map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let fit = fit_unknowns(&sc, start, total, max_evals, |n, best| {
        if n % 20 == 0 {
            eprintln!("fit_unknowns: {n} evaluations, best objective {best:.4}");
        }
    });
    println!("{}", table(&fit));
    println!(
        "objective {:.4} → {:.4} in {} evaluations ({:.1} s)",
        fit.start_objective,
        fit.fitted_objective,
        fit.evaluations,
        t0.elapsed().as_secs_f64()
    );
    println!("start  {:?}", fit.start);
    println!("fitted {:?}", fit.fitted);
    if let Some(p) = out {
        let text = serde_json::to_string_pretty(&fit).map_err(|e| e.to_string())?;
        write_atomic(&p, Partial::Appended, text.as_bytes()).map_err(|e| e.to_string())?;
    }
    Ok(())
}
