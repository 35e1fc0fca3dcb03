//! The Foxglove layouts in `docs/` plot what the logs hold: every message path of each
//! layout (`/topic.field`) names a channel of a log of its kind, a field of that
//! channel's JSON Schema, and a field that carries numbers in the log's messages.
//!
//! | layout | log kind | made here by |
//! |---|---|---|
//! | `docs/foxglove-layout.json` | one wing, `/wing0/...` | `simulate` + `write_mcap` |
//! | `docs/foxglove-pair.json` | two wings, `/left` `/right` `/coupling/strings` | `simulate_pair` (crossed strings) + `write_pair_mcap` |
//! | `docs/foxglove-telemetry.json` | recorded robot, `/left` `/right` `/link/status` | a telemetry capture of both wings and a Status frame + `capture_to_mcap` |
//! | `docs/foxglove-trackway.json` | trackway, `/left` `/right` `/left/aero` `/right/aero` `/trackway/body` | `simulate_trackway` (intact dSA scenario, 0.1 s) + `write_trackway_mcap` |
//! | `docs/foxglove-flight.json` | flight, `/left` `/right` `/left/aero` `/right/aero` `/flight/body` `/tf` | `simulate_flight` (open-air dSA scenario, 0.1 s) + `write_flight_mcap` |
//!
//! The logs are short runs of the default robot; the expected paths are the layouts' own,
//! the channels and schemas the ones the writers put in the files (read back with the
//! `mcap` crate). The same logs check that every message matches its channel's schema:
//! an object with exactly the required fields, each a number or `null`, and that the
//! header carries the `dsa-wing` profile. Foxglove's own schemas (`foxglove.FrameTransform`
//! on `/tf`) are checked against their message shape instead, and a 3D panel against the
//! frames the log's transforms name.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use dsa_sim::io::mcap_out::{write_flight_mcap, write_pair_mcap, write_trackway_mcap, PROFILE};
use dsa_sim::io::telemetry_capture::capture_to_mcap;
use dsa_sim::studies::flight::{simulate_flight, Release};
use dsa_sim::studies::pair::simulate_pair;
use dsa_sim::studies::trackway::simulate_trackway;
use dsa_sim::{simulate, write_mcap, Run, RunOptions, Scenario};
use dsa_telemetry::{
    encode_into, BridgeMode, ControllerMode, FaultFlags, Frame, Sample, Status, Wing, MAX_FRAME_LEN,
};
use dsa_wing_tests::scenario;
use serde_json::Value;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// What a log offers a plot: per topic, the schema's fields and the fields that carry at
/// least one number in the messages.
#[derive(Default, Debug)]
struct Log {
    schema_fields: BTreeMap<String, BTreeSet<String>>,
    numeric_fields: BTreeMap<String, BTreeSet<String>>,
    profile: String,
    library: String,
    /// Child frames of the `foxglove.FrameTransform` messages.
    frames: BTreeSet<String>,
}

/// The fields of a channel's JSON Schema, checked to be what the writer emits: an object,
/// every property required and of type number-or-null.
fn schema_fields(topic: &str, encoding: &str, data: &[u8]) -> BTreeSet<String> {
    assert_eq!(encoding, "jsonschema", "{topic}");
    let s: Value = serde_json::from_slice(data).expect("schema is JSON");
    assert_eq!(s["type"], "object", "{topic}");
    let props = s["properties"].as_object().expect("properties");
    let required: BTreeSet<String> = s["required"]
        .as_array()
        .expect("required")
        .iter()
        .map(|v| v.as_str().expect("field name").to_string())
        .collect();
    let fields: BTreeSet<String> = props.keys().cloned().collect();
    assert_eq!(fields, required, "{topic}: every field is required");
    for (f, p) in props {
        assert_eq!(
            p["type"],
            serde_json::json!(["number", "null"]),
            "{topic}.{f}: the writer emits numbers and null"
        );
    }
    fields
}

