//! The one conversion from a heading sensor's frame to the bus frame.
//!
//! Sensors report heading the navigator's way: degrees clockwise from north, seen from above
//! (VectorNav's yaw, a 3-2-1 Euler angle against North-East-Down, VN-100 User Manual UM001
//! §7.2.3; NMEA `HDT`/`HDG`), and turn rates positive clockwise (VectorNav's body z axis points
//! down; NMEA `ROT` is negative when the bow turns to port). The bus (`ImuSample`) carries the
//! heading ψ counter-clockwise from world +x in radians, and the yaw rate positive
//! counter-clockwise, z up; the world frame is East-North-Up (x east, y north: the frame of
//! mission waypoints). So
//!
//! ψ = π/2 − h·π/180,   ψ̇ = −ḣ.
//!
//! `north` is the sensor's north: true north for `HDT`, magnetic north for a VN-100 whose
//! reference frame is not rotated; the driver's `heading_offset_deg` (declination plus the
//! sensor's mounting yaw) is added to `h` first.

use std::f64::consts::FRAC_PI_2;

use crate::ngc::table::wrap_pi;

/// Bus heading ψ, rad in (−π, π], counter-clockwise from east, from a heading in degrees
/// clockwise from north. Non-finite input gives NaN (never a plausible heading).
pub fn bus_heading_rad(heading_cw_from_north_deg: f64) -> f64 {
    if !heading_cw_from_north_deg.is_finite() {
        return f64::NAN;
    }
    wrap_pi(FRAC_PI_2 - heading_cw_from_north_deg.to_radians())
}

/// Bus yaw rate, rad/s positive counter-clockwise (z up), from a turn rate in rad/s positive
/// clockwise seen from above (z down).
pub fn bus_yaw_rate_rad_s(turn_rate_cw_rad_s: f64) -> f64 {
    -turn_rate_cw_rad_s
}

/// The inverse of [`bus_heading_rad`]: degrees clockwise from north in [0, 360), for the
/// emulated sensor.
pub fn sensor_heading_deg(bus_heading_rad: f64) -> f64 {
    (90.0 - bus_heading_rad.to_degrees()).rem_euclid(360.0)
}

/// The inverse of [`bus_yaw_rate_rad_s`]: rad/s positive clockwise, for the emulated sensor.
pub fn sensor_turn_rate_cw_rad_s(bus_yaw_rate_rad_s: f64) -> f64 {
    -bus_yaw_rate_rad_s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn close(a: f64, b: f64) -> bool {
        (wrap_pi(a - b)).abs() < 1e-12
    }

    #[test]
    fn compass_points_map_to_the_enu_heading() {
        // (heading cw from north, deg) -> (bus heading, rad): north = +y, east = +x, ...
        for (h, psi) in [
            (0.0, FRAC_PI_2),
            (90.0, 0.0),
            (180.0, -FRAC_PI_2),
            (270.0, PI),
            (-90.0, PI),
            (45.0, PI / 4.0),
            (360.0, FRAC_PI_2),
        ] {
            let got = bus_heading_rad(h);
            assert!(close(got, psi), "{h} deg -> {got} rad, expected {psi}");
            assert!(got > -PI && got <= PI);
        }
        assert!(bus_heading_rad(f64::NAN).is_nan());
        assert!(bus_heading_rad(f64::INFINITY).is_nan());
    }

    #[test]
    fn the_emulated_sensors_inverse_round_trips() {
        for k in -40..=40 {
            let psi = f64::from(k) * 0.1;
            let h = sensor_heading_deg(psi);
            assert!((0.0..360.0).contains(&h), "{h}");
            assert!(close(bus_heading_rad(h), psi), "{psi} -> {h}");
            assert_eq!(bus_yaw_rate_rad_s(sensor_turn_rate_cw_rad_s(psi)), psi);
        }
        assert_eq!(sensor_heading_deg(FRAC_PI_2), 0.0);
        assert!((sensor_heading_deg(0.0) - 90.0).abs() < 1e-12);
    }

    #[test]
    fn turning_to_starboard_is_a_negative_yaw_rate() {
        // Clockwise from above (to starboard when heading north: towards east) decreases ψ.
        assert_eq!(bus_yaw_rate_rad_s(0.1), -0.1);
        assert_eq!(bus_yaw_rate_rad_s(-0.25), 0.25);
        // The two conversions agree: a heading growing clockwise is a negative bus rate.
        let dt = 0.01;
        let rate_cw_deg_s = 10.0;
        let d_psi = wrap_pi(bus_heading_rad(30.0 + rate_cw_deg_s * dt) - bus_heading_rad(30.0));
        let rate = bus_yaw_rate_rad_s(rate_cw_deg_s.to_radians());
        assert!((d_psi / dt - rate).abs() < 1e-9);
    }
}
