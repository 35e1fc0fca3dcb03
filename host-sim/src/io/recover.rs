//! Recovering a `.partial` MCAP file — what a `dsa-sim` run killed while writing its log
//! leaves (`docs/mcap.md`, "What survives a killed run") — into a complete, indexed MCAP
//! file (`dsa-sim recover IN.partial --out OUT.mcap`).
//!
//! The writer streams zstd chunks of about 1 MiB of messages; the summary section and the
//! footer come last, so a killed run leaves a file that ends inside a record. What
//! survives:
//! - every **whole top-level record** before the cut: the header, the whole chunks (each
//!   chunk's CRC is checked; its schemas, channels and messages are kept), and the
//!   metadata records written before the cut;
//! - nothing of the record the cut falls in (a chunk is compressed as a whole: a partial
//!   chunk cannot be read), nor any message index, statistics or summary record (they are
//!   rebuilt).
//!
//! The messages written are exactly the first messages of the original, in file order,
//! on the same channel ids, schemas, topics and times; a metadata record `recovered`
//! (`source`, `bytes_read`, `bytes_used`, `messages`, `stopped`) says where the copy
//! stopped. The output goes through `<out>.partial` and a rename like every other output
//! file. A readable prefix of zero messages is an error (nothing is written), as is a file
//! that is not an MCAP file; a damaged whole chunk (bad CRC, bad compression) ends the
//! copy there, the reason in `stopped`.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::read::{parse_record, ChunkFlattener, Options};
use mcap::records::{Metadata, Record};
use serde::Serialize;

use crate::error::SimError;
use crate::io::atomic::{write_atomic_with, Partial};
use crate::io::mcap_out::{mcap_err, open};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
const OP_HEADER: u8 = 0x01;
const OP_FOOTER: u8 = 0x02;
const OP_CHUNK: u8 = 0x06;
const OP_DATA_END: u8 = 0x0F;

/// Largest input [`recover_file`] reads (1 GiB; it is read whole): checked before reading.
pub const MAX_RECOVER_BYTES: u64 = 1 << 30;

/// What [`recover_mcap`] found and wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RecoverSummary {
    /// Size of the input, bytes.
    pub bytes_read: u64,
    /// Bytes of whole top-level records read (the prefix before the cut).
    pub bytes_used: u64,
    /// Whether the input already ended with its data-end record or footer.
    pub was_complete: bool,
    /// Messages written.
    pub messages: u64,
    /// Channels written.
    pub channels: u64,
    /// Metadata records copied.
    pub metadata: u64,
    /// Why the copy stopped: `"end of whole records"` (the cut), `"data end"` (a complete
    /// file), or the error of a damaged record.
    pub stopped: String,
}

/// The whole top-level records after the magic, as (opcode, body range), up to the
/// data-end record or a footer; and whether the file had one.
fn whole_records(bytes: &[u8]) -> (Vec<(u8, std::ops::Range<usize>)>, bool) {
    let mut out = Vec::new();
    let mut pos = MAGIC.len();
    while let Some(head) = bytes.get(pos..pos + 9) {
        let op = head[0];
        let mut len = [0u8; 8];
        len.copy_from_slice(&head[1..9]);
        // The chunk a killed writer was filling still has the unset length (!0) its header was written with.
        let Some(end) = usize::try_from(u64::from_le_bytes(len))
            .ok()
            .and_then(|l| (pos + 9).checked_add(l))
            .filter(|&e| e <= bytes.len())
        else {
            break;
        };
        if op == OP_FOOTER || op == OP_DATA_END {
            return (out, true);
        }
        out.push((op, pos + 9..end));
        pos = end;
    }
    (out, false)
}