fn read_log(path: &Path) -> Log {
    let bytes = std::fs::read(path).expect("read log");
    let mut log = Log::default();
    for rec in mcap::read::LinearReader::new(&bytes).expect("mcap") {
        if let mcap::records::Record::Header(h) = rec.expect("record") {
            log.profile = h.profile;
            log.library = h.library;
            break;
        }
    }
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    let mut transforms = BTreeSet::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("every channel has a schema");
        assert_eq!(ch.message_encoding, "json", "{}", ch.topic);
        if schema.name == "foxglove.FrameTransform" {
            transforms.insert(ch.topic.clone());
            continue;
        }
        let fields = schema_fields(&ch.topic, &schema.encoding, &schema.data);
        log.schema_fields.insert(ch.topic.clone(), fields);
    }
    for m in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = m.expect("message");
        let topic = &m.channel.topic;
        let v: Value = serde_json::from_slice(&m.data).expect("JSON body");
        if transforms.contains(topic) {
            // foxglove.FrameTransform: stamp, frames, translation (m), unit quaternion.
            for k in ["x", "y", "z"] {
                assert!(v["translation"][k].is_number(), "{topic}: translation.{k}");
            }
            let q: f64 = ["x", "y", "z", "w"]
                .iter()
                .map(|k| v["rotation"][k].as_f64().expect("rotation").powi(2))
                .sum();
            assert!((q - 1.0).abs() < 1e-9, "{topic}: |q|² = {q}");
            assert!(v["timestamp"]["sec"].is_u64() && v["timestamp"]["nsec"].is_u64());
            assert!(v["parent_frame_id"].is_string());
            log.frames
                .insert(v["child_frame_id"].as_str().expect("child").to_string());
            continue;
        }
        let obj = v.as_object().expect("an object");
        let keys: BTreeSet<String> = obj.keys().cloned().collect();
        assert_eq!(
            &keys, &log.schema_fields[topic],
            "{topic}: fields as the schema"
        );
        let numeric = log.numeric_fields.entry(topic.clone()).or_default();
        for (f, x) in obj {
            assert!(x.is_number() || x.is_null(), "{topic}.{f} = {x}");
            if x.is_number() {
                numeric.insert(f.clone());
            }
        }
    }
    log
}

/// The frames a layout's 3D panels follow (`followTf`).
fn followed_frames(file: &str) -> Vec<String> {
    let text = std::fs::read_to_string(repo().join("docs").join(file)).expect("layout");
    let layout: Value = serde_json::from_str(&text).expect("layout is JSON");
    layout["configById"]
        .as_object()
        .expect("configById")
        .iter()
        .filter(|(id, _)| id.starts_with("3D!"))
        .map(|(_, c)| c["followTf"].as_str().expect("followTf").to_string())
        .collect()
}

/// Every message path of a layout's panels, as (topic, field).
fn layout_paths(file: &str) -> Vec<(String, String)> {
    let path = repo().join("docs").join(file);
    let text = std::fs::read_to_string(&path).expect("layout file");
    let layout: Value = serde_json::from_str(&text).expect("layout is JSON");
    let panels = layout["configById"].as_object().expect("configById");

    // The layout tree places exactly the configured panels.
    fn leaves(node: &Value, out: &mut BTreeSet<String>) {
        match node {
            Value::String(id) => {
                out.insert(id.clone());
            }
            Value::Object(o) => {
                for side in ["first", "second"] {
                    leaves(&o[side], out);
                }
            }
            other => panic!("layout node {other}"),
        }
    }
    let mut placed = BTreeSet::new();
    leaves(&layout["layout"], &mut placed);
    let configured: BTreeSet<String> = panels.keys().cloned().collect();
    assert_eq!(
        placed, configured,
        "{file}: panels placed = panels configured"
    );

    // A message path is any string in a panel's config that starts with '/'; ours are
    // plain `/topic.field` (no filters or slices, which this test would have to learn).
    fn strings<'a>(v: &'a Value, out: &mut Vec<&'a str>) {
        match v {
            Value::String(s) => out.push(s),
            Value::Array(a) => a.iter().for_each(|x| strings(x, out)),
            Value::Object(o) => o.values().for_each(|x| strings(x, out)),
            _ => {}
        }
    }
    let mut paths = Vec::new();
    for (id, cfg) in panels {
        if id.starts_with("3D!") {
            // A 3D panel shows transforms (checked by `followed_frames`), no paths.
            continue;
        }
        let mut all = Vec::new();
        strings(cfg, &mut all);
        let mine: Vec<&str> = all.into_iter().filter(|s| s.starts_with('/')).collect();
        assert!(!mine.is_empty(), "{file}: panel {id} plots nothing");
        for p in mine {
            let (topic, field) = p
                .split_once('.')
                .unwrap_or_else(|| panic!("{file}: {p} is not /topic.field"));
            let plain = |s: &str| {
                !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
            };
            assert!(
                topic[1..].split('/').all(plain) && plain(field),
                "{file}: {p} is not a plain /topic.field"
            );
            paths.push((topic.to_string(), field.to_string()));
        }
    }
    paths
}

