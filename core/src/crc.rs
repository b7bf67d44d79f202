//! CRC-32 (IEEE 802.3, reflected, polynomial `0xEDB88320`, initial value and final XOR
//! `0xFFFFFFFF`): the checksum of vector files and model blobs.
//!
//! Half a byte at a time through a 16-entry table (64 bytes of flash): about a quarter of the
//! bitwise loop's instructions on the board, where a model's blobs are checked as they load.
//! `crc32(b"123456789") == 0xCBF43926` (the standard check value) is a test, and so is the
//! agreement with the bitwise definition on every byte value.

const POLY: u32 = 0xEDB8_8320;

/// The CRC of each 4-bit value shifted through the register.
const NIBBLE: [u32; 16] = {
    let mut t = [0u32; 16];
    let mut i = 0;
    while i < 16 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 4 {
            c = (c >> 1) ^ (POLY & (c & 1).wrapping_neg());
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// CRC-32 of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32_update(0, bytes)
}

/// Continues a CRC-32: `crc32_update(crc32(a), b) == crc32(a ++ b)`.
pub fn crc32_update(crc: u32, bytes: &[u8]) -> u32 {
    let mut c = !crc;
    for &b in bytes {
        c ^= u32::from(b);
        c = (c >> 4) ^ NIBBLE[(c & 15) as usize];
        c = (c >> 4) ^ NIBBLE[(c & 15) as usize];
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

    #[test]
    fn the_table_agrees_with_the_bitwise_definition() {
        let bitwise = |bytes: &[u8]| {
            let mut c = !0u32;
            for &b in bytes {
                c ^= u32::from(b);
                for _ in 0..8 {
                    c = (c >> 1) ^ (POLY & (c & 1).wrapping_neg());
                }
            }
            !c
        };
        let all: [u8; 256] = core::array::from_fn(|i| i as u8);
        for k in 0..=256 {
            assert_eq!(
                crc32(&all[..k]),
                bitwise(&all[..k]),
                "first {k} byte values"
            );
        }
    }
}
