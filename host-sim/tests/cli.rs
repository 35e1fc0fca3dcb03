//! The `dsa-sim` binary: outputs, and bad input rejected with a message naming the key, the
//! value and the range, a non-zero exit status and no output file left behind (issue 3).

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

#[test]
fn unknown_key_is_rejected_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let (code, _, err) = dsa_sim(&["run", "--set", "dsa.muu=3", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown key `dsa.muu` (did you mean `dsa.mu`?)"),
        "{err}"
    );
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

// A misspelt key, in `--set` and in a scenario file, is refused with the nearest valid key:
// a key of the wrong unit, a dropped letter, a key outside any section.
#[test]
fn unknown_keys_suggest_the_nearest_key() {
    let cases = [
        ("estimator.blanking_s=20", KEY.estimator.blanking_us),
        ("sim.duraton_s=1", KEY.sim.duration_s),
        ("obstacle.angle=10", KEY.obstacle.angle_deg),
    ];
    for (kv, hint) in cases {
        let (code, out, err) = dsa_sim(&["run", "--set", kv]);
        assert_eq!(code, 2, "{kv}");
        assert!(out.is_empty(), "{kv}: {out}");
        let given = kv.split_once('=').unwrap().0;
        assert!(
            err.contains(&format!("unknown key `{given}` (did you mean `{hint}`?)")),
            "{kv}: {err}"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("typo.toml");
    std::fs::write(
        &toml,
        "[motor]
inductance_mh = 0.2
",
    )
    .unwrap();
    let (code, _, err) = dsa_sim(&["run", toml.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!(
            "unknown key `motor.inductance_mh` (did you mean `{}`?)",
            KEY.motor.inductance_uh
        )),
        "{err}"
    );
    std::fs::write(
        &toml,
        "r3_per_s = 30
",
    )
    .unwrap();
    let (code, _, err) = dsa_sim(&["run", toml.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!("did you mean `{}`?", KEY.dsa.r3_per_s)),
        "{err}"
    );
}

#[test]
fn out_of_range_value_names_key_value_and_range() {
    let (code, _, err) = dsa_sim(&["run", "--set", "dsa.mu=-1"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("dsa.mu = -1") && err.contains("[0, 10000]"),
        "{err}"
    );
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("bad.toml");
    std::fs::write(&toml, "[wing]\nstiffness_n_mm_per_deg = 12.9\n").unwrap();
    let (code, _, err) = dsa_sim(&["run", toml.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("wing.stiffness_n_mm_per_deg"), "{err}");
    assert!(err.contains(KEY.wing.stiffness_n_mm_per_rad), "hint: {err}");
}

#[test]
fn run_json_has_the_documented_fields() {
    let (code, out, err) = dsa_sim(&["run", "--duration-s", "0.6", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "frequency_hz",
        "amplitude_deg",
        "converged",
        "power",
        "mode",
        "fidelity",
        "estimator",
        "params",
    ] {
        assert!(v.get(k).is_some(), "missing {k} in {out}");
    }
    assert_eq!(v["params"][KEY.dsa.mu], 125.0);
    assert_eq!(v["fidelity"], "averaged");
    assert!(v["power"]["electrical_w"].as_f64().unwrap() > 0.0);
}

#[test]
fn sweep_stability_and_calibrate_run() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("grid.csv");
    let (code, _, err) = dsa_sim(&[
        "sweep",
        "--quiet",
        "--mu",
        "10:125:2",
        "--r3",
        "60:60:1",
        "--duration-s",
        "0.8",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].contains("mu_threshold_linear"));
    let (code, out, err) = dsa_sim(&["stability", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["unstable"], true);
    assert!(v["mu_threshold"].as_f64().unwrap() > 0.0);
    let table = dir.path().join("cal.toml");
    let (code, out, err) = dsa_sim(&[
        "calibrate",
        "--duration-s",
        "1",
        "--points",
        "7",
        "--out",
        table.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("table_volts"));
    // The fitted table is a valid scenario fragment.
    let s = dsa_sim::Scenario::from_toml_file(&table).unwrap();
    assert_eq!(
        s.params().calibration.form,
        dsa_sim::config::params::CalibrationForm::Table
    );
}

#[test]
fn bad_range_syntax_is_rejected() {
    let (code, _, err) = dsa_sim(&[
        "sweep",
        "--mu",
        "1:2",
        "--r3",
        "60",
        "--out",
        "/nonexistent/x.csv",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--mu"), "{err}");
}

// telemetry-to-mcap: a valid capture converts (summary as JSON); a missing file, a file
// with no telemetry frame and a bad --pwm-hz exit 2 naming the problem, with no output.
#[test]
fn telemetry_to_mcap_converts_and_rejects() {
    use dsa_telemetry::{
        encode_into, BridgeMode, ControllerMode, FaultFlags, Frame, Sample, Wing, MAX_FRAME_LEN,
    };
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("cap.bin");
    let mut wire = vec![0u8];
    for p in 0..40u32 {
        let s = Sample {
            wing: if p % 2 == 0 { Wing::Left } else { Wing::Right },
            period_index: p / 2,
            v1_v: 1.0,
            v2_v: 0.5,
            omega_est_rad_s: 2.0,
            omega_valid: true,
            tau_d: 0.1,
            duty: 0.3,
            bridge: BridgeMode::Forward,
            controller_mode: ControllerMode::Async,
            faults: FaultFlags::NONE,
            supply_v: 15.0,
        };
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = encode_into(&Frame::new(p as u16, s), &mut buf).unwrap();
        wire.extend_from_slice(&buf[..n]);
    }
    std::fs::write(&cap, &wire).unwrap();
    let out = dir.path().join("rec.mcap");
    let (code, stdout, err) = dsa_sim(&[
        "telemetry-to-mcap",
        cap.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["frames"], 40);
    assert_eq!(v["left"]["samples"], 20);
    assert_eq!(v["right"]["last_period"], 19);
    // 20 periods at 2 kHz; the last command is stamped at the end of period 20 (10.5 ms).
    assert!((v["duration_s"].as_f64().unwrap() - 0.0105).abs() < 1e-12);
    assert!(out.exists());

    let none = dir.path().join("none.mcap");
    let (code, _, err) = dsa_sim(&[
        "telemetry-to-mcap",
        "/nonexistent/cap.bin",
        "--out",
        none.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/cap.bin"), "{err}");
    let junk = dir.path().join("junk.bin");
    std::fs::write(&junk, b"hello world\n\0more").unwrap();
    let (code, _, err) = dsa_sim(&[
        "telemetry-to-mcap",
        junk.to_str().unwrap(),
        "--out",
        none.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no valid telemetry Sample frame"), "{err}");
    let (code, _, err) = dsa_sim(&[
        "telemetry-to-mcap",
        cap.to_str().unwrap(),
        "--out",
        none.to_str().unwrap(),
        "--pwm-hz=-5",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--pwm-hz") && err.contains("[1, 1000000]"),
        "{err}"
    );
    assert!(!none.exists());
    assert!(!dir.path().join("none.mcap.partial").exists());
}

// `--out` an existing directory: every writer exits 2 with the path in the error and
// leaves no temporary file next to it (`host-sim/src/io/atomic.rs`).
#[test]
fn output_path_that_is_a_directory_leaves_no_partial() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("taken");
    std::fs::create_dir(&out).unwrap();
    let o = out.to_str().unwrap();
    for args in [
        &[
            "sweep", "--mu", "50:150:2", "--r3", "60", "--quiet", "--out", o,
        ][..],
        &["calibrate", "--points", "4", "--out", o][..],
        &["run", "--duration-s", "0.2", "--quiet", "--out", o][..],
    ] {
        let (code, _, err) = dsa_sim(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.starts_with(&format!("error: {o}: ")), "{args:?}: {err}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, ["taken"], "{args:?} left files behind");
    }
}

// ---- issue 14: output files, broken pipes, input limits (docs/reliability.md) ----

/// The names in `dir`, sorted.
fn names(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A fifo at `p` (through mkfifo(1): the crate forbids unsafe code).
fn mkfifo(p: &std::path::Path) {
    let st = Command::new("mkfifo").arg(p).status().expect("mkfifo");
    assert!(st.success());
}

// `--out` a fifo: refused before anything runs (it used to be replaced by a regular file).
#[test]
fn out_is_fifo_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    mkfifo(&fifo);
    let f = fifo.to_str().unwrap();
    for args in [
        &["run", "--duration-s", "0.1", "--quiet", "--out", f][..],
        &["sweep", "--mu", "100", "--r3", "60", "--quiet", "--out", f][..],
        &["pair", "--duration-s", "0.1", "--out", f][..],
        &["calibrate", "--points", "4", "--out", f][..],
    ] {
        let (code, out, err) = dsa_sim(args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert_eq!(
            err.trim_end(),
            format!("error: {f}: is a fifo, not a regular file: refusing to replace it"),
            "{args:?}"
        );
        let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(
            std::os::unix::fs::FileTypeExt::is_fifo(&ft),
            "{args:?} replaced the fifo"
        );
        assert_eq!(names(dir.path()), ["fifo"], "{args:?} left files");
    }
}

// `--out` a symlink: refused; the link stays a link and its target is not created.
#[test]
fn out_is_symlink_refused() {
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("link.mcap");
    std::os::unix::fs::symlink(dir.path().join("real.mcap"), &link).unwrap();
    let (code, _, err) = dsa_sim(&[
        "run",
        "--duration-s",
        "0.1",
        "--quiet",
        "--out",
        link.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("is a symbolic link, not a regular file"),
        "{err}"
    );
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(names(dir.path()), ["link.mcap"]);
}

// `--out` a device node. As root a rename replaces /dev/full with a regular file; the test
// uses its own node (mknod, root only) so that a broken fix cannot damage /dev, then
// checks /dev/full itself.
#[test]
fn out_dev_full_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let dev = dir.path().join("full");
    let made = Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "7"])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let mut targets = vec![];
    if made {
        targets.push(dev.clone());
    } else {
        eprintln!("out_dev_full_not_replaced: mknod needs root; checking /dev/full only");
    }
    targets.push(std::path::PathBuf::from("/dev/full"));
    for t in &targets {
        let s = t.to_str().unwrap();
        let (code, _, err) = dsa_sim(&["run", "--duration-s", "0.1", "--quiet", "--out", s]);
        assert_eq!(code, 2, "{s}: {err}");
        assert!(
            err.contains(&format!("{s}: is a character device, not a regular file")),
            "{err}"
        );
        let ft = std::fs::symlink_metadata(t).unwrap().file_type();
        assert!(
            std::os::unix::fs::FileTypeExt::is_char_device(&ft),
            "{s} was replaced"
        );
        assert!(!std::path::Path::new(&format!("{s}.partial")).exists());
    }
}

// `--out` the input file (the scenario, the capture, or a hard link to either): refused,
// the input unchanged.
#[test]
fn out_is_input_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("s.toml");
    let text = "[dsa]\nmu = 100\n";
    std::fs::write(&sc, text).unwrap();
    let hard = dir.path().join("hard.toml");
    std::fs::hard_link(&sc, &hard).unwrap();
    let s = sc.to_str().unwrap();
    for (args, named) in [
        (vec!["calibrate", s, "--points", "4", "--out", s], s),
        (
            vec![
                "run",
                s,
                "--duration-s",
                "0.1",
                "--quiet",
                "--out",
                hard.to_str().unwrap(),
            ],
            hard.to_str().unwrap(),
        ),
        (
            vec![
                "sweep", s, "--mu", "100", "--r3", "60", "--quiet", "--out", s,
            ],
            s,
        ),
        (vec!["telemetry-to-mcap", s, "--out", s], s),
    ] {
        let (code, _, err) = dsa_sim(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(
            err.trim_end(),
            format!("error: {named}: is an input file: refusing to overwrite it"),
            "{args:?}"
        );
        assert_eq!(std::fs::read_to_string(&sc).unwrap(), text, "{args:?}");
    }
    // `calibrate --out cal.toml` writes through `cal.partial`: an input of that name too.
    let cal_in = dir.path().join("cal.partial");
    std::fs::write(&cal_in, text).unwrap();
    let cal = dir.path().join("cal.toml");
    let (code, _, err) = dsa_sim(&[
        "calibrate",
        cal_in.to_str().unwrap(),
        "--points",
        "4",
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is an input file"), "{err}");
    assert_eq!(std::fs::read_to_string(&cal_in).unwrap(), text);
}

// A write that fails part way (a full disk; here the file size limit of `ulimit -f`, with
// SIGXFSZ ignored so that write(2) returns EFBIG): exit 2, the message names the output
// file and the OS error (it was "MCAP: I/O error from writing, or reading a compression
// stream" for the MCAP writers), and no temporary file is left.
#[test]
fn out_write_failure_names_path_and_errno() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_dsa-sim");
    for (args, out) in [
        ("run --duration-s 1 --quiet --out x.mcap", "x.mcap"),
        ("pair --duration-s 0.5 --out p.mcap", "p.mcap"),
        (
            "sweep --mu 50:150:40 --r3 60 --duration-s 0.1 --quiet --out g.csv",
            "g.csv",
        ),
    ] {
        let res = Command::new("sh")
            .current_dir(dir.path())
            .arg("-c")
            .arg(format!("trap '' XFSZ; ulimit -f 4; exec {bin} {args}"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(res.status.code(), Some(2), "{args}: {err}");
        assert_eq!(
            err.trim_end(),
            format!("error: {out}: File too large (os error 27)"),
            "{args}"
        );
        assert!(
            names(dir.path()).is_empty(),
            "{args} left {:?}",
            names(dir.path())
        );
    }
}

/// Runs `dsa-sim args` with its standard output a pipe whose reader is closed before the
/// program writes: every write fails with EPIPE. Returns (status, stderr).
fn with_closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dsa-sim"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

// Standard output closed by its reader: the program stops quietly with status 0 (it
// panicked with status 101). Deterministic: the pipe is closed before the first write;
// each case five times.
#[test]
fn broken_pipe_json_exits_quietly() {
    for args in [
        &["run", "--quiet", "--json", "--duration-s", "0.2"][..],
        &["run", "--quiet", "--duration-s", "0.2"][..],
        &["stability", "--json"][..],
        &["stability"][..],
        &["keys"][..],
    ] {
        for _ in 0..5 {
            let (code, err) = with_closed_stdout(args);
            assert_eq!(code, Some(0), "{args:?}: {err}");
            assert!(err.is_empty(), "{args:?}: {err}");
        }
    }
}

// The issue's own commands through a real pipe to `head -c` (the race that made it fail
// 7 of 20 times), ten times each: the pipeline's status (pipefail) is 0 and nothing is
// printed on standard error.
#[test]
fn broken_pipe_head_c_exits_quietly() {
    let bin = env!("CARGO_BIN_EXE_dsa-sim");
    for (cmd, bytes) in [
        ("run --quiet --json --duration-s 0.2", 100),
        ("stability --json", 10),
        ("keys", 10),
    ] {
        for _ in 0..10 {
            let res = Command::new("bash")
                .arg("-c")
                .arg(format!(
                    "set -o pipefail; {bin} {cmd} | head -c {bytes} > /dev/null"
                ))
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&res.stderr);
            assert_eq!(res.status.code(), Some(0), "{cmd}: {err}");
            assert!(err.is_empty(), "{cmd}: {err}");
        }
    }
}

// Standard output that fails otherwise (a full device) is an error naming stdout.
#[test]
fn stdout_full_is_an_error() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_dsa-sim"))
        .args(["stability", "--json"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(
        err.trim_end(),
        "error: stdout: No space left on device (os error 28)"
    );
}

// `dsa-sim run /dev/zero` read without end (4.2 GB); now refused after 1 MiB, fast.
#[test]
fn scenario_dev_zero_refused() {
    let t0 = std::time::Instant::now();
    let (code, _, err) = dsa_sim(&["run", "/dev/zero"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim_end(),
        "error: /dev/zero: larger than 1 MiB (1048576 bytes), the limit of a scenario file"
    );
    assert!(t0.elapsed().as_secs_f64() < 10.0, "{:?}", t0.elapsed());
}

// A regular scenario file over 1 MiB is refused from its size.
#[test]
fn scenario_over_limit_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("big.toml");
    let mut text = "# padding\n".repeat((1 << 20) / 10 + 1);
    text.push_str("[dsa]\nmu = 100\n");
    std::fs::write(&p, text).unwrap();
    let (code, _, err) = dsa_sim(&["stability", p.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("larger than 1 MiB (1048576 bytes), the limit of a scenario file"),
        "{err}"
    );
}

// `telemetry-to-mcap /dev/zero` reached 3.5 GB in 5 s; now refused after 256 MiB.
#[test]
fn capture_dev_zero_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("z.mcap");
    let t0 = std::time::Instant::now();
    let (code, _, err) = dsa_sim(&[
        "telemetry-to-mcap",
        "/dev/zero",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim_end(),
        "error: /dev/zero: larger than 256 MiB (268435456 bytes), the limit of a telemetry capture"
    );
    assert!(t0.elapsed().as_secs_f64() < 30.0, "{:?}", t0.elapsed());
    assert!(names(dir.path()).is_empty());
}

// ---- issue 13: CSV on stdout, prose on stderr, one boolean convention, keys --json,
// completions ----

/// `dsa_sim` run in `dir` (so a file named `-` would land there).
fn dsa_sim_in(dir: &std::path::Path, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dsa-sim"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run dsa-sim");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const COLLISIONS: &[&str] = &[
    "collisions",
    "--angles-deg",
    "22.5",
    "--duration-s",
    "0.8",
    "--set",
    "sim.analysis_window_s=0.3",
];
const DAMAGE: &[&str] = &["damage", "--cuts", "0,0.5", "--duration-s", "0.6"];
const RATIOS: &[&str] = &["inertia-ratio", "--ratios", "1", "--duration-s", "0.5"];
const SWEEP: &[&str] = &[
    "sweep",
    "--quiet",
    "--mu",
    "10:125:2",
    "--r3",
    "60",
    "--duration-s",
    "0.6",
];

fn with(base: &[&'static str], extra: &[&'static str]) -> Vec<&'static str> {
    base.iter().chain(extra).copied().collect()
}

// No `--out`: the CSV alone on stdout (its header first, one line per row), the summary
// line on stderr; nothing written in the working directory.
#[test]
fn csv_without_out_is_stdout_alone_and_prose_on_stderr() {
    let cases: [(&[&str], &str, &str); 4] = [
        (COLLISIONS, "angle_deg,mode,", "unobstructed dSA "),
        (DAMAGE, "cut_fraction,inertia_g_mm2,", "intact dSA "),
        (RATIOS, "inertia_ratio,i1_g_mm2,", ""),
        (SWEEP, "mu,r3_per_s,", " points in "),
    ];
    for (args, header, prose) in cases {
        let dir = tempfile::tempdir().unwrap();
        let (code, out, err) = dsa_sim_in(dir.path(), args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert!(out.starts_with(header), "{args:?}: {out}");
        assert!(
            !out.contains("Hz,") && !out.contains("°"),
            "{args:?}: {out}"
        );
        let cols = out.lines().next().unwrap().split(',').count();
        assert!(out.lines().all(|l| l.split(',').count() == cols), "{out}");
        assert!(err.contains(prose), "{args:?}: {err}");
        assert_eq!(names(dir.path()), Vec::<String>::new(), "{args:?}");
    }
}

// `--out -` is standard output, not a file named `-`: the same bytes as no `--out`.
#[test]
fn csv_out_dash_is_stdout_not_a_file() {
    for args in [COLLISIONS, DAMAGE, RATIOS, SWEEP] {
        let dir = tempfile::tempdir().unwrap();
        let (code, dash, err) = dsa_sim_in(dir.path(), &with(args, &["--out", "-"]));
        assert_eq!(code, 0, "{args:?}: {err}");
        let (_, none, _) = dsa_sim_in(dir.path(), args);
        assert_eq!(dash, none, "{args:?}");
        assert!(!dir.path().join("-").exists(), "{args:?}");
        assert_eq!(names(dir.path()), Vec::<String>::new(), "{args:?}");
    }
}

// `--out FILE`: the CSV in the file (the bytes stdout would have had), stdout empty, the
// summary on stderr.
#[test]
fn csv_out_file_leaves_stdout_empty() {
    for args in [COLLISIONS, DAMAGE, RATIOS, SWEEP] {
        let dir = tempfile::tempdir().unwrap();
        let (code, out, err) = dsa_sim_in(dir.path(), &with(args, &["--out", "t.csv"]));
        assert_eq!(code, 0, "{args:?}: {err}");
        assert_eq!(out, "", "{args:?}");
        let (_, stdout_csv, _) = dsa_sim_in(dir.path(), args);
        let file = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
        assert_eq!(file, stdout_csv, "{args:?}");
        assert_eq!(names(dir.path()), vec!["t.csv".to_string()], "{args:?}");
    }
}

// Every boolean column of every study's CSV is `true`/`false` (docs/mcap.md).
#[test]
fn csv_booleans_are_true_false_in_every_study() {
    let cases: [(&[&str], &[&str]); 3] = [
        (SWEEP, &["converged", "oscillating"]),
        (COLLISIONS, &["stopped"]),
        (DAMAGE, &["dsa_at_stop", "sync_at_stop"]),
    ];
    for (args, bools) in cases {
        let (code, out, err) = dsa_sim(args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let mut lines = out.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert!(!rows.is_empty());
        for b in bools {
            let i = header.iter().position(|h| h == b).expect(b);
            for r in &rows {
                assert!(r[i] == "true" || r[i] == "false", "{b} = {} in {out}", r[i]);
            }
        }
    }
}

// `keys --json`: one object per key of `KEYS`, in order, with the structured kind and
// range, the unit from the name, the default, the SI factor, the doc and the text `keys`
// prints.
#[test]
fn keys_json_lists_every_key_with_structured_fields() {
    use dsa_sim::config::params::KEYS;
    let (code, out, err) = dsa_sim(&["keys", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let list = v.as_array().unwrap();
    let names: Vec<&str> = list.iter().map(|k| k["key"].as_str().unwrap()).collect();
    let want: Vec<&str> = KEYS.iter().map(|k| k.key).collect();
    assert_eq!(names, want);
    let (_, text, _) = dsa_sim(&["keys"]);
    for (k, spec) in list.iter().zip(KEYS) {
        for f in [
            "unit", "kind", "range", "choices", "default", "si_scale", "doc", "accepted",
        ] {
            assert!(k.get(f).is_some(), "{}: no {f}", spec.key);
        }
        assert_eq!(k["doc"], spec.doc);
        assert_eq!(k["si_scale"].as_f64().unwrap(), spec.scale.to_si);
        let accepted = k["accepted"].as_str().unwrap();
        assert!(text.contains(accepted), "{}: {accepted}", spec.key);
    }
    let by = |name: &str| list.iter().find(|k| k["key"] == name).unwrap();
    let mu = by(KEY.dsa.mu);
    assert_eq!(mu["kind"], "real");
    assert_eq!(mu["default"], 125.0);
    assert_eq!(mu["range"]["min"], 0.0);
    assert_eq!(mu["range"]["max"], 10000.0);
    assert_eq!(mu["range"]["min_inclusive"], true);
    let l = by(KEY.motor.inductance_uh);
    assert_eq!(l["unit"], "µH");
    assert_eq!(l["si_scale"], 1e-6);
    assert_eq!(by(KEY.dsa.r3_per_s)["unit"], "1/s");
    let fid = by(KEY.sim.fidelity);
    assert_eq!(fid["kind"], "choice");
    assert_eq!(fid["range"], serde_json::Value::Null);
    let choices: Vec<&str> = fid["choices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert!(choices.contains(&"averaged") && choices.contains(&"switching"));
    let bits = by(KEY.adc.bits);
    assert_eq!(bits["kind"], "integer");
    assert!(bits["default"].is_u64(), "{bits}");
    // An open lower bound is marked as such.
    assert!(list
        .iter()
        .any(|k| k["kind"] == "real" && k["range"]["min_inclusive"] == false));
}

// `completions bash` is a script naming every subcommand; every listed shell works; an
// unknown shell is refused.
#[test]
fn completions_bash_mentions_every_subcommand() {
    let (code, out, err) = dsa_sim(&["completions", "bash"]);
    assert_eq!(code, 0, "{err}");
    let (_, help, _) = dsa_sim(&["--help"]);
    let subs: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|s| *s != "help")
        .collect();
    assert!(subs.len() >= 13, "{subs:?}");
    for s in [
        "run",
        "sweep",
        "stability",
        "calibrate",
        "collisions",
        "pair",
        "inertia-ratio",
        "damage",
        "telemetry-to-mcap",
        "identify",
        "tune",
        "keys",
        "completions",
    ] {
        assert!(subs.contains(&s), "{s} not in --help");
    }
    for s in &subs {
        assert!(out.contains(s), "completions bash: no {s}");
    }
    assert!(out.contains("dsa-sim"));
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        let (code, out, err) = dsa_sim(&["completions", shell]);
        assert_eq!(code, 0, "{shell}: {err}");
        assert!(out.contains("inertia-ratio"), "{shell}");
    }
    let (code, _, _) = dsa_sim(&["completions", "tcsh"]);
    assert_ne!(code, 0);
}

// The lumped wing's inertia and drag on the default blade-element wing would be ignored:
// refused, naming the three keys, with nothing written; with `wing.model = lumped` the same
// inertia is taken, and it lowers the frequency (more inertia on the same spring and drive).
#[test]
fn lumped_keys_on_the_blade_element_wing_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let inertia = format!("{}=900", KEY.wing.inertia_g_mm2);
    let (code, _, err) = dsa_sim(&["run", "--set", &inertia, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    for k in [
        KEY.wing.model,
        KEY.wing.inertia_g_mm2,
        KEY.wing.drag_n_mm_s2_per_rad2,
    ] {
        assert!(err.contains(k), "{k} not named: {err}");
    }
    assert!(!out.exists());
    let lumped = format!("{}=lumped", KEY.wing.model);
    let freq = |extra: &[&str]| {
        let mut a = vec!["run", "--duration-s", "1", "--set", &lumped];
        a.extend_from_slice(extra);
        let (code, stdout, err) = dsa_sim(&a);
        assert_eq!(code, 0, "{err}");
        let line = stdout
            .lines()
            .find(|l| l.starts_with("frequency"))
            .unwrap()
            .to_string();
        line.split_whitespace()
            .nth(1)
            .unwrap()
            .parse::<f64>()
            .unwrap()
    };
    let (f600, f900) = (freq(&[]), freq(&["--set", &inertia]));
    assert!(
        f900 < f600,
        "{f900} Hz with 900 g·mm² against {f600} Hz with 600"
    );
}
