//! `dsa-sim calibrate --log FILE` (issue 12 item 4): the back-EMF → speed table fitted from
//! a recorded calibration log (terminal readings and a reference speed) instead of a
//! simulated run.
//!
//! The logs are written from the simulated calibration run of the default robot with the
//! lumped wing (`wing.model = "lumped"`, the cheaper plant; the calibration is the motor's)
//! (`studies::calibrate::simulated_log`: every coast-window reading with the true speed at
//! its instant as the reference, i.e. an ideal encoder), as CSV and as MCAP; fitting them
//! must give today's simulated `dsa-sim calibrate` table. The numbers round-trip exactly
//! (shortest round-trip decimal in both formats), so the tables agree to 1e-9; a CSV
//! rounded like a real rig's (1 mV readings, 0.1 rad/s encoder speed) stays within
//! 0.3 rad/s of it at every knot (the knots move by ≤ 1 mV ≈ 0.06 rad/s at the table's
//! slope of ≈ 64 rad/s/V, the RMS residual of the fit is 0.41 rad/s over 16000 readings).
//! Bad logs are refused with exit status 2, a message naming what is missing, and no
//! output file.

use std::path::Path;
use std::process::Command;

use dsa_sim::config::params::WingModel;
use dsa_sim::config::scenario::Scenario;
use dsa_sim::studies::calibrate::{
    calibrate, calibrate_from_file, simulated_log, CalibrationLog, CalibrationOptions,
};

/// The default robot with the lumped wing.
fn lumped() -> Scenario {
    let mut s = Scenario::defaults();
    s.edit(|p| p.wing.model = WingModel::Lumped).unwrap();
    s
}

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

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() <= tol,
            "{what}: {a:?} vs {b:?} (tolerance {tol})"
        );
    }
}

#[test]
fn a_recorded_log_gives_the_simulated_calibration_table() {
    let dir = tempfile::tempdir().unwrap();
    let s = lumped();
    let opts = CalibrationOptions::default();
    let want = calibrate(&s, &opts).unwrap();
    let log = simulated_log(&s).unwrap();

    // CSV, exact numbers.
    let csv = dir.path().join("rig.csv");
    std::fs::write(&csv, log.to_csv()).unwrap();
    let got = calibrate_from_file(&s, &csv, None, &opts).unwrap();
    close(&got.volts, &want.volts, 1e-9, "CSV volts");
    close(&got.omega_rad_s, &want.omega_rad_s, 1e-9, "CSV omega");
    assert_eq!(got.samples, want.samples);

    // MCAP (`/wing0/terminals` + `/wing0/reference`), exact numbers.
    let mcap = dir.path().join("rig.mcap");
    log.write_mcap(&mcap, "wing0").unwrap();
    let got = calibrate_from_file(&s, &mcap, None, &opts).unwrap();
    close(&got.volts, &want.volts, 1e-9, "MCAP volts");
    close(&got.omega_rad_s, &want.omega_rad_s, 1e-9, "MCAP omega");

    // A rig's resolution: readings to 1 mV, the encoder to 0.1 rad/s, no time column,
    // the two terminals instead of their difference (v2 = 0).
    let mut text = String::from("v1_v,v2_v,omega_ref_rad_s\n");
    for (v, w) in log.v_diff_v.iter().zip(&log.omega_ref_rad_s) {
        text.push_str(&format!("{v:.3},0,{w:.1}\n"));
    }
    let rounded = dir.path().join("rounded.csv");
    std::fs::write(&rounded, text).unwrap();
    let got = calibrate_from_file(&s, &rounded, None, &opts).unwrap();
    close(&got.volts, &want.volts, 1e-3, "rounded volts");
    close(&got.omega_rad_s, &want.omega_rad_s, 0.3, "rounded omega");

    // The CLI prints (and writes) the same snippet as the simulated calibrate.
    let out = dir.path().join("cal.toml");
    let (code, stdout, err) = dsa_sim(&[
        "calibrate",
        "--log",
        mcap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, simulated, _) = dsa_sim(&["calibrate", "--set", "wing.model=lumped"]);
    assert_eq!(stdout, simulated);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), want.to_toml());
}

