//! Size limits on what the simulator reads and runs, checked before anything is allocated
//! for it (`docs/reliability.md`, "Output files, pipes, limits, Python arguments").
//!
//! | input | limit | checked by |
//! |---|---|---|
//! | scenario TOML file | [`MAX_SCENARIO_BYTES`] (1 MiB) | [`read_limited`] in `Scenario::from_toml_file` |
//! | telemetry capture file | [`MAX_CAPTURE_BYTES`] (256 MiB) | [`read_limited`] in `capture_file_to_mcap` |
//! | (μ, r3) sweep grid | [`crate::studies::sweep::MAX_POINTS`] points | `sweep`, and Python's `sweep` before building the grid |
//! | worker threads (Python's `threads=`) | 1 to [`MAX_THREADS`] | [`check_threads`] |
//! | Monte Carlo flights (`dsa-sim trials --n`, Python's `trials(n=)`) | 1 to [`MAX_TRIALS`] | [`check_trials`] |
//! | flight logs of one `dsa-sim trials --mcap-dir` | [`MAX_TRIAL_LOGS`] | `dsa-sim trials` |
//!
//! A regular file larger than its limit is refused from its size, without reading it; any
//! other input (a pipe, a device such as `/dev/zero`) is read through
//! `take(limit + 1)`, so at most `limit + 1` bytes are held before it is refused.

use std::io::Read;
use std::path::Path;

use crate::error::SimError;

/// Largest scenario TOML file read: 1 MiB (the repository's scenarios are under 2 kB).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Largest telemetry capture read: 256 MiB, about 50 minutes of both wings' samples at
/// 2 kHz (a Sample frame is at most 42 bytes on the wire). The conversion holds the
/// capture and its decoded frames in memory, a few times this size at most.
pub const MAX_CAPTURE_BYTES: u64 = 256 << 20;

/// Most worker threads a call may ask for (Python's `threads=`): 256, far above the
/// useful number (one per core) and far below what exhausts the process.
pub const MAX_THREADS: usize = 256;

/// `n` bytes in words: `1 MiB`, `256 MiB`, `1000 bytes`.
fn size_words(n: u64) -> String {
    if n >= 1 << 20 && n % (1 << 20) == 0 {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

/// The error of an input larger than `limit`.
fn too_large(path: &Path, what: &str, limit: u64) -> SimError {
    SimError::Io {
        path: path.display().to_string(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than {} ({limit} bytes), the limit of a {what}",
                size_words(limit)
            ),
        ),
    }
}

/// Reads the whole file at `path`, refusing it when it holds more than `limit` bytes;
/// `what` names the kind of file in that error ("scenario file"). A regular file is
/// refused from its size before reading; anything else is read through
/// `take(limit + 1)`. Errors name `path`.
///
/// ```
/// use dsa_sim::io::limits::read_limited;
///
/// let err = read_limited("/dev/zero".as_ref(), 1000, "scenario file").unwrap_err();
/// assert_eq!(
///     err.to_string(),
///     "/dev/zero: larger than 1000 bytes (1000 bytes), the limit of a scenario file"
/// );
/// ```
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, SimError> {
    let io = |e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        source: e,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if meta.is_file() && meta.len() > limit {
        return Err(too_large(path, what, limit));
    }
    let capacity = if meta.is_file() { meta.len() } else { 0 };
    let mut bytes = Vec::with_capacity(usize::try_from(capacity).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(path, what, limit));
    }
    Ok(bytes)
}

/// Most flights one `dsa-sim trials` call runs: 10 000, far above the paper's 12 per drive
/// and the ≥ 100 of the long runs; at ≈ 0.1 s of one core per 4 s flight that is about 10
/// minutes on this repository's 2-core machine (docs/freeflight.md "Trials"). With
/// `--mcap-dir` each trial writes a log ([`MAX_TRIAL_LOGS`]).
pub const MAX_TRIALS: u64 = 10_000;

/// Most trials of one `dsa-sim trials --mcap-dir` call: 200 (a 4.5 s flight's log is
/// about 11 MB, so about 2.2 GB), enough for the ≥ 100 trials per drive of the long runs.
pub const MAX_TRIAL_LOGS: u64 = 200;

/// A number of trials `n` checked against 1 ..= [`MAX_TRIALS`]; the error names the
/// argument `name` and the allowed range.
///
/// ```
/// use dsa_sim::io::limits::check_trials;
///
/// assert!(check_trials("--n", 12).is_ok());
/// assert_eq!(
///     check_trials("--n", 0).unwrap_err().to_string(),
///     "--n = 0: must be an integer in [1, 10000]"
/// );
/// ```
pub fn check_trials(name: &str, n: u64) -> Result<(), SimError> {
    if (1..=MAX_TRIALS).contains(&n) {
        Ok(())
    } else {
        Err(SimError::invalid(
            name,
            n,
            format!("must be an integer in [1, {MAX_TRIALS}]"),
        ))
    }
}

/// `threads` (`None`: one per core) checked against 1 ..= [`MAX_THREADS`]; the error
/// names the argument `name` and the allowed range.
///
/// ```
/// use dsa_sim::io::limits::check_threads;
///
/// assert!(check_threads("threads", Some(4)).is_ok());
/// assert_eq!(
///     check_threads("threads", Some(1_000_000)).unwrap_err().to_string(),
///     "threads = 1000000: must be an integer in [1, 256], or None for one per core"
/// );
/// ```
pub fn check_threads(name: &str, threads: Option<usize>) -> Result<(), SimError> {
    match threads {
        Some(n) if !(1..=MAX_THREADS).contains(&n) => Err(threads_error(name, n)),
        _ => Ok(()),
    }
}

/// The error of a thread count `value` (as text) outside 1 ..= [`MAX_THREADS`].
pub fn threads_error(name: &str, value: impl ToString) -> SimError {
    SimError::invalid(
        name,
        value,
        format!("must be an integer in [1, {MAX_THREADS}], or None for one per core"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_regular_file_over_the_limit_is_refused_from_its_size() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("big.toml");
        std::fs::write(&p, vec![b'#'; 1001]).unwrap();
        let err = read_limited(&p, 1000, "scenario file").unwrap_err();
        assert!(err
            .to_string()
            .starts_with(&format!("{}: larger than", p.display())));
        std::fs::write(&p, vec![b'#'; 1000]).unwrap();
        assert_eq!(read_limited(&p, 1000, "scenario file").unwrap().len(), 1000);
    }

    #[test]
    fn an_endless_stream_is_refused_after_the_limit() {
        let err = read_limited(Path::new("/dev/zero"), 1 << 20, "telemetry capture").unwrap_err();
        assert_eq!(
            err.to_string(),
            "/dev/zero: larger than 1 MiB (1048576 bytes), the limit of a telemetry capture"
        );
    }

    #[test]
    fn thread_counts_outside_the_range_are_refused() {
        assert!(check_threads("threads", None).is_ok());
        assert!(check_threads("threads", Some(MAX_THREADS)).is_ok());
        assert!(check_threads("threads", Some(0)).is_err());
        assert!(check_threads("threads", Some(MAX_THREADS + 1)).is_err());
    }
}
