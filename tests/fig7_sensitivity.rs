//! Issue 11 item 4: the machinery of the Fig. 7 sensitivity table
//! (`dsa_sim::studies::fig7_sensitivity`, `make freeflight-sensitivity`, docs/freeflight.md
//! "Sensitivity (cage)"): both drives fly the same releases, the default row is the base
//! scenario, κ reaches the dSA drive only, and the Markdown table and its JSON twin say
//! the same. The flights are shortened (0.2 s held, 0.3 s of flight, n = 2) and the
//! Fig. 4 runs too (1.4 s, obstacle at 1 s): bookkeeping, not physics.

use dsa_sim::config::params::KEY;
use dsa_sim::studies::fig7_sensitivity::{
    run_sensitivity, Factor, SensitivityOptions, SensitivityReport, Variation,
};
use dsa_sim::Scenario;

fn load(name: &str) -> Scenario {
    let path = format!("{}/../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_toml_file(std::path::Path::new(&path)).expect("scenario")
}

fn cage() -> Scenario {
    let mut s = load("fig7_trials_cage.toml");
    s.edit(|p| {
        p.flight.release_s = 0.2;
        p.flight.duration_s = 0.3;
        p.sim.analysis_window_s = 0.2;
        p.sim.seed = 3;
    })
    .expect("short flights");
    s
}

fn fig4() -> Scenario {
    let mut s = load("fig4_collision_22deg.toml");
    s.edit(|p| {
        p.sim.duration_s = 1.4;
        p.sim.analysis_window_s = 0.3;
    })
    .expect("short Fig. 4 runs");
    s
}

/// `k/n [lo, hi %]` from the JSON's numbers, formatted here (not by the library).
fn success_cell(d: &serde_json::Value) -> String {
    let s = &d["series"];
    format!(
        "{}/{} [{:.1}, {:.1} %]",
        s["successes"].as_u64().unwrap(),
        s["n"].as_u64().unwrap(),
        100.0 * s["wilson95"][0].as_f64().unwrap(),
        100.0 * s["wilson95"][1].as_f64().unwrap()
    )
}

#[test]
fn paired_rows_default_once_and_markdown_agrees_with_json() {
    let (base, f4) = (cage(), fig4());
    let vars = [Variation {
        factor: Factor::Kappa,
        value: Some(0.8),
    }];
    let report = run_sensitivity(
        &base,
        &vars,
        &SensitivityOptions {
            n: 2,
            fig4: Some(&f4),
            on_row: None,
        },
    )
    .expect("sensitivity");
    // The base's κ = 0.5 is added as the default row and sorted before 0.8.
    assert_eq!(report.rows.len(), 2);
    let (def, k8) = (&report.rows[0], &report.rows[1]);
    assert!(def.is_default && !k8.is_default);
    assert_eq!(def.variation.value, Some(0.5));
    assert!(def.value.ends_with("(default)"));
    for r in &report.rows {
        // Pairing: trial i has the same release and noise seed under both drives.
        let (a, s) = (&r.dsa.series, &r.sync.series);
        assert_eq!((a.n, s.n, a.mode, s.mode), (2, 2, "async", "sync"));
        for (x, y) in a.trials.iter().zip(&s.trials) {
            assert_eq!(
                (x.index, x.noise_seed, x.release),
                (y.index, y.noise_seed, y.release)
            );
        }
        // Every trial is a success or one failure cause.
        for d in [a, s] {
            let f = d.failures;
            assert_eq!(d.successes + f.tip_over + f.sinking + f.escape, d.n);
        }
        // The Fig. 4 ratio of a κ row: positive and finite (the synchronous wing strikes
        // the obstacle at 22.5°, the dSA wing too: docs/physics.md §9).
        let ratio = r.fig4_force_ratio.expect("κ row has a Fig. 4 ratio");
        assert!(ratio.is_finite() && ratio > 0.0, "{ratio}");
    }
    // κ is a dSA gain: the synchronous flights are bit for bit the same in both rows.
    assert_eq!(def.sync.series.trials, k8.sync.series.trials);
    // The default row's releases are the base scenario's own trials (same seed).
    assert_eq!(def.dsa.series.seed, 3);

    // Written atomically; the files read back as what the report renders.
    let dir = tempfile::tempdir().unwrap();
    let (md, js) = (dir.path().join("t.md"), dir.path().join("t.json"));
    report.write(&md, &js).unwrap();
    let md_text = std::fs::read_to_string(&md).unwrap();
    assert_eq!(md_text, report.to_markdown());
    assert!(!dir.path().join("t.md.partial").exists());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();

    // Markdown against JSON, row by row: the table's rows are the JSON's, and each
    // success cell is what the JSON's counts and interval give.
    let table: Vec<Vec<String>> = md_text
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| parameter"))
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(table.len(), rows.len());
    assert_eq!(table[0].len(), SensitivityReport::COLUMNS.len());
    for (cells, r) in table.iter().zip(rows) {
        assert_eq!(cells[0], r["parameter"].as_str().unwrap());
        assert!(cells[0].contains(KEY.dsa.kappa));
        assert_eq!(cells[1], r["value"].as_str().unwrap());
        assert_eq!(cells[2], success_cell(&r["dsa"]));
        assert_eq!(cells[3], success_cell(&r["sync"]));
        let ratio = r["fig4_force_ratio"].as_f64().unwrap();
        assert_eq!(cells[10], format!("{ratio:.2}"));
    }
}

#[test]
fn bad_settings_are_refused_before_any_flight() {
    let base = cage();
    let opts = |n| SensitivityOptions {
        n,
        fig4: None,
        on_row: None,
    };
    let e = run_sensitivity(&base, &[], &opts(0))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("--n = 0"), "{e}");
    let open_friction = Variation {
        factor: Factor::Friction,
        value: None,
    };
    let e = run_sensitivity(&base, &[open_friction], &opts(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("open air"), "{e}");
    let out_of_range = Variation {
        factor: Factor::SparDiameter,
        value: Some(-1.0),
    };
    let e = run_sensitivity(&base, &[out_of_range], &opts(1))
        .unwrap_err()
        .to_string();
    assert!(e.contains(KEY.cage.spar_diameter_mm), "{e}");
}