/// The records inside one whole chunk record (`raw`: opcode, length and body), read as a
/// one-chunk MCAP file so that its CRC is checked before any of them is used.
fn chunk_records(header: &[u8], raw: &[u8]) -> Result<Vec<Record<'static>>, String> {
    let mut file = MAGIC.to_vec();
    file.extend_from_slice(header);
    file.extend_from_slice(raw);
    file.push(OP_DATA_END);
    file.extend_from_slice(&4u64.to_le_bytes());
    file.extend_from_slice(&0u32.to_le_bytes());
    file.push(OP_FOOTER);
    file.extend_from_slice(&20u64.to_le_bytes());
    file.extend_from_slice(&[0u8; 20]);
    file.extend_from_slice(MAGIC);
    let reader = ChunkFlattener::new_with_options(&file, Options::ValidateChunkCrcs.into())
        .map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    for r in reader {
        match r.map_err(|e| e.to_string())? {
            Record::Header(_) | Record::DataEnd(_) | Record::Footer(_) => {}
            rec => out.push(rec.into_owned()),
        }
    }
    Ok(out)
}

/// Recovers the MCAP bytes `bytes` (named `source` in messages and metadata) into a
/// complete MCAP file at `out`; see the module docs.
pub fn recover_mcap(bytes: &[u8], source: &str, out: &Path) -> Result<RecoverSummary, SimError> {
    if !bytes.starts_with(MAGIC) {
        return Err(SimError::Request(format!(
            "{source}: not an MCAP file (no MCAP magic at the start)"
        )));
    }
    let (records, was_complete) = whole_records(bytes);
    let mut sum = RecoverSummary {
        bytes_read: bytes.len() as u64,
        bytes_used: records.last().map_or(MAGIC.len(), |r| r.1.end) as u64,
        was_complete,
        stopped: if was_complete {
            "data end".into()
        } else {
            "end of whole records".into()
        },
        ..RecoverSummary::default()
    };
    // The header record (raw), for the one-chunk files of `chunk_records`.
    let header: &[u8] = match records.first() {
        Some((OP_HEADER, r)) => bytes.get(r.start - 9..r.end).unwrap_or_default(),
        _ => &[],
    };
    write_atomic_with(out, Partial::Appended, |tmp| {
        let mut w = open(tmp)?;
        let mut schemas = std::collections::BTreeSet::new();
        let mut channels = std::collections::BTreeSet::new();
        'records: for (op, range) in &records {
            let at = range.start - 9;
            let body = bytes.get(range.clone()).unwrap_or_default();
            let inner = if *op == OP_CHUNK {
                match chunk_records(header, bytes.get(at..range.end).unwrap_or_default()) {
                    Ok(v) => v,
                    Err(e) => {
                        sum.stopped = format!("damaged record at byte {at}: {e}");
                        break;
                    }
                }
            } else {
                match parse_record(*op, body) {
                    Ok(r) => vec![r.into_owned()],
                    Err(e) => {
                        sum.stopped = format!("damaged record at byte {at}: {e}");
                        break;
                    }
                }
            };
            for rec in &inner {
                match rec {
                    Record::Schema { header, data } if schemas.insert(header.id) => {
                        w.add_schema_with_id(header.id, &header.name, &header.encoding, data)
                            .map_err(mcap_err)?;
                    }
                    Record::Channel(c) if channels.insert(c.id) => {
                        w.add_channel_with_id(
                            c.id,
                            c.schema_id,
                            &c.topic,
                            &c.message_encoding,
                            &c.metadata,
                        )
                        .map_err(mcap_err)?;
                    }
                    Record::Message { header, data } => {
                        if !channels.contains(&header.channel_id) {
                            sum.stopped = format!(
                                "message on unknown channel {} at byte {at}",
                                header.channel_id
                            );
                            break 'records;
                        }
                        w.write_to_known_channel(header, data).map_err(mcap_err)?;
                        sum.messages += 1;
                    }
                    Record::Metadata(m) => {
                        w.write_metadata(m).map_err(mcap_err)?;
                        sum.metadata += 1;
                    }
                    _ => {}
                }
            }
        }
        if sum.messages == 0 {
            return Err(SimError::Request(format!(
                "{source}: nothing to recover: no whole chunk of messages in {} bytes ({})",
                bytes.len(),
                sum.stopped
            )));
        }
        sum.channels = channels.len() as u64;
        let mut meta = BTreeMap::new();
        meta.insert("source".to_string(), source.to_string());
        meta.insert("bytes_read".to_string(), sum.bytes_read.to_string());
        meta.insert("bytes_used".to_string(), sum.bytes_used.to_string());
        meta.insert("messages".to_string(), sum.messages.to_string());
        meta.insert("stopped".to_string(), sum.stopped.clone());
        w.write_metadata(&Metadata {
            name: "recovered".into(),
            metadata: meta,
        })
        .map_err(mcap_err)?;
        w.finish().map_err(mcap_err)?;
        Ok(())
    })?;
    Ok(sum)
}

