//! What a heading sensor's sentence says, already in the bus frames ([`super::frames`]).

/// One decoded sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// Heading and its rate together (`$VNYMR`).
    Attitude {
        /// rad, counter-clockwise from east.
        heading_rad: f64,
        /// rad/s, counter-clockwise.
        yaw_rate_rad_s: f64,
        valid: bool,
    },
    /// Heading alone (`HDT`, `HDG`).
    Heading { heading_rad: f64, valid: bool },
    /// Rate of turn alone (`ROT`).
    TurnRate { yaw_rate_rad_s: f64, valid: bool },
}

/// A sentence with a good checksum whose fields do not make a reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldError(pub &'static str);

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

/// A finite decimal number (`+006.380`, `-12.5`); `None` for empty, `NaN`, `inf`, text.
pub fn number(field: &str) -> Option<f64> {
    let ok = !field.is_empty()
        && field
            .bytes()
            .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.'));
    ok.then(|| field.parse::<f64>().ok())
        .flatten()
        .filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_are_plain_decimals() {
        assert_eq!(number("+006.380"), Some(6.38));
        assert_eq!(number("-12.5"), Some(-12.5));
        assert_eq!(number("7"), Some(7.0));
        for bad in ["", "NaN", "inf", "1e3", "1.2.3", "+", "-", " 1", "0x10"] {
            assert_eq!(number(bad), None, "{bad:?}");
        }
    }
}
