//! `dsa-sim trials` (paper Fig. 7F–H): the JSON it prints, byte-identical for a seed and
//! for any `--threads`; `--mode` overriding `sim.mode`; one MCAP per trial with
//! `--mcap-dir`; bad input refused naming the option, with status 2 and no output.
//! Flights shortened with `--set` (0.2 s held, 0.3 s flown).

use std::process::Command;

use dsa_sim::config::params::KEY;

fn dsa_sim(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dsa-sim"))
        .args(args)
        .output()
        .expect("run dsa-sim");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn scenario() -> String {
    format!(
        "{}/../scenarios/fig7_trials_open_air.toml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// `trials SCENARIO --set (short flights) extra...`, status 0, its stdout.
fn trials(extra: &[&str]) -> String {
    let sc = scenario();
    let release = format!("{}=0.2", KEY.flight.release_s);
    let duration = format!("{}=0.3", KEY.flight.duration_s);
    let window = format!("{}=0.2", KEY.sim.analysis_window_s);
    let mut args = vec![
        "trials", &sc, "--set", &release, "--set", &duration, "--set", &window,
    ];
    args.extend_from_slice(extra);
    let (code, out, err) = dsa_sim(&args);
    assert_eq!(code, 0, "{args:?}: {err}");
    out
}

#[test]
fn json_is_reproducible_and_has_the_documented_fields() {
    let a = trials(&["--mode", "async", "--n", "3", "--seed", "5", "--json"]);
    let b = trials(&[
        "--mode",
        "async",
        "--n",
        "3",
        "--seed",
        "5",
        "--json",
        "--threads",
        "1",
    ]);
    assert_eq!(a, b, "same seed, one thread or all: byte-identical JSON");
    let v: serde_json::Value = serde_json::from_str(&a).unwrap();
    assert_eq!(v["n"], 3);
    assert_eq!(v["mode"], "async");
    assert_eq!(v["seed"], 5);
    let k = v["successes"].as_u64().unwrap();
    assert_eq!(v["success_rate"].as_f64().unwrap(), k as f64 / 3.0);
    let w = v["wilson95"].as_array().unwrap();
    assert_eq!(w.len(), 2);
    let (lo, hi) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
    assert!(0.0 <= lo && lo <= k as f64 / 3.0 && k as f64 / 3.0 <= hi && hi <= 1.0);
    let f = &v["failures"];
    let failures: u64 = ["tip_over", "sinking", "escape"]
        .iter()
        .map(|c| f[c].as_u64().unwrap())
        .sum();
    assert_eq!(k + failures, 3);
    let ts = v["trials"].as_array().unwrap();
    assert_eq!(ts.len(), 3);
    for (i, t) in ts.iter().enumerate() {
        assert_eq!(t["index"], i);
        for r in ["x_m", "y_m", "yaw_rad", "roll_rad", "pitch_rad"] {
            assert!(t["release"][r].is_f64(), "{r}");
        }
        assert!(t["outcome"].is_string());
        assert!(t["max_height_mm"].is_f64());
    }
    // The sync series of the same seed: same releases (paired), sync drive.
    let s = trials(&["--mode", "sync", "--n", "3", "--seed", "5", "--json"]);
    let y: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(y["mode"], "sync");
    for i in 0..3 {
        assert_eq!(y["trials"][i]["release"], v["trials"][i]["release"]);
    }
    assert_ne!(y["trials"], v["trials"]);
}

#[test]
fn mcap_dir_gets_one_log_per_trial() {
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    let out = trials(&[
        "--mode",
        "sync",
        "--n",
        "2",
        "--mcap-dir",
        logs.to_str().unwrap(),
    ]);
    assert!(out.contains("2 × sync"), "{out}");
    let mut names: Vec<String> = std::fs::read_dir(&logs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["trial_0000.mcap", "trial_0001.mcap"]);
    for n in &names {
        let bytes = std::fs::read(logs.join(n)).unwrap();
        // An MCAP file: magic at both ends (mcap spec), and the body pose topic inside.
        assert!(bytes.starts_with(b"\x89MCAP0\r\n") && bytes.ends_with(b"\x89MCAP0\r\n"));
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("/tf") && text.contains("/flight/body"), "{n}");
    }
}

#[test]
fn bad_input_names_the_option() {
    let sc = scenario();
    let dir = tempfile::tempdir().unwrap();
    let logs = dir.path().join("logs");
    let cases: [(&[&str], &str); 6] = [
        (
            &["--mode", "async", "--n", "0"],
            "--n = 0: must be an integer in [1, 10000]",
        ),
        (
            &["--mode", "async", "--n", "10001"],
            "--n = 10001: must be an integer in [1, 10000]",
        ),
        (
            &["--mode", "fast", "--n", "2"],
            "--mode = fast: must be one of async, sync",
        ),
        (
            &["--mode", "off", "--n", "2"],
            "--mode = off: must be one of async, sync",
        ),
        (
            &["--mode", "sync", "--n", "2", "--threads", "0"],
            "--threads = 0: must be an integer in [1, 256]",
        ),
        (
            &["--mode", "async", "--n", "201"],
            "--n = 201: must be at most 200 with --mcap-dir",
        ),
    ];
    for (extra, msg) in cases {
        let mut args = vec!["trials", sc.as_str(), "--mcap-dir", logs.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (code, out, err) = dsa_sim(&args);
        assert_eq!(code, 2, "{extra:?}");
        assert!(out.is_empty(), "{extra:?}: {out}");
        assert!(err.contains(msg), "{extra:?}: {err}");
        assert!(!logs.exists(), "{extra:?}: created the log directory");
    }
}
