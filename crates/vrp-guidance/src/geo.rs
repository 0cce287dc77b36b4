//! Geodetic (WGS-84 latitude, longitude, ellipsoidal height) to a local North-East-Down frame.
//!
//! A survey plan or a GNSS fix comes in latitude/longitude; the simulator and the guidance laws work in
//! a flat NED frame (metres) whose origin is a *datum* point. [`Datum::to_ned`] is the exact
//! transformation through Earth-centred Earth-fixed coordinates:
//!
//! ```text
//! p_ECEF(φ, λ, h) = [(N + h) cos φ cos λ, (N + h) cos φ sin λ, (N (1 − e²) + h) sin φ],
//!                   N(φ) = a / √(1 − e² sin² φ)                       (WGS-84: a, f = 1/298.257223563)
//! [n, e, d]ᵀ = R_NED/ECEF(φ₀, λ₀) · (p_ECEF(φ, λ, h) − p_ECEF(φ₀, λ₀, h₀))
//! ```
//!
//! (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., §2.3.) The NED
//! axes are those of the tangent plane at the datum: no flat-earth approximation is made, but the frame
//! is a plane, so a point on the sea surface 10 km away has `d ≈ −7.8 m` (the surface curves away
//! below the plane); the horizontal `[n, e]` pair is what the 2-D guidance uses. The arithmetic is done
//! by the `map_3d` crate (a small, dependency-free port of the `pymap3d` conversions); its agreement with
//! PROJ's `cart` + `topocentric` pipeline is tested to 1 mm over 10 km (`tests/geo_reference.rs`,
//! `scripts/reference/geodesy.py`). See `docs/vehicles.md` ("Waypoints in latitude/longitude").

use crate::ConfigError;

/// Largest horizontal distance (m) from the datum accepted by [`Datum::waypoints_to_ned`]: 100 km. A
/// tangent plane is a good mission frame for a local survey; far beyond that the plane departs from
/// the sea surface by hundreds of metres and a new datum is the better answer.
pub const MAX_DATUM_DISTANCE: f64 = 1e5;

/// The origin of a local NED frame, in WGS-84 geodetic coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Datum {
    lat: f64,
    lon: f64,
    h: f64,
    lat_deg: f64,
    lon_deg: f64,
}

fn check(field: &str, lat_deg: f64, lon_deg: f64, h_m: f64) -> Result<(), ConfigError> {
    ConfigError::require_in_range(&format!("{field} latitude (deg)"), lat_deg, -90.0, 90.0)?;
    ConfigError::require_in_range(&format!("{field} longitude (deg)"), lon_deg, -540.0, 540.0)?;
    ConfigError::require_in_range(&format!("{field} height (m)"), h_m, -1.1e4, 1e5)
}

impl Datum {
    /// A datum at latitude `lat_deg` ∈ [−90, 90]°, longitude `lon_deg` ∈ [−540, 540]° (any turn is
    /// accepted, e.g. 190° = −170°) and ellipsoidal height `h_m` ∈ [−11 000, 100 000] m.
    pub fn new(lat_deg: f64, lon_deg: f64, h_m: f64) -> Result<Self, ConfigError> {
        check("datum", lat_deg, lon_deg, h_m)?;
        Ok(Self {
            lat: lat_deg.to_radians(),
            lon: lon_deg.to_radians(),
            h: h_m,
            lat_deg,
            lon_deg,
        })
    }

    /// Latitude (deg) and longitude (deg) of the datum.
    pub fn lat_lon_deg(&self) -> (f64, f64) {
        (self.lat_deg, self.lon_deg)
    }

    /// `[north, east, down]` (m) of the point at `lat_deg`, `lon_deg` (deg) and ellipsoidal height `h_m`
    /// (m), in the tangent-plane NED frame at this datum (module docs). The ranges of [`Datum::new`]
    /// apply; the error names the offending coordinate.
    pub fn to_ned(&self, lat_deg: f64, lon_deg: f64, h_m: f64) -> Result<[f64; 3], ConfigError> {
        check("point", lat_deg, lon_deg, h_m)?;
        let (n, e, d) = map_3d::geodetic2ned(
            lat_deg.to_radians(),
            lon_deg.to_radians(),
            h_m,
            self.lat,
            self.lon,
            self.h,
            map_3d::Ellipsoid::WGS84,
        );
        Ok([n, e, d])
    }

    /// The inverse of [`Datum::to_ned`]: latitude (deg), longitude (deg, in (−180, 180]) and
    /// ellipsoidal height (m) of the point `[north, east, down]` (m) of this datum's tangent-plane
    /// frame (exact, through ECEF; `map_3d`). A simulated vehicle uses it to publish its NED position
    /// as a GNSS/INS would; `tests/geo_reference.rs`-style round trips hold to 1e-6 m over 10 km. Each
    /// coordinate must be finite with |value| ≤ 10⁷ m (the error names it).
    pub fn to_geodetic(&self, ned: [f64; 3]) -> Result<(f64, f64, f64), ConfigError> {
        for (name, v) in ["north", "east", "down"].iter().zip(ned) {
            ConfigError::require_in_range(&format!("point {name} (m)"), v, -1e7, 1e7)?;
        }
        let (lat, lon, h) = map_3d::ned2geodetic(
            ned[0],
            ned[1],
            ned[2],
            self.lat,
            self.lon,
            self.h,
            map_3d::Ellipsoid::WGS84,
        );
        let mut lon_deg = lon.to_degrees();
        if lon_deg > 180.0 {
            lon_deg -= 360.0;
        } else if lon_deg <= -180.0 {
            lon_deg += 360.0;
        }
        Ok((lat.to_degrees(), lon_deg, h))
    }

