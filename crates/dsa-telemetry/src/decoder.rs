//! Streaming receiver: COBS unstuffing, framing on `0x00`, then [`decode_payload`].

use crate::error::DecodeError;
use crate::message::Frame;
use crate::wire::decode_payload;

/// Byte-at-a-time frame receiver with a fixed `N`-byte payload buffer.
///
/// Bytes are unstuffed as they arrive; a `0x00` ends the frame, which is then checked and
/// decoded by [`crate::decode_payload`]. Each `0x00` that ends a non-empty frame yields
/// exactly one result; idle `0x00`s (no byte since the previous one) yield nothing.
/// After garbage, a COBS error or a frame longer than `N` (an [`DecodeError::Overflow`]),
/// bytes are dropped until the next `0x00`, where the error is reported and reception
/// starts afresh: the decoder always resynchronises at the next terminator.
///
/// `N = MAX_PAYLOAD_LEN` holds every frame type. [`Decoder::push`] does a bounded amount
/// of work per byte plus one [`crate::decode_payload`] (`O(N)`) per terminator, and never
/// panics.
///
/// ```
/// use dsa_telemetry::{encode_into, Decoder, Frame, Status, MAX_FRAME_LEN, MAX_PAYLOAD_LEN};
/// let f = Frame::new(9, Status { accepted: 2, rejected: 1, last_accepted_seq: 8, last_reject: None });
/// let mut wire = [0u8; MAX_FRAME_LEN];
/// let n = encode_into(&f, &mut wire).unwrap();
///
/// let mut rx = Decoder::<MAX_PAYLOAD_LEN>::new();
/// // Line noise first: it ends at the next 0x00 and is reported as one error.
/// for b in [0x17, 0x42, 0x00] {
///     let _ = rx.push(b);
/// }
/// let mut got = None;
/// for &b in &wire[..n] {
///     if let Some(r) = rx.push(b) {
///         got = Some(r);
///     }
/// }
/// assert_eq!(got, Some(Ok(f)));
/// assert_eq!((rx.frame_count(), rx.error_count()), (1, 1));
/// ```
#[derive(Clone, Debug)]
pub struct Decoder<const N: usize> {
    buf: [u8; N],
    /// Unstuffed bytes in `buf`.
    len: usize,
    /// Data bytes still expected in the current COBS block; 0 means the next byte is a
    /// code byte.
    block_left: u8,
    /// The previous block had a code below 0xFF, so a zero precedes the next block.
    zero_pending: bool,
    /// A non-zero byte arrived since the last `0x00`.
    started: bool,
    /// First error of the current frame; the rest of it is dropped.
    error: Option<DecodeError>,
    frames: u32,
    errors: u32,
}