/// Reads the file at `input` (at most [`MAX_RECOVER_BYTES`]) and recovers it with
/// [`recover_mcap`] into `out` (which must not be `input`).
pub fn recover_file(input: &Path, out: &Path) -> Result<RecoverSummary, SimError> {
    let same = match (std::fs::canonicalize(input), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(SimError::Request(format!(
            "{}: --out is the input file; recover into a new path",
            out.display()
        )));
    }
    let bytes = crate::io::limits::read_limited(input, MAX_RECOVER_BYTES, "MCAP file")?;
    recover_mcap(&bytes, &input.display().to_string(), out)
}

#[cfg(test)]
mod tests {
    use super::*;

    type Msg = (String, u64, Vec<u8>);

    fn messages(bytes: &[u8]) -> Vec<Msg> {
        mcap::MessageStream::new(bytes)
            .expect("complete MCAP")
            .map(|m| {
                let m = m.expect("message");
                (m.channel.topic.clone(), m.log_time, m.data.into_owned())
            })
            .collect()
    }

    type Original = (Vec<u8>, Vec<Msg>, Vec<(usize, usize, usize)>);

    /// A 1.5 s run's log, its messages, and each chunk's (start, end, messages); made
    /// once for the tests of this module.
    fn original() -> Original {
        static ORIGINAL: std::sync::OnceLock<Original> = std::sync::OnceLock::new();
        ORIGINAL.get_or_init(make_original).clone()
    }

