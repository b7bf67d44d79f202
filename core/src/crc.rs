//! CRC-32 (IEEE 802.3, reflected, polynomial `0xEDB88320`, initial value and final XOR
//! `0xFFFFFFFF`): the checksum of vector files and model blobs.
//!
//! Bitwise, no table: 8 shifts per byte, a few KB of code less than a table on the board and
//! fast enough for files read once. `crc32(b"123456789") == 0xCBF43926` (the standard check
//! value) is a test.

/// CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32_update(0, bytes)
}

/// Continues a CRC-32: `crc32_update(crc32(a), b) == crc32(a ++ b)`.
pub fn crc32_update(crc: u32, bytes: &[u8]) -> u32 {
    let mut c = !crc;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            let mask = (c & 1).wrapping_neg();
            c = (c >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_check_value_and_continuation() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(crc32_update(crc32(b"1234"), b"56789"), crc32(b"123456789"));
        // one flipped bit changes it
        assert_ne!(crc32(b"123456788"), crc32(b"123456789"));
    }
}
