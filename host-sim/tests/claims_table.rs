//! The claims-table machinery (`dsa_sim::studies::claims_table`, `make claims-table`): its
//! default-robot nominal row is the very run `dsa-sim run scenarios/nominal.toml` makes.

use std::path::Path;
use std::process::Command;

use dsa_sim::studies::claims_table::nominal;
use dsa_sim::studies::unknowns::{ClaimScenarios, Unknowns};
use dsa_sim::Scenario;

fn scenario(name: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name);
    Scenario::from_toml_file(&p).expect("scenario")
}

// Expected: the frequency and amplitude `dsa-sim run scenarios/nominal.toml --json`
// reports, computed independently by the binary; the default robot's unknowns applied to
// the nominal scenario must change nothing, so the two agree exactly (tolerance 0: the
// same deterministic run, printed by serde_json with round-trip precision).
#[test]
fn default_nominal_row_is_the_cli_run() {
    let out = Command::new(env!("CARGO_BIN_EXE_dsa-sim"))
        .args([
            "run",
            concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/nominal.toml"),
            "--json",
        ])
        .output()
        .expect("run dsa-sim");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON summary");
    let cli_f = v["frequency_hz"].as_f64().expect("frequency");
    let cli_a = v["amplitude_deg"].as_f64().expect("amplitude");

    let nominal_sc = scenario("nominal.toml");
    let sc = ClaimScenarios {
        resonance: nominal_sc.clone(),
        collision: nominal_sc.clone(),
        damage: nominal_sc.clone(),
        nominal: nominal_sc,
    };
    let (u, total) = Unknowns::of(&sc.nominal).expect("the lumped nominal robot");
    let (f, a) = nominal(&sc, &u, total).expect("nominal run");
    eprintln!("claims table {f} Hz {a}°, CLI {cli_f} Hz {cli_a}°");
    assert_eq!(f.to_bits(), cli_f.to_bits(), "{f} vs {cli_f}");
    assert_eq!(a.to_bits(), cli_a.to_bits(), "{a} vs {cli_a}");
    // And it is the paper's nominal point within tests/nominal.rs's bounds (22 ± 1 Hz,
    // 68 ± 5°), so the row is a meaningful one.
    assert!(
        (f - 22.0).abs() <= 1.0 && (a - 68.0).abs() <= 5.0,
        "{f} {a}"
    );
}