/// Every path of `file` exists in `log`, in its schema and with numbers in its messages.
fn check(file: &str, log: &Log) {
    assert_eq!(log.profile, PROFILE, "{file}: header profile");
    assert_eq!(log.profile, "dsa-wing");
    assert!(log.library.starts_with("dsa-sim "), "{}", log.library);
    let paths = layout_paths(file);
    assert!(paths.len() >= 6, "{file}: {} paths", paths.len());
    let mut missing = Vec::new();
    for (topic, field) in &paths {
        let p = format!("{topic}.{field}");
        match log.schema_fields.get(topic) {
            None => missing.push(format!("{p}: no channel {topic}")),
            Some(f) if !f.contains(field) => missing.push(format!("{p}: not in the schema")),
            Some(_) => {
                let has = log
                    .numeric_fields
                    .get(topic)
                    .is_some_and(|f| f.contains(field));
                if !has {
                    missing.push(format!("{p}: no message carries a number there"));
                }
            }
        }
    }
    assert!(missing.is_empty(), "{file}:\n  {}", missing.join("\n  "));
    for f in followed_frames(file) {
        assert!(
            log.frames.contains(&f),
            "{file}: 3D panel follows {f}, not in /tf"
        );
    }
}

fn short_run() -> Run {
    let s = scenario(|p| {
        p.sim.duration_s = 0.1;
        p.sim.analysis_window_s = 0.05;
    });
    simulate(&s).expect("run")
}

#[test]
fn single_wing_layout_plots_a_simulated_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("run.mcap");
    write_mcap(&short_run(), &path).expect("write");
    check("foxglove-layout.json", &read_log(&path));
}

#[test]
fn pair_layout_plots_a_coupled_pair_run() {
    let s = scenario(|p| {
        p.sim.duration_s = 0.1;
        p.sim.analysis_window_s = 0.05;
    });
    let run = simulate_pair(
        &s,
        &RunOptions {
            record: true,
            progress: None,
        },
    )
    .expect("pair run");
    assert!(run.summary.coupled, "the default pair has its strings");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("pair.mcap");
    write_pair_mcap(&run, &path).expect("write");
    check("foxglove-pair.json", &read_log(&path));
}

