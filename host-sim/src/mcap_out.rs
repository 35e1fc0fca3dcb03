//! MCAP logs that Foxglove opens and plots without plugins.
//!
//! JSON messages with a JSON Schema per channel, zstd-compressed chunks, one topic per
//! signal group per wing, one scalar field per signal (so every signal plots as its own
//! series), log and publish time = simulated time in ns from the run start, and the
//! scenario (every key) plus the run summary as MCAP metadata records. Topics and fields
//! are listed in `docs/mcap.md` and in [`TOPICS`].
//!
//! The file is written to `<path>.partial` and renamed to `<path>` only after the summary
//! section is complete, so a file at `<path>` is always a finished log.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};

use crate::error::SimError;
use crate::scenario::Value;
use crate::sim::Run;
use crate::units::to_deg;

/// Wing name used in topic names (one wing per run for now).
pub const WING: &str = "wing0";

/// `(topic suffix, fields)` of every channel; each field is a JSON number.
pub const TOPICS: &[(&str, &[&str])] = &[
    (
        "state",
        &["phi_deg", "phi_dot_deg_s", "phi_rad", "phi_dot_rad_s"],
    ),
    (
        "terminals",
        &["v1_v", "v2_v", "v_diff_v", "omega_true_rad_s"],
    ),
    (
        "estimate",
        &[
            "omega_est_rad_s",
            "valid",
            "omega_true_rad_s",
            "error_rad_s",
        ],
    ),
    ("dsa", &["tau_d", "u"]),
    ("drive", &["duty", "bridge_mode", "fault"]),
    ("motor", &["current_a", "current_end_a", "torque_n_mm"]),
];

fn schema(name: &str, fields: &[&str]) -> String {
    let props: Vec<String> = fields
        .iter()
        .map(|f| format!("\"{f}\":{{\"type\":\"number\"}}"))
        .collect();
    format!(
        "{{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"title\":\"{name}\",\"type\":\"object\",\"properties\":{{{}}},\"required\":[{}]}}",
        props.join(","),
        fields
            .iter()
            .map(|f| format!("\"{f}\""))
            .collect::<Vec<_>>()
            .join(",")
    )
}

fn num(x: f64) -> String {
    if x.is_finite() {
        let s = format!("{x}");
        s
    } else {
        // JSON has no NaN; Foxglove treats null as a gap.
        "null".to_string()
    }
}