    /// Horizontal NED waypoints `[north, east]` (m) of points given as `[longitude, latitude]` (deg,
    /// the GeoJSON order) at height 0, each within [`MAX_DATUM_DISTANCE`] of the datum. `field` names
    /// the source in errors (e.g. `path.waypoints_file`); the index of a bad point is given.
    pub fn waypoints_to_ned(
        &self,
        field: &str,
        lon_lat_deg: &[[f64; 2]],
    ) -> Result<Vec<[f64; 2]>, ConfigError> {
        let mut out = Vec::with_capacity(lon_lat_deg.len());
        for (i, p) in lon_lat_deg.iter().enumerate() {
            let ned = self
                .to_ned(p[1], p[0], 0.0)
                .map_err(|e| ConfigError::Invalid {
                    field: format!("{field}[{i}]"),
                    message: e.to_string(),
                })?;
            let dist = ned[0].hypot(ned[1]);
            if dist > MAX_DATUM_DISTANCE {
                return Err(ConfigError::Invalid {
                    field: format!("{field}[{i}]"),
                    message: format!(
                        "point (lon {}, lat {}) is {dist:.0} m from the datum (lat {}, lon {}); at most \
                         {MAX_DATUM_DISTANCE} m is accepted (choose a datum nearer the mission)",
                        p[0], p[1], self.lat_deg, self.lon_deg
                    ),
                });
            }
            out.push([ned[0], ned[1]]);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn datum_itself_is_the_origin_and_axes_point_north_and_east() {
        let d = Datum::new(44.0, 12.0, 0.0).unwrap();
        let o = d.to_ned(44.0, 12.0, 0.0).unwrap();
        assert!(o.iter().all(|v| v.abs() < 1e-9), "{o:?}");
        // A small step north / east: meridian radius M and prime-vertical N·cos φ (independent formulas).
        let (a, f) = (6378137.0f64, 1.0 / 298.257223563);
        let e2 = f * (2.0 - f);
        let phi = 44f64.to_radians();
        let w = (1.0 - e2 * phi.sin().powi(2)).sqrt();
        let m = a * (1.0 - e2) / w.powi(3);
        let n = a / w;
        let dn = d.to_ned(44.0 + 1e-4, 12.0, 0.0).unwrap();
        let de = d.to_ned(44.0, 12.0 + 1e-4, 0.0).unwrap();
        assert!((dn[0] - m * 1e-4f64.to_radians()).abs() < 1e-4 && dn[1].abs() < 1e-6);
        assert!((de[1] - n * phi.cos() * 1e-4f64.to_radians()).abs() < 1e-4 && de[0].abs() < 1e-3);
        let up = d.to_ned(44.0, 12.0, 10.0).unwrap();
        assert!((up[2] + 10.0).abs() < 1e-9);
    }

    #[test]
    fn to_geodetic_inverts_to_ned() {
        let d = Datum::new(44.395762, 8.931207, 0.0).unwrap();
        for ned in [[0.0, 0.0, 0.0], [30.0, -20.0, 0.0], [-9000.0, 7000.0, 5.0]] {
            let (lat, lon, h) = d.to_geodetic(ned).unwrap();
            let back = d.to_ned(lat, lon, h).unwrap();
            for k in 0..3 {
                assert!((back[k] - ned[k]).abs() < 1e-6, "{ned:?} -> {back:?}");
            }
        }
        // One arc-second of latitude is about 30.9 m at 44 deg (meridian radius, independent formula).
        let (lat, _, _) = d.to_geodetic([30.87, 0.0, 0.0]).unwrap();
        assert!(((lat - 44.395762) * 3600.0 - 1.0).abs() < 1e-3, "{lat}");
        assert!(d.to_geodetic([f64::NAN, 0.0, 0.0]).is_err());
    }

    #[test]
    fn bad_coordinates_are_errors_naming_the_point() {
        assert!(Datum::new(91.0, 0.0, 0.0).is_err());
        assert!(Datum::new(f64::NAN, 0.0, 0.0).is_err());
        let d = Datum::new(0.0, 0.0, 0.0).unwrap();
        let e = d
            .waypoints_to_ned("path.waypoints_file", &[[0.0, 0.0], [0.0, 95.0]])
            .unwrap_err();
        assert!(e.to_string().contains("path.waypoints_file[1]"), "{e}");
        let e = d
            .waypoints_to_ned("f", &[[0.0, 0.0], [2.0, 0.0]])
            .unwrap_err();
        assert!(e.to_string().contains("from the datum"), "{e}");
    }
}
