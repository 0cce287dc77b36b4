//! Reference paths `P_d(ζ) = [x_d(ζ), y_d(ζ)]` (NED, m) over a scalar parameter ζ (paper §3).
//!
//! A path gives its position and first two derivatives in ζ; the tangent angle (Eq. 9), the signed
//! curvature and the parameter rate of Eq. (8) follow from them once, here.

use crate::ConfigError;

/// Largest coordinate magnitude accepted for positions (m): 10⁴ km, beyond any mission and far from
/// where squaring a coordinate could overflow.
pub const MAX_COORDINATE: f64 = 1e7;

/// Smallest radius / path scale accepted (m): below this the path parameter rate `U_d/‖P_d′‖` (Eq. 8)
/// would outrun any integration step.
pub const MIN_PATH_SCALE: f64 = 1e-3;

/// Position and derivatives of a path at one ζ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// `P_d(ζ)` (m).
    pub p: [f64; 2],
    /// `P_d′(ζ)` (m per unit ζ).
    pub d1: [f64; 2],
    /// `P_d″(ζ)` (m per unit ζ²).
    pub d2: [f64; 2],
}

impl PathPoint {
    /// Tangent angle `γ_d = atan2(y′, x′)` (paper Eq. 9), rad.
    pub fn gamma(&self) -> f64 {
        self.d1[1].atan2(self.d1[0])
    }

    /// `‖P_d′(ζ)‖` (m per unit ζ).
    pub fn speed(&self) -> f64 {
        self.d1[0].hypot(self.d1[1])
    }

    /// Signed curvature `κ = (x′y″ − y′x″)/‖P′‖³` (1/m), positive turning towards +γ (clockwise seen
    /// from above in NED, i.e. counter-clockwise in an x-North/y-East plot).
    pub fn curvature(&self) -> f64 {
        let s = self.speed();
        (self.d1[0] * self.d2[1] - self.d1[1] * self.d2[0]) / (s * s * s)
    }

    /// `ζ̇ = U_d / ‖P_d′(ζ)‖` (paper Eq. 8) for a reference speed `ud` (m/s).
    pub fn zeta_rate(&self, ud: f64) -> f64 {
        ud / self.speed()
    }

    /// `γ̇_d = κ·U_d` (rad/s): the tangent's turn rate when ζ advances by Eq. (8).
    pub fn gamma_rate(&self, ud: f64) -> f64 {
        self.curvature() * ud
    }
}

/// A C² reference path.
pub trait Path: Send + Sync + std::fmt::Debug {
    /// Position and derivatives at `zeta`.
    fn eval(&self, zeta: f64) -> PathPoint;
    /// The parameter range `[ζ_min, ζ_max]` (unbounded paths give infinities). Outside it the path
    /// is extended (straight beyond the ends of a spline, periodically for closed curves).
    fn domain(&self) -> (f64, f64) {
        (f64::NEG_INFINITY, f64::INFINITY)
    }
    /// Whether the path is closed with period `domain().1 − domain().0` (paths use ζ mod period).
    fn period(&self) -> Option<f64> {
        None
    }
}

/// Circle `x = x_c + R cos ζ`, `y = y_c + R sin ζ` (paper Eqs. 76–77); ζ increasing goes from North
/// towards East (the paper's direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre `[x_c, y_c]` (m).
    pub center: [f64; 2],
    /// Radius R (m) > 0.
    pub radius: f64,
}

impl Circle {
    /// A validated circle.
    pub fn new(center: [f64; 2], radius: f64) -> Result<Self, ConfigError> {
        ConfigError::require_positive("path.radius", radius)?;
        ConfigError::require_finite("path.center", center[0])?;
        ConfigError::require_finite("path.center", center[1])?;
        Ok(Self { center, radius })
    }
}

impl Path for Circle {
    fn eval(&self, zeta: f64) -> PathPoint {
        let (s, c) = zeta.sin_cos();
        let r = self.radius;
        PathPoint {
            p: [self.center[0] + r * c, self.center[1] + r * s],
            d1: [-r * s, r * c],
            d2: [-r * c, -r * s],
        }
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * std::f64::consts::PI)
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, 2.0 * std::f64::consts::PI)
    }
}