impl<const N: usize> Decoder<N> {
    /// An empty decoder with zeroed counters.
    ///
    /// ```
    /// let rx = dsa_telemetry::Decoder::<40>::new();
    /// assert_eq!(rx.error_count(), 0);
    /// ```
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            len: 0,
            block_left: 0,
            zero_pending: false,
            started: false,
            error: None,
            frames: 0,
            errors: 0,
        }
    }

    /// Feeds one received byte. Returns `Some` when `byte` is a `0x00` that ends a
    /// non-empty frame: `Ok` with the validated frame, or `Err` with why it was rejected.
    ///
    /// ```
    /// use dsa_telemetry::{DecodeError, Decoder};
    /// let mut rx = Decoder::<40>::new();
    /// assert_eq!(rx.push(0x00), None); // idle terminator
    /// assert_eq!(rx.push(0x01), None); // a code byte: an empty payload
    /// assert_eq!(rx.push(0x00), Some(Err(DecodeError::TooShort)));
    /// ```
    pub fn push(&mut self, byte: u8) -> Option<Result<Frame, DecodeError>> {
        if byte == 0x00 {
            return self.finish();
        }
        self.started = true;
        if self.error.is_some() {
            return None;
        }
        if self.block_left == 0 {
            // Code byte of a new block.
            if self.zero_pending && !self.append(0x00) {
                self.error = Some(DecodeError::Overflow);
                return None;
            }
            self.block_left = byte - 1; // byte != 0 here
            self.zero_pending = byte != 0xFF;
        } else {
            if !self.append(byte) {
                self.error = Some(DecodeError::Overflow);
                return None;
            }
            self.block_left -= 1; // block_left != 0 here
        }
        None
    }

    /// Feeds a slice; the iterator yields one result per completed frame, in order.
    /// Bytes after the last terminator stay buffered for the next call.
    ///
    /// ```
    /// use dsa_telemetry::Decoder;
    /// let mut rx = Decoder::<40>::new();
    /// // Two frames of garbage, each ended by 0x00.
    /// assert_eq!(rx.feed(&[0x05, 0x00, 0x02, 0x07, 0x00]).count(), 2);
    /// assert_eq!(rx.error_count(), 2);
    /// ```
    pub fn feed<'d, 'b>(&'d mut self, bytes: &'b [u8]) -> Feed<'d, 'b, N> {
        Feed {
            decoder: self,
            bytes: bytes.iter(),
        }
    }

    /// Frames decoded successfully since construction (saturating).
    pub const fn frame_count(&self) -> u32 {
        self.frames
    }

    /// Frames rejected since construction, whatever the reason (saturating).
    pub const fn error_count(&self) -> u32 {
        self.errors
    }

    /// Whether bytes of an unfinished frame are buffered.
    ///
    /// ```
    /// let mut rx = dsa_telemetry::Decoder::<40>::new();
    /// rx.push(0x03);
    /// assert!(rx.in_frame());
    /// ```
    pub const fn in_frame(&self) -> bool {
        self.started
    }

    /// Drops any partial frame without reporting it (e.g. after a UART break); keeps the
    /// counters.
    ///
    /// ```
    /// let mut rx = dsa_telemetry::Decoder::<40>::new();
    /// rx.push(0x03);
    /// rx.reset();
    /// assert_eq!(rx.push(0x00), None);
    /// ```
    pub fn reset(&mut self) {
        self.len = 0;
        self.block_left = 0;
        self.zero_pending = false;
        self.started = false;
        self.error = None;
    }

    fn append(&mut self, byte: u8) -> bool {
        match self.buf.get_mut(self.len) {
            Some(slot) => {
                *slot = byte;
                self.len += 1;
                true
            }
            None => false,
        }
    }

    fn finish(&mut self) -> Option<Result<Frame, DecodeError>> {
        if !self.started {
            return None;
        }
        let result = if let Some(e) = self.error {
            Err(e)
        } else if self.block_left != 0 {
            // The last code byte promised more data than arrived.
            Err(DecodeError::Cobs)
        } else {
            match self.buf.get(..self.len) {
                Some(payload) => decode_payload(payload),
                None => Err(DecodeError::Overflow),
            }
        };
        match result {
            Ok(_) => self.frames = self.frames.saturating_add(1),
            Err(_) => self.errors = self.errors.saturating_add(1),
        }
        self.reset();
        Some(result)
    }
}

impl<const N: usize> Default for Decoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// Iterator returned by [`Decoder::feed`].
#[derive(Debug)]
pub struct Feed<'d, 'b, const N: usize> {
    decoder: &'d mut Decoder<N>,
    bytes: core::slice::Iter<'b, u8>,
}

impl<const N: usize> Iterator for Feed<'_, '_, N> {
    type Item = Result<Frame, DecodeError>;