#[test]
fn bad_calibration_logs_are_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let s = lumped();
    let log = simulated_log(&s).unwrap();
    let full = log.to_csv();
    // Only the readings below 60 rad/s: the fast end of the range is missing.
    let slow = CalibrationLog {
        t_s: Vec::new(),
        v_diff_v: Vec::new(),
        omega_ref_rad_s: Vec::new(),
    };
    let slow = log
        .t_s
        .iter()
        .zip(&log.v_diff_v)
        .zip(&log.omega_ref_rad_s)
        .filter(|((_, _), w)| w.abs() < 60.0)
        .fold(slow, |mut l, ((t, v), w)| {
            l.t_s.push(*t);
            l.v_diff_v.push(*v);
            l.omega_ref_rad_s.push(*w);
            l
        });
    let mcap_bytes = {
        let p = dir.path().join("whole.mcap");
        log.write_mcap(&p, "wing0").unwrap();
        let b = std::fs::read(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        b
    };
    let no_reference = {
        // A simulator run's log: terminals but no /wing0/reference topic.
        let p = dir.path().join("run.mcap");
        let mut short = s.clone();
        short
            .edit(|q| {
                q.sim.duration_s = 0.05;
                q.sim.analysis_window_s = 0.05;
            })
            .unwrap();
        let run = dsa_sim::sim::simulate_with(
            &short,
            &dsa_sim::sim::RunOptions {
                record: true,
                progress: None,
            },
        )
        .unwrap();
        dsa_sim::write_mcap(&run, &p).unwrap();
        let b = std::fs::read(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        b
    };
    let cut_line = {
        // Cut in the middle of a line: the last record has fewer fields.
        let at = full[..full.len() / 2].rfind(',').unwrap() + 1;
        full[..at].to_string()
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        (
            "no_reference.csv",
            full.replace("omega_ref_rad_s", "speed").into_bytes(),
            "no column `omega_ref_rad_s`",
        ),
        (
            "no_reading.csv",
            full.replace("v_diff_v", "volts").into_bytes(),
            "no column `v_diff_v`",
        ),
        (
            "slow.csv",
            slow.to_csv().into_bytes(),
            "does not cover the speed range",
        ),
        ("cut.csv", cut_line.into_bytes(), "truncated?"),
        (
            "nan.csv",
            full.replacen("\n0", "\nnan", 1).into_bytes(),
            "is not a finite number",
        ),
        (
            "header_only.csv",
            b"v_diff_v,omega_ref_rad_s\n".to_vec(),
            "no usable reading",
        ),
        (
            "cut.mcap",
            mcap_bytes[..mcap_bytes.len() / 2].to_vec(),
            "not a complete MCAP file",
        ),
        (
            "run.mcap",
            no_reference,
            "no /<wing>/terminals and /<wing>/reference",
        ),
    ];
    for (name, bytes, want) in cases {
        let input = dir.path().join(name);
        std::fs::write(&input, bytes).unwrap();
        let out = dir.path().join("cal.toml");
        let (code, stdout, err) = dsa_sim(&[
            "calibrate",
            "--log",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{name}: {stdout}{err}");
        assert!(err.contains(want), "{name}: {err}");
        assert!(
            err.contains(name),
            "{name}: the message names the file: {err}"
        );
        assert!(!out.exists(), "{name}: wrote {}", out.display());
        assert!(
            !names(dir.path()).iter().any(|n| n.contains("partial")),
            "{name}: {:?}",
            names(dir.path())
        );
        std::fs::remove_file(&input).unwrap();
    }
    // The speed requirement is an option: the slow log passes at ±50 rad/s.
    let input = dir.path().join("slow.csv");
    std::fs::write(&input, slow.to_csv()).unwrap();
    let (code, _, err) = dsa_sim(&[
        "calibrate",
        "--log",
        input.to_str().unwrap(),
        "--min-speed-rad-s",
        "50",
    ]);
    assert_eq!(code, 0, "{err}");
}
