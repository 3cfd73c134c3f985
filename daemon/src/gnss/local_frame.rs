//! The one conversion from latitude and longitude to the world frame: a local tangent plane at a
//! configured origin (the geodetic position of world (0, 0)), x east, y north, metres — the
//! frame of mission waypoints and the bus (`daemon/src/ahrs/frames.rs`: East-North-Up).
//!
//! Equirectangular about the origin with the WGS84 ellipsoid's radii of curvature there:
//!
//! x = (λ − λ₀) · N(φ₀) · cos φ₀,   y = (φ − φ₀) · M(φ₀),
//!
//! M = a (1 − e²) / (1 − e² sin² φ₀)^{3/2} (meridian), N = a / √(1 − e² sin² φ₀) (prime vertical),
//! a = 6 378 137 m, f = 1 / 298.257 223 563, e² = f (2 − f) (WGS84). Longitude differences are
//! wrapped to (−180°, 180°]. Within a few kilometres of the origin (a pool, a harbour, a bay)
//! the error against a true tangent plane is below a centimetre per kilometre-squared-over-R
//! scale (d² tan φ₀ / (2 R) in x: 1 km at 45° gives 8 cm); missions are far shorter than that.

/// WGS84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

/// A local frame at a geodetic origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    lat0_deg: f64,
    lon0_deg: f64,
    /// Metres per degree of latitude at the origin.
    m_per_deg_lat: f64,
    /// Metres per degree of longitude at the origin.
    m_per_deg_lon: f64,
}

impl LocalFrame {
    /// The frame whose (0, 0) is at `lat0_deg`, `lon0_deg`; `None` if not finite, beyond
    /// ±89° of latitude (the plane degenerates at a pole) or ±180° of longitude.
    pub fn new(lat0_deg: f64, lon0_deg: f64) -> Option<LocalFrame> {
        if !(lat0_deg.abs() <= 89.0 && lon0_deg.abs() <= 180.0) {
            return None;
        }
        let e2 = WGS84_F * (2.0 - WGS84_F);
        let sin = lat0_deg.to_radians().sin();
        let w = 1.0 - e2 * sin * sin;
        let meridian_m = WGS84_A_M * (1.0 - e2) / (w * w.sqrt());
        let prime_vertical_m = WGS84_A_M / w.sqrt();
        Some(LocalFrame {
            lat0_deg,
            lon0_deg,
            m_per_deg_lat: meridian_m.to_radians(),
            m_per_deg_lon: (prime_vertical_m * lat0_deg.to_radians().cos()).to_radians(),
        })
    }

    /// World (x east, y north), m, of a geodetic position, deg.
    pub fn to_local(&self, lat_deg: f64, lon_deg: f64) -> (f64, f64) {
        let dlon = (lon_deg - self.lon0_deg + 180.0).rem_euclid(360.0) - 180.0;
        (
            dlon * self.m_per_deg_lon,
            (lat_deg - self.lat0_deg) * self.m_per_deg_lat,
        )
    }

    /// The inverse of [`Self::to_local`], for the emulated receiver and tests.
    pub fn to_geodetic(&self, x_m: f64, y_m: f64) -> (f64, f64) {
        let lon = self.lon0_deg + x_m / self.m_per_deg_lon;
        (
            self.lat0_deg + y_m / self.m_per_deg_lat,
            (lon + 180.0).rem_euclid(360.0) - 180.0,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_degree_has_the_tabulated_length_and_east_is_x_north_is_y() {
        // Lengths of a degree on WGS84 (e.g. the tables in Wikipedia "Latitude", from the
        // series expansions): at 0 deg 110 574 m of latitude and 111 320 m of longitude; at
        // 45 deg 111 132 m and 78 847 m; at 60 deg 111 412 m and 55 800 m.
        for (lat0, m_lat, m_lon) in [
            (0.0, 110_574.0, 111_320.0),
            (45.0, 111_132.0, 78_847.0),
            (60.0, 111_412.0, 55_800.0),
        ] {
            let f = LocalFrame::new(lat0, 10.0).unwrap();
            let (x, y) = f.to_local(lat0 + 1e-3, 10.0);
            assert!(
                x.abs() < 1e-9 && (y * 1e3 - m_lat).abs() < 2.0,
                "{lat0}: {y}"
            );
            let (x, y) = f.to_local(lat0, 10.0 + 1e-3);
            assert!(
                y.abs() < 1e-9 && (x * 1e3 - m_lon).abs() < 2.0,
                "{lat0}: {x}"
            );
        }
        // South and west of the origin are negative.
        let f = LocalFrame::new(-33.85, 151.2).unwrap();
        let (x, y) = f.to_local(-33.851, 151.199);
        assert!(x < -90.0 && y < -110.0, "{x}, {y}");
    }

    #[test]
    fn longitude_wraps_across_the_antimeridian_and_the_inverse_round_trips() {
        let f = LocalFrame::new(-17.0, 179.9995).unwrap();
        let (x, _) = f.to_local(-17.0, -179.9995);
        assert!((x - 1e-3 * f.m_per_deg_lon).abs() < 1e-6, "{x}");
        for (x, y) in [(0.0, 0.0), (123.4, -56.7), (-800.0, 950.0)] {
            let (lat, lon) = f.to_geodetic(x, y);
            let (x2, y2) = f.to_local(lat, lon);
            assert!((x2 - x).abs() < 1e-6 && (y2 - y).abs() < 1e-6);
        }
    }

    #[test]
    fn origins_that_make_no_plane_are_refused() {
        for (lat, lon) in [
            (89.5, 0.0),
            (-90.0, 0.0),
            (f64::NAN, 0.0),
            (0.0, 181.0),
            (0.0, f64::INFINITY),
        ] {
            assert!(LocalFrame::new(lat, lon).is_none(), "{lat}, {lon}");
        }
    }
}