#[test]
fn telemetry_layout_plots_a_recorded_robot() {
    // One Sample frame per wing and PWM period from the simulated run, as the firmware
    // sends them, and a Status frame (the link counters) halfway.
    let run = short_run();
    let tr = &run.trace;
    let mut wire = vec![0x00];
    let mut seq = 0u16;
    let push = |wire: &mut Vec<u8>, f: Frame| {
        let mut buf = [0u8; MAX_FRAME_LEN];
        let n = encode_into(&f, &mut buf).expect("encode");
        wire.extend_from_slice(&buf[..n]);
    };
    for p in 0..tr.t.len() - 1 {
        for wing in [Wing::Left, Wing::Right] {
            let sample = Sample {
                wing,
                period_index: p as u32,
                v1_v: tr.v_terminal1[p] as f32,
                v2_v: tr.v_terminal2[p] as f32,
                omega_est_rad_s: tr.omega_est[p] as f32,
                omega_valid: tr.valid[p],
                tau_d: tr.tau_d[p] as f32,
                duty: tr.duty[p + 1] as f32,
                bridge: BridgeMode::from_code(tr.bridge_mode[p + 1]).expect("bridge code"),
                controller_mode: ControllerMode::Async,
                faults: FaultFlags::from_bits_retain(tr.fault[p]),
                supply_v: 15.0,
            };
            push(&mut wire, Frame::new(seq, sample));
            seq = seq.wrapping_add(1);
        }
        if p == 100 {
            let status = Status {
                accepted: 3,
                rejected: 1,
                last_accepted_seq: 2,
                last_reject: None,
            };
            push(&mut wire, Frame::new(seq, status));
            seq = seq.wrapping_add(1);
        }
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("recorded.mcap");
    let sum = capture_to_mcap(&wire, "layout test", 2000.0, &path).expect("convert");
    assert_eq!((sum.left.samples, sum.right.samples), (199, 199));
    assert_eq!(sum.status_frames, 1);
    check("foxglove-telemetry.json", &read_log(&path));
}

#[test]
fn trackway_layout_plots_a_trackway_run() {
    let path = repo().join("scenarios/fig6_trackway_intact_async.toml");
    let mut s = Scenario::from_toml_file(&path).expect("scenario");
    s.edit(|p| {
        p.sim.duration_s = 0.1;
        p.sim.analysis_window_s = 0.05;
    })
    .expect("a short run");
    let run = simulate_trackway(
        &s,
        &RunOptions {
            record: true,
            progress: None,
        },
    )
    .expect("trackway run");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("trackway.mcap");
    write_trackway_mcap(&run, &path).expect("write");
    check("foxglove-trackway.json", &read_log(&path));
}

#[test]
fn flight_layout_plots_a_flight() {
    let path = repo().join("scenarios/fig7_open_air_async.toml");
    let mut s = Scenario::from_toml_file(&path).expect("scenario");
    s.edit(|p| {
        p.flight.release_s = 0.05;
        p.flight.duration_s = 0.05;
        p.sim.analysis_window_s = 0.05;
    })
    .expect("a short flight");
    let run = simulate_flight(
        &s,
        &Release::default(),
        &RunOptions {
            record: true,
            progress: None,
        },
    )
    .expect("flight");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("flight.mcap");
    write_flight_mcap(&run, &path).expect("write");
    let log = read_log(&path);
    assert_eq!(
        log.frames,
        ["body".to_string()].into_iter().collect(),
        "/tf: world → body"
    );
    check("foxglove-flight.json", &log);
}

/// The single-wing layout has nothing for a two-wing or recorded log, and the other way
/// round: each log kind needs its own file (what docs/mcap.md says).
#[test]
fn layouts_are_per_log_kind() {
    let topics = |file: &str| -> BTreeSet<String> {
        layout_paths(file)
            .into_iter()
            .map(|(t, _)| t.split('/').nth(1).expect("prefix").to_string())
            .collect()
    };
    let set = |v: &[&str]| v.iter().map(|s| (*s).to_string()).collect::<BTreeSet<_>>();
    assert_eq!(topics("foxglove-layout.json"), set(&["wing0"]));
    assert_eq!(
        topics("foxglove-pair.json"),
        set(&["left", "right", "coupling"])
    );
    assert_eq!(
        topics("foxglove-telemetry.json"),
        set(&["left", "right", "link"])
    );
    assert_eq!(
        topics("foxglove-trackway.json"),
        set(&["left", "right", "trackway"])
    );
    assert_eq!(
        topics("foxglove-flight.json"),
        set(&["left", "right", "flight"])
    );
}