/// Straight line through `start` with direction angle `course` (rad); ζ is arc length (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightLine {
    /// A point on the line (m).
    pub start: [f64; 2],
    /// Direction (rad from North).
    pub course: f64,
}

impl Path for StraightLine {
    fn eval(&self, zeta: f64) -> PathPoint {
        let (s, c) = self.course.sin_cos();
        PathPoint {
            p: [self.start[0] + zeta * c, self.start[1] + zeta * s],
            d1: [c, s],
            d2: [0.0, 0.0],
        }
    }
}

/// Lemniscate of Gerono scaled to `a × b/2`: `x = x_c + a sin ζ`, `y = y_c + b sin ζ cos ζ` (m).
/// A figure-eight whose two lobes turn in opposite senses (tests sign changes of curvature).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lemniscate {
    /// Centre (m).
    pub center: [f64; 2],
    /// Half-length along x (m) > 0.
    pub a: f64,
    /// Width factor along y (m) > 0.
    pub b: f64,
}

impl Path for Lemniscate {
    fn eval(&self, zeta: f64) -> PathPoint {
        let (s, c) = zeta.sin_cos();
        let (s2, c2) = (2.0 * zeta).sin_cos();
        PathPoint {
            p: [
                self.center[0] + self.a * s,
                self.center[1] + 0.5 * self.b * s2,
            ],
            d1: [self.a * c, self.b * c2],
            d2: [-self.a * s, -2.0 * self.b * s2],
        }
    }
    fn period(&self) -> Option<f64> {
        Some(2.0 * std::f64::consts::PI)
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, 2.0 * std::f64::consts::PI)
    }
}

/// C² cubic spline through waypoints, parametrised by the knot index (ζ ∈ [0, n−1] between the first
/// and last waypoint), with *natural* end conditions (zero second derivative at the ends). Beyond the
/// ends the path continues as the tangent line, so ζ may run past the last waypoint.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointSpline {
    pts: Vec<[f64; 2]>,
    /// Second derivatives at the knots (per axis), from the tridiagonal system.
    m: Vec<[f64; 2]>,
}

