//! CRC framing of the Sabertooth 2x32 packet protocol.
//!
//! Models the fact sheet (`shared/hardware/sabertooth-2x32.md`, section 2, "CRC framing"):
//! the header (bytes 0..=2) is protected by a CRC7 (init 0x7F, reflected polynomial 0x76,
//! final xor 0x7F); the data bytes by a CRC14 (init 0x3FFF, reflected polynomial 0x22F0,
//! final xor 0x3FFF) sent as two 7-bit bytes, low first.

/// Reflected CRC over `bytes` with the given polynomial, initial value and final xor, masked
/// to `mask`. Bit-by-bit: frames are at most 10 bytes, a table would not pay for itself.
fn reflected(bytes: &[u8], poly: u16, init: u16, xor_out: u16, mask: u16) -> u16 {
    let mut crc = init;
    for b in bytes {
        crc ^= u16::from(*b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ poly
            } else {
                crc >> 1
            };
        }
    }
    (crc ^ xor_out) & mask
}

/// CRC7 of a frame header (bytes 0..=2).
pub fn crc7(bytes: &[u8]) -> u8 {
    // Masked to 7 bits, so the cast cannot lose information.
    reflected(bytes, 0x76, 0x7F, 0x7F, 0x7F) as u8
}

/// CRC14 of a frame's data bytes.
pub fn crc14(bytes: &[u8]) -> u16 {
    reflected(bytes, 0x22F0, 0x3FFF, 0x3FFF, 0x3FFF)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fact sheet: Get motor-1 value at address 128 = `[240, 41, 0, 109, 77, 49, 6, 36]`.
    #[test]
    fn fact_sheet_vector() {
        assert_eq!(crc7(&[240, 41, 0]), 109);
        let c = crc14(&[77, 49]);
        assert_eq!((c & 0x7F) as u8, 6);
        assert_eq!((c >> 7) as u8, 36);
    }

    #[test]
    fn single_bit_flips_change_the_crcs() {
        let header = [240u8, 40, 0];
        let data = [0x10u8, 0x0F, 77, 49];
        for i in 0..header.len() {
            for bit in 0..7 {
                let mut h = header;
                h[i] ^= 1 << bit;
                assert_ne!(crc7(&h), crc7(&header), "byte {i} bit {bit}");
            }
        }
        for i in 0..data.len() {
            for bit in 0..7 {
                let mut d = data;
                d[i] ^= 1 << bit;
                assert_ne!(crc14(&d), crc14(&data), "byte {i} bit {bit}");
            }
        }
    }
}
