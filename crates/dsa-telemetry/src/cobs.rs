//! Consistent Overhead Byte Stuffing (Cheshire & Baker, 1999).
//!
//! COBS rewrites a byte string so that it contains no `0x00`, which then marks frame
//! boundaries. The output is a sequence of blocks; each starts with a *code* byte `c`
//! (1..=255) followed by `c - 1` non-zero data bytes. A block with `c < 255` stands for
//! its data followed by one `0x00`, except that the last block's implicit zero is dropped;
//! a block with `c == 255` (254 data bytes) has no implicit zero. The overhead is one byte
//! per started 254 bytes of input, at least one.
//!
//! Encoding is [`encode`]; decoding is done byte by byte inside [`crate::Decoder`], which
//! unstuffs as bytes arrive and so needs no second buffer.

/// Largest number of bytes [`encode`] writes for `n` input bytes (no terminator included).
///
/// It is `n + 1` for `n <= 254` (one code byte), and one more byte for each further
/// started block of 254 input bytes.
///
/// ```
/// use dsa_telemetry::cobs::max_encoded_len;
/// assert_eq!(max_encoded_len(0), 1); // a lone code byte 0x01
/// assert_eq!(max_encoded_len(254), 255); // one full block
/// assert_eq!(max_encoded_len(255), 257); // a full block, then a block of one byte
/// ```
pub const fn max_encoded_len(n: usize) -> usize {
    n.saturating_add(1)
        .saturating_add(n.saturating_sub(1) / 254)
}

/// COBS-encodes `src` into `dst`, without the `0x00` terminator.
///
/// Returns the number of bytes written, or `None` (having written an unspecified prefix)
/// if `dst` is shorter than needed; `dst.len() >= max_encoded_len(src.len())` always
/// suffices. The output never contains `0x00`. Runs in `O(src.len())`.
///
/// ```
/// use dsa_telemetry::cobs::encode;
/// let mut out = [0u8; 8];
/// // Example from the COBS paper / Wikipedia: 11 22 00 33 -> 03 11 22 02 33.
/// let n = encode(&[0x11, 0x22, 0x00, 0x33], &mut out).unwrap();
/// assert_eq!(&out[..n], &[0x03, 0x11, 0x22, 0x02, 0x33]);
/// ```
pub fn encode(src: &[u8], dst: &mut [u8]) -> Option<usize> {
    // Position of the current block's code byte, next write position, and the code
    // (1 + data bytes so far) of the current block.
    let mut code_pos = 0usize;
    let mut write = 1usize;
    let mut code = 1u8;
    for &byte in src {
        if code == 0xFF {
            // Full block (254 data bytes, no implicit zero): close it and open another.
            *dst.get_mut(code_pos)? = code;
            code_pos = write;
            write = write.checked_add(1)?;
            code = 1;
        }
        if byte == 0 {
            // The zero becomes the end of this block.
            *dst.get_mut(code_pos)? = code;
            code_pos = write;
            write = write.checked_add(1)?;
            code = 1;
        } else {
            *dst.get_mut(write)? = byte;
            write = write.checked_add(1)?;
            code += 1;
        }
    }
    *dst.get_mut(code_pos)? = code;
    // `write` counts every byte up to and including the last reserved code byte.
    Some(write)
}