    fn next(&mut self) -> Option<Self::Item> {
        for &byte in self.bytes.by_ref() {
            if let Some(result) = self.decoder.push(byte) {
                return Some(result);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::Decoder;
    use crate::cobs;
    use proptest::prelude::*;

    /// Feeds `stuffed` (no terminator) and returns what the decoder unstuffed, or `None` if
    /// it flagged an error or is still inside a block. Reads the private buffer, so that
    /// the COBS layer is checked on its own, before any frame parsing.
    fn unstuff<const N: usize>(stuffed: &[u8]) -> Option<Vec<u8>> {
        let mut rx = Decoder::<N>::new();
        for &b in stuffed {
            assert_eq!(rx.push(b), None, "no result before the terminator");
        }
        if rx.error.is_some() || rx.block_left != 0 {
            return None;
        }
        Some(rx.buf[..rx.len].to_vec())
    }

    fn stuff(src: &[u8]) -> Vec<u8> {
        let mut out = vec![0u8; cobs::max_encoded_len(src.len())];
        let n = cobs::encode(src, &mut out).expect("buffer of max_encoded_len suffices");
        out.truncate(n);
        out
    }

    // Checks the encoder and the streaming unstuffer against the worked examples of the
    // COBS article on Wikipedia (which follow Cheshire & Baker's paper); the expected bytes
    // are copied from there, not computed.
    #[test]
    fn cobs_reference_vectors() {
        let run: Vec<u8> = (1..=0xFEu8).collect(); // 254 non-zero bytes
        let mut run_255 = run.clone();
        run_255.push(0xFF);
        let zero_then_run = [&[0x00][..], &run].concat(); // 00 01 .. FE
        let run_from_2: Vec<u8> = (2..=0xFFu8).collect(); // 02 .. FF, 254 bytes
        let run_from_3: Vec<u8> = (3..=0xFFu8).collect(); // 03 .. FF, 253 bytes
                                                          // (input, encoding without the terminator)
        let cases: Vec<(Vec<u8>, Vec<u8>)> = vec![
            (vec![0x00], vec![0x01, 0x01]),
            (vec![0x00, 0x00], vec![0x01, 0x01, 0x01]),
            (vec![0x00, 0x11, 0x00], vec![0x01, 0x02, 0x11, 0x01]),
            (
                vec![0x11, 0x22, 0x00, 0x33],
                vec![0x03, 0x11, 0x22, 0x02, 0x33],
            ),
            (
                vec![0x11, 0x22, 0x33, 0x44],
                vec![0x05, 0x11, 0x22, 0x33, 0x44],
            ),
            (
                vec![0x11, 0x00, 0x00, 0x00],
                vec![0x02, 0x11, 0x01, 0x01, 0x01],
            ),
            (run.clone(), [&[0xFF][..], &run].concat()),
            (zero_then_run, [&[0x01, 0xFF][..], &run].concat()),
            (run_255, [&[0xFF][..], &run, &[0x02, 0xFF]].concat()),
            (
                [&run_from_2[..], &[0x00]].concat(),
                [&[0xFF][..], &run_from_2, &[0x01, 0x01]].concat(),
            ),
            (
                [&run_from_3[..], &[0x00, 0x01]].concat(),
                [&[0xFE][..], &run_from_3, &[0x02, 0x01]].concat(),
            ),
        ];
        for (decoded, encoded) in cases {
            assert_eq!(stuff(&decoded), encoded, "encode {decoded:02x?}");
            assert_eq!(
                unstuff::<300>(&encoded),
                Some(decoded.clone()),
                "decode {encoded:02x?}"
            );
        }
        // The empty input encodes as a lone code byte (an empty block).
        assert_eq!(stuff(&[]), vec![0x01]);
    }

    // A code byte promising more bytes than arrive leaves the unstuffer inside a block;
    // the terminator must then report a COBS error (nothing was half-accepted).
    #[test]
    fn truncated_block_is_cobs_error() {
        let mut rx = Decoder::<64>::new();
        assert_eq!(rx.push(0x05), None);
        assert_eq!(rx.push(0x11), None);
        assert_eq!(rx.push(0x00), Some(Err(crate::DecodeError::Cobs)));
        assert_eq!(rx.error_count(), 1);
    }

    proptest! {
        // Round trip of the COBS layer alone for arbitrary data up to three blocks long:
        // what the encoder writes has no zero, is no longer than `max_encoded_len`, and
        // unstuffs to exactly the input.
        #[test]
        fn cobs_round_trip(data in proptest::collection::vec(
            prop_oneof![Just(0u8), any::<u8>()], 0..800)
        ) {
            let enc = stuff(&data);
            prop_assert!(!enc.contains(&0));
            prop_assert!(enc.len() <= cobs::max_encoded_len(data.len()));
            prop_assert_eq!(unstuff::<800>(&enc), Some(data));
        }

        // `encode` reports a too-small output buffer instead of panicking, for every
        // buffer size below what the input needs.
        #[test]
        fn cobs_encode_short_buffer(data in proptest::collection::vec(any::<u8>(), 0..300)) {
            let needed = stuff(&data).len();
            for len in 0..needed {
                let mut out = vec![0u8; len];
                prop_assert_eq!(cobs::encode(&data, &mut out), None);
            }
        }
    }
}
