//! The Fig. 7 sensitivity table (issue 11 item 4; docs/freeflight.md "Sensitivity (cage)"):
//! paired cage trials of both drives for one-at-a-time variations about the default robot,
//! written atomically to `out/freeflight-sensitivity.md` and `.json`.
//!
//! `cargo run --release -p dsa-sim --example fig7_sensitivity -- [--n 100] [--seed 1]
//! [--scenario scenarios/fig7_trials_cage.toml] [--fig4 scenarios/fig4_collision_22deg.toml]
//! [--out out/freeflight-sensitivity]` (`make freeflight-sensitivity`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use dsa_sim::io::limits::check_trials;
use dsa_sim::studies::fig7_sensitivity::{
    default_variations, run_sensitivity, Row, SensitivityOptions,
};
use dsa_sim::{Scenario, SimError};

fn value<'a>(args: &'a [String], i: usize, name: &str) -> Result<&'a str, SimError> {
    args.get(i + 1)
        .map(String::as_str)
        .ok_or_else(|| SimError::Request(format!("{name} needs a value")))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut n, mut seed) = (100_u64, 1_u64);
    let mut scenario = PathBuf::from("scenarios/fig7_trials_cage.toml");
    let mut fig4 = PathBuf::from("scenarios/fig4_collision_22deg.toml");
    let mut out = PathBuf::from("out/freeflight-sensitivity");
    let mut i = 0;
    while i < args.len() {
        let a = args[i].as_str();
        let v = value(&args, i, a)?;
        match a {
            "--n" => {
                n = v
                    .parse()
                    .map_err(|_| SimError::invalid("--n", v, "must be an integer in [1, 10000]"))?;
                check_trials("--n", n)?;
            }
            "--seed" => {
                seed = v.parse().map_err(|_| {
                    SimError::invalid("--seed", v, "must be a non-negative integer")
                })?;
            }
            "--scenario" => scenario = v.into(),
            "--fig4" => fig4 = v.into(),
            "--out" => out = v.into(),
            other => {
                return Err(SimError::Request(format!(
                    "unknown option {other} (--n, --seed, --scenario, --fig4, --out)"
                ))
                .into())
            }
        }
        i += 2;
    }
    let mut base = Scenario::from_toml_file(&scenario)?;
    base.edit(|p| p.sim.seed = seed)?;
    let f4 = Scenario::from_toml_file(&fig4)?;
    let start = Instant::now();
    let on_row = |r: &Row| {
        eprintln!(
            "[{:6.1} s] {} = {}: dSA {}, sync {}",
            start.elapsed().as_secs_f64(),
            r.parameter,
            r.value,
            r.dsa.success_cell(),
            r.sync.success_cell()
        );
    };
    let report = run_sensitivity(
        &base,
        &default_variations(),
        &SensitivityOptions {
            n,
            fig4: Some(&f4),
            on_row: Some(&on_row),
        },
    )?;
    let md = out.with_extension("md");
    let json = out.with_extension("json");
    if let Some(dir) = md.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    report.write(&md, &json)?;
    print!("{}", report.to_markdown());
    eprintln!(
        "wrote {} and {} ({} rows, n = {n}, {:.0} s wall)",
        show(&md),
        show(&json),
        report.rows.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn show(p: &Path) -> String {
    p.display().to_string()
}