impl WaypointSpline {
    /// Spline through `waypoints` (m). Needs ≥ 2 distinct consecutive points.
    pub fn new(waypoints: &[[f64; 2]]) -> Result<Self, ConfigError> {
        let n = waypoints.len();
        if n > Self::MAX_WAYPOINTS {
            return Err(ConfigError::Invalid {
                field: "path.waypoints".into(),
                message: format!(
                    "{n} waypoints given; at most {} are accepted",
                    Self::MAX_WAYPOINTS
                ),
            });
        }
        if n < 2 {
            return Err(ConfigError::Invalid {
                field: "path.waypoints".into(),
                message: format!("{n} waypoints given; at least 2 are needed"),
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite()) {
                return Err(ConfigError::Invalid {
                    field: format!("path.waypoints[{i}]"),
                    message: "waypoint is not finite".into(),
                });
            }
            if i > 0 {
                let p = waypoints[i - 1];
                if (w[0] - p[0]).hypot(w[1] - p[1]) < 1e-6 {
                    return Err(ConfigError::Invalid {
                        field: format!("path.waypoints[{i}]"),
                        message: "repeats the previous waypoint (the path derivative would vanish)"
                            .into(),
                    });
                }
            }
        }
        // Natural cubic spline, unit knot spacing: m[i-1] + 4 m[i] + m[i+1] = 6 (p[i+1] − 2p[i] + p[i−1]).
        let mut m = vec![[0.0; 2]; n];
        if n > 2 {
            let k = n - 2;
            let mut c = vec![0.0; k];
            let mut d = vec![[0.0; 2]; k];
            for i in 0..k {
                let rhs = [
                    6.0 * (waypoints[i + 2][0] - 2.0 * waypoints[i + 1][0] + waypoints[i][0]),
                    6.0 * (waypoints[i + 2][1] - 2.0 * waypoints[i + 1][1] + waypoints[i][1]),
                ];
                let denom = if i == 0 { 4.0 } else { 4.0 - c[i - 1] };
                c[i] = 1.0 / denom;
                for a in 0..2 {
                    let prev = if i == 0 { 0.0 } else { d[i - 1][a] };
                    d[i][a] = (rhs[a] - prev) / denom;
                }
            }
            for i in (0..k).rev() {
                for a in 0..2 {
                    let next = if i + 1 < k { m[i + 2][a] } else { 0.0 };
                    m[i + 1][a] = d[i][a] - c[i] * next;
                }
            }
        }
        let spline = Self {
            pts: waypoints.to_vec(),
            m,
        };
        spline.check_regular()?;
        Ok(spline)
    }

    /// Most waypoints accepted.
    pub const MAX_WAYPOINTS: usize = 100_000;

    /// `‖P_d′(ζ)‖` must stay away from zero on every segment, or ζ̇ = U_d/‖P_d′‖ (Eq. 8) blows up: a
    /// natural spline through a reversal such as `[0,0] → [10,0] → [0,0]` has a cusp with `P_d′ = 0`.
    /// The speed on a segment is sampled at 64 points and every local minimum refined by golden-section
    /// search; the minimum must exceed 10⁻³ × the shorter adjacent chord.
    fn check_regular(&self) -> Result<(), ConfigError> {
        const N: usize = 64;
        for i in 0..self.pts.len() - 1 {
            let speed = |t: f64| self.segment(i, t).speed();
            let chord = {
                let (a, b) = (self.pts[i], self.pts[i + 1]);
                (b[0] - a[0]).hypot(b[1] - a[1])
            };
            let v: Vec<f64> = (0..=N).map(|k| speed(k as f64 / N as f64)).collect();
            let mut min = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let mut at = 0.0;
            for k in 1..N {
                if v[k] <= v[k - 1] && v[k] <= v[k + 1] {
                    let (mut lo, mut hi) = ((k - 1) as f64 / N as f64, (k + 1) as f64 / N as f64);
                    let g = 0.5 * (5f64.sqrt() - 1.0);
                    for _ in 0..60 {
                        let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
                        if speed(a) < speed(b) {
                            hi = b;
                        } else {
                            lo = a;
                        }
                    }
                    let t = 0.5 * (lo + hi);
                    if speed(t) < min {
                        min = speed(t);
                        at = t;
                    }
                }
            }
            // NaN-safe: a NaN minimum fails too.
            if min.is_nan() || min <= 1e-3 * chord {
                return Err(ConfigError::Invalid {
                    field: format!("path.waypoints[{}]", i + 1),
                    message: format!(
                        "the spline's derivative norm falls to {min:.3e} m per unit zeta at zeta = {:.4} \
                         (a cusp: the path reverses); it must stay > 1e-3 x the segment length {chord:.3e} m",
                        i as f64 + at
                    ),
                });
            }
        }
        Ok(())
    }

    /// The waypoints.
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.pts
    }

    fn segment(&self, i: usize, t: f64) -> PathPoint {
        let (p0, p1, m0, m1) = (self.pts[i], self.pts[i + 1], self.m[i], self.m[i + 1]);
        let mut out = PathPoint {
            p: [0.0; 2],
            d1: [0.0; 2],
            d2: [0.0; 2],
        };
        for a in 0..2 {
            let u = 1.0 - t;
            out.p[a] = m0[a] / 6.0 * u * u * u
                + m1[a] / 6.0 * t * t * t
                + (p0[a] - m0[a] / 6.0) * u
                + (p1[a] - m1[a] / 6.0) * t;
            out.d1[a] = -m0[a] / 2.0 * u * u + m1[a] / 2.0 * t * t - (p0[a] - m0[a] / 6.0)
                + (p1[a] - m1[a] / 6.0);
            out.d2[a] = m0[a] * u + m1[a] * t;
        }
        out
    }
}