fn message(fields: &[&str], values: &[f64]) -> String {
    let mut s = String::with_capacity(24 * fields.len());
    s.push('{');
    for (i, (f, v)) in fields.iter().zip(values).enumerate() {
        if i > 0 {
            s.push(',');
        }
        s.push('"');
        s.push_str(f);
        s.push_str("\":");
        s.push_str(&num(*v));
    }
    s.push('}');
    s
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

fn mcap_err(e: mcap::McapError) -> SimError {
    SimError::Mcap(e.to_string())
}

/// Counts of messages per topic that [`write_mcap`] writes for a run.
#[must_use]
pub fn expected_counts(run: &Run) -> BTreeMap<String, usize> {
    let per_period = run.trace.t.len();
    TOPICS
        .iter()
        .map(|(t, _)| {
            let n = if *t == "terminals" {
                run.samples.t.len()
            } else {
                per_period
            };
            (format!("/{WING}/{t}"), n)
        })
        .collect()
}

/// Writes a run's traces as MCAP to `path` (via `<path>.partial` and a rename).
pub fn write_mcap(run: &Run, path: &Path) -> Result<(), SimError> {
    let tmp: PathBuf = {
        let mut s = path.as_os_str().to_owned();
        s.push(".partial");
        PathBuf::from(s)
    };
    let result = write_to(run, &tmp);
    match result {
        Ok(()) => std::fs::rename(&tmp, path).map_err(|e| SimError::Io {
            path: path.display().to_string(),
            source: e,
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

fn write_to(run: &Run, path: &Path) -> Result<(), SimError> {
    let io = |e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        source: e,
    };
    let file = File::create(path).map_err(io)?;
    let opts = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .chunk_size(Some(1 << 20))
        .profile("")
        .library(concat!("dsa-sim ", env!("CARGO_PKG_VERSION")));
    let mut w = opts.create(BufWriter::new(file)).map_err(mcap_err)?;

    let mut channels = BTreeMap::new();
    for (topic, fields) in TOPICS {
        let name = format!("dsa_wing.{topic}");
        let sid = w
            .add_schema(&name, "jsonschema", schema(&name, fields).as_bytes())
            .map_err(mcap_err)?;
        let mut meta = BTreeMap::new();
        meta.insert("wing".to_string(), WING.to_string());
        let cid = w
            .add_channel(sid, &format!("/{WING}/{topic}"), "json", &meta)
            .map_err(mcap_err)?;
        channels.insert(*topic, (cid, *fields));
    }

    // Scenario and summary as metadata.
    let mut scenario = BTreeMap::new();
    for (k, v) in run.scenario.values() {
        let text = match v {
            Value::Text(t) => t.clone(),
            other => other.to_string(),
        };
        scenario.insert((*k).to_string(), text);
    }
    w.write_metadata(&Metadata {
        name: "scenario".into(),
        metadata: scenario,
    })
    .map_err(mcap_err)?;
    let summary = serde_json::to_string(&run.summary).map_err(|e| SimError::Mcap(e.to_string()))?;
    let mut sm = BTreeMap::new();
    sm.insert("summary_json".to_string(), summary);
    sm.insert("scenario_toml".to_string(), run.scenario.to_toml());
    w.write_metadata(&Metadata {
        name: "run".into(),
        metadata: sm,
    })
    .map_err(mcap_err)?;

    let kt_n_mm = run.scenario.get_f64("motor.kt_n_mm_per_a");
    let tr = &run.trace;
    let sa = &run.samples;
    let mut seq = 0u32;
    let mut put = |w: &mut mcap::Writer<BufWriter<File>>,
                   topic: &str,
                   t: f64,
                   values: &[f64]|
     -> Result<(), SimError> {
        let (cid, fields) = channels[topic];
        let body = message(fields, values);
        seq = seq.wrapping_add(1);
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: cid,
                sequence: seq,
                log_time: ns(t),
                publish_time: ns(t),
            },
            body.as_bytes(),
        )
        .map_err(mcap_err)
    };
    // Interleave in time order: samples of period k precede its tick at t[k].
    let mut j = 0;
    for k in 0..tr.t.len() {
        while j < sa.t.len() && sa.t[j] <= tr.t[k] {
            let d = sa.v1[j] - sa.v2[j];
            put(
                &mut w,
                "terminals",
                sa.t[j],
                &[sa.v1[j], sa.v2[j], d, sa.omega_true[j]],
            )?;
            j += 1;
        }
        let t = tr.t[k];
        put(
            &mut w,
            "state",
            t,
            &[
                to_deg(tr.phi[k]),
                to_deg(tr.phi_dot[k]),
                tr.phi[k],
                tr.phi_dot[k],
            ],
        )?;
        put(
            &mut w,
            "estimate",
            t,
            &[
                tr.omega_est[k],
                f64::from(u8::from(tr.valid[k])),
                tr.phi_dot[k],
                tr.omega_est[k] - tr.phi_dot[k],
            ],
        )?;
        put(&mut w, "dsa", t, &[tr.tau_d[k], tr.u[k]])?;
        put(
            &mut w,
            "drive",
            t,
            &[
                tr.duty[k],
                f64::from(tr.bridge_mode[k]),
                f64::from(tr.fault[k]),
            ],
        )?;
        put(
            &mut w,
            "motor",
            t,
            &[tr.current[k], tr.current_end[k], kt_n_mm * tr.current[k]],
        )?;
    }
    while j < sa.t.len() {
        let d = sa.v1[j] - sa.v2[j];
        put(
            &mut w,
            "terminals",
            sa.t[j],
            &[sa.v1[j], sa.v2[j], d, sa.omega_true[j]],
        )?;
        j += 1;
    }
    w.finish().map_err(mcap_err)?;
    Ok(())
}
