//! The 7-bit additive checksum of the Sabertooth packet protocols.
//!
//! Models the fact sheet (`shared/hardware/sabertooth-2x32.md`, sections 1 and 2):
//! `sum7(x) = (sum of the bytes) & 0x7F`, used by legacy packetized serial and by the 2x32
//! Set/Get/Reply frames with checksum framing.

/// Sum of `bytes` as unsigned, keeping the low 7 bits.
pub fn sum7(bytes: &[u8]) -> u8 {
    bytes.iter().fold(0u8, |acc, b| acc.wrapping_add(*b)) & 0x7F
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manual_example_address_130_command_0_data_64() {
        // 130 + 0 + 64 = 194; 194 & 127 = 66.
        assert_eq!(sum7(&[130, 0, 64]), 66);
    }

    #[test]
    fn fact_sheet_vector_hex_80_81_04_07_09() {
        assert_eq!(sum7(&[0x80, 0x81, 0x04, 0x07, 0x09]), 0x15);
    }

    #[test]
    fn empty_is_zero_and_result_is_seven_bit() {
        assert_eq!(sum7(&[]), 0);
        assert!(sum7(&[0xFF; 300]) <= 0x7F);
    }
}