    fn make_original() -> Original {
        let mut s = crate::Scenario::defaults();
        s.edit(|p| {
            // The lumped wing: the cheaper plant, for a log of 1.5 s.
            p.wing.model = crate::config::params::WingModel::Lumped;
            p.sim.duration_s = 1.5;
            p.sim.analysis_window_s = 0.5;
        })
        .unwrap();
        let run = crate::simulate(&s).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        crate::write_mcap(&run, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut chunks: Vec<(usize, usize, usize)> = summary
            .chunk_indexes
            .iter()
            .map(|ci| {
                let n: usize = summary
                    .read_message_indexes(&bytes, ci)
                    .unwrap()
                    .values()
                    .map(Vec::len)
                    .sum();
                let start = ci.chunk_start_offset as usize;
                (start, start + ci.chunk_length as usize, n)
            })
            .collect();
        chunks.sort_unstable();
        let msgs = messages(&bytes);
        assert!(
            chunks.len() >= 3,
            "the test needs several chunks: {}",
            chunks.len()
        );
        assert_eq!(chunks.iter().map(|c| c.2).sum::<usize>(), msgs.len());
        (bytes, msgs, chunks)
    }

    fn recover_prefix(partial: &[u8]) -> Result<(RecoverSummary, Vec<u8>), SimError> {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("rec.mcap");
        let sum = recover_mcap(partial, "run.mcap.partial", &out)?;
        assert!(!dir.path().join("rec.mcap.partial").exists());
        Ok((sum, std::fs::read(&out).unwrap()))
    }

    /// Messages in the chunks that end at or before `cut`.
    fn whole_before(chunks: &[(usize, usize, usize)], cut: usize) -> usize {
        chunks.iter().filter(|c| c.1 <= cut).map(|c| c.2).sum()
    }

    /// Item 2 of issue 14 (tail): a log cut at several byte offsets (inside the 2nd and
    /// the last chunk, at a chunk boundary, in the summary section) recovers into a
    /// complete file (the standard reader needs its footer and end magic) whose messages
    /// are the original's first ones: those of every whole chunk before the cut.
    #[test]
    fn truncated_log_recovers_to_a_prefix_of_its_messages() {
        let (bytes, msgs, chunks) = original();
        let last = chunks[chunks.len() - 1];
        let cuts = [
            chunks[1].0 + (chunks[1].1 - chunks[1].0) / 2,
            chunks[1].1,
            chunks[2].0 + 20,
            last.0 + (last.1 - last.0) / 3,
            last.1 + 7,
            bytes.len() - 3,
        ];
        for cut in cuts {
            let (sum, rec) = recover_prefix(&bytes[..cut]).unwrap();
            let got = messages(&rec);
            let want = whole_before(&chunks, cut);
            assert!(want > 0);
            assert_eq!(got.len(), want, "cut at {cut}: {sum:?}");
            assert!(got[..] == msgs[..want], "cut at {cut}: not a prefix");
            assert_eq!(sum.messages as usize, want);
            assert_eq!(sum.bytes_read as usize, cut);
        }
    }

    /// What a killed writer really leaves: the chunk being written still has its
    /// unfinished header (length `!0`) over a part of its compressed data.
    #[test]
    fn killed_writer_unfinished_chunk_is_dropped() {
        let (bytes, msgs, chunks) = original();
        let (start, end, _) = chunks[2];
        let mut partial = bytes[..start + (end - start) / 2].to_vec();
        partial[start + 1..start + 9].copy_from_slice(&u64::MAX.to_le_bytes());
        let (sum, rec) = recover_prefix(&partial).unwrap();
        let want = whole_before(&chunks, start);
        assert!(messages(&rec)[..] == msgs[..want]);
        assert_eq!((sum.messages as usize, sum.was_complete), (want, false));
        assert_eq!(sum.stopped, "end of whole records");
    }

    /// A complete log recovers into the same messages and metadata.
    #[test]
    fn complete_log_recovers_whole() {
        let (bytes, msgs, _) = original();
        let (sum, rec) = recover_prefix(&bytes).unwrap();
        assert!(messages(&rec) == msgs);
        assert!(sum.was_complete);
        assert_eq!(sum.metadata, 2, "scenario and run");
    }

    /// A damaged whole chunk (one flipped bit in its compressed data) ends the copy
    /// before it, and says so.
    #[test]
    fn damaged_chunk_ends_the_recovery_before_it() {
        let (mut bytes, msgs, chunks) = original();
        let (start, end, _) = chunks[1];
        bytes[(start + end) / 2] ^= 0x10;
        let cut = chunks[2].1;
        let (sum, rec) = recover_prefix(&bytes[..cut]).unwrap();
        let want = chunks[0].2;
        let got = messages(&rec);
        assert_eq!(got.len(), want, "{}", sum.stopped);
        assert!(got[..] == msgs[..want]);
        assert!(sum.stopped.starts_with("damaged record"), "{}", sum.stopped);
    }

    /// Nothing whole to recover (cut inside the first chunk), or not an MCAP file: an
    /// error, and no file.
    #[test]
    fn nothing_to_recover_is_an_error_and_no_file() {
        let (bytes, _, chunks) = original();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("rec.mcap");
        let e = recover_mcap(&bytes[..chunks[0].0 + 100], "p", &out).unwrap_err();
        assert!(e.to_string().contains("nothing to recover"), "{e}");
        let e = recover_mcap(b"not an mcap", "p", &out).unwrap_err();
        assert!(e.to_string().contains("not an MCAP file"), "{e}");
        assert!(!out.exists() && !dir.path().join("rec.mcap.partial").exists());
    }
}