impl Path for WaypointSpline {
    fn eval(&self, zeta: f64) -> PathPoint {
        let last = (self.pts.len() - 1) as f64;
        if zeta < 0.0 || zeta > last {
            // Tangent-line extension.
            let (z0, end) = if zeta < 0.0 {
                (0.0, self.segment(0, 0.0))
            } else {
                (last, self.segment(self.pts.len() - 2, 1.0))
            };
            let dz = zeta - z0;
            return PathPoint {
                p: [end.p[0] + dz * end.d1[0], end.p[1] + dz * end.d1[1]],
                d1: end.d1,
                d2: [0.0, 0.0],
            };
        }
        let i = (zeta.floor() as usize).min(self.pts.len() - 2);
        self.segment(i, zeta - i as f64)
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, (self.pts.len() - 1) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_check(path: &dyn Path, zs: &[f64]) {
        let h = 1e-5;
        for &z in zs {
            let (a, b, c) = (path.eval(z - h), path.eval(z), path.eval(z + h));
            for k in 0..2 {
                assert!(
                    ((c.p[k] - a.p[k]) / (2.0 * h) - b.d1[k]).abs() < 1e-6,
                    "d1 at {z}"
                );
                assert!(
                    ((c.d1[k] - a.d1[k]) / (2.0 * h) - b.d2[k]).abs() < 1e-5,
                    "d2 at {z}"
                );
            }
        }
    }

    #[test]
    fn circle_curvature_is_inverse_radius_and_derivatives_consistent() {
        let c = Circle::new([0.0, 0.0], 30.0).unwrap();
        for z in [0.0, 0.4, 2.0, 5.5] {
            assert!((c.eval(z).curvature() - 1.0 / 30.0).abs() < 1e-14);
            assert!((c.eval(z).zeta_rate(0.5) - 0.5 / 30.0).abs() < 1e-15);
        }
        assert!((c.eval(0.0).gamma() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        fd_check(&c, &[0.0, 1.0, 3.0]);
    }

    #[test]
    fn line_and_lemniscate_derivatives_consistent() {
        fd_check(
            &StraightLine {
                start: [1.0, 2.0],
                course: 0.3,
            },
            &[0.0, 10.0],
        );
        let l = Lemniscate {
            center: [0.0, 0.0],
            a: 40.0,
            b: 30.0,
        };
        fd_check(&l, &[0.1, 1.0, 2.5, 4.0]);
        assert_eq!(
            StraightLine {
                start: [0.0, 0.0],
                course: 1.0
            }
            .eval(3.0)
            .curvature(),
            0.0
        );
    }

    #[test]
    fn spline_interpolates_and_is_c2_at_knots() {
        let wp = [
            [0.0, 0.0],
            [20.0, 5.0],
            [40.0, -5.0],
            [60.0, 10.0],
            [70.0, 30.0],
        ];
        let s = WaypointSpline::new(&wp).unwrap();
        for (i, w) in wp.iter().enumerate() {
            let p = s.eval(i as f64).p;
            assert!((p[0] - w[0]).abs() < 1e-12 && (p[1] - w[1]).abs() < 1e-12);
        }
        // Continuity of value, first and second derivative across each interior knot.
        for i in 1..wp.len() - 1 {
            let left = s.segment(i - 1, 1.0);
            let right = s.segment(i, 0.0);
            for k in 0..2 {
                assert!((left.p[k] - right.p[k]).abs() < 1e-10);
                assert!((left.d1[k] - right.d1[k]).abs() < 1e-10, "C1 at knot {i}");
                assert!((left.d2[k] - right.d2[k]).abs() < 1e-10, "C2 at knot {i}");
            }
        }
        // Natural end conditions.
        assert!(s.eval(0.0).d2[0].abs() < 1e-12 && s.eval(4.0).d2[1].abs() < 1e-12);
        fd_check(&s, &[0.3, 1.7, 3.2]);
        assert!(WaypointSpline::new(&[[0.0, 0.0]]).is_err());
        assert!(WaypointSpline::new(&[[0.0, 0.0], [0.0, 0.0]]).is_err());
    }

    #[test]
    fn spline_with_a_cusp_is_rejected() {
        // Out and back along a line: by symmetry P′ = 0 at the middle knot (ζ = 1), so Eq. (8) has no
        // finite ζ̇ there. A detour that turns keeps P′ ≠ 0 and is accepted.
        let e = WaypointSpline::new(&[[0.0, 0.0], [10.0, 0.0], [0.0, 0.0]]).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("path.waypoints[") && msg.contains("cusp"),
            "{msg}"
        );
        let reversal_point = WaypointSpline::new(&[[0.0, 0.0], [10.0, 0.0], [0.0, 0.01]]);
        assert!(reversal_point.is_err(), "near-cusp must be rejected too");
        assert!(WaypointSpline::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]).is_ok());
    }
}
