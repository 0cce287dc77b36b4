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
    /// The straight legs the path was made from, if it is a waypoint route ([`FilletedPolyline`]): the
    /// LOS laws then switch between the legs (MSS style) instead of projecting on the smooth path.
    fn legs(&self) -> Option<Legs<'_>> {
        None
    }
    /// Where an open path ends: `Some(ζ_end)` for a path with a finite end that is not closed (spline,
    /// polyline), `None` otherwise. The reference point stops there ([`crate::sim::MissionSettings`]).
    fn end(&self) -> Option<f64> {
        let (_, hi) = self.domain();
        (self.period().is_none() && hi.is_finite()).then_some(hi)
    }
    /// `(‖P_d′(ζ)‖, κ(ζ))` ([`PathPoint::speed`], [`PathPoint::curvature`]): all that the parameter
    /// rate (Eq. 8) and the tangent's turn rate need. The default evaluates the path; a path whose
    /// speed and curvature have a closed form overrides it — the LNMPC's horizon prediction asks for
    /// them 8 times per stage, 400 times per guidance step.
    fn speed_and_curvature(&self, zeta: f64) -> (f64, f64) {
        let p = self.eval(zeta);
        (p.speed(), p.curvature())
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
    /// `‖P′‖ = R`, `κ = 1/R` at every ζ (the evaluated form gives `R√(sin² + cos²)` and
    /// `R²(sin² + cos²)/‖P′‖³`, the same to rounding, after a `sin_cos` and a `hypot`).
    fn speed_and_curvature(&self, _zeta: f64) -> (f64, f64) {
        (self.radius, 1.0 / self.radius)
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
    /// ζ is arc length: `‖P′‖ = 1`, `κ = 0`.
    fn speed_and_curvature(&self, _zeta: f64) -> (f64, f64) {
        (1.0, 0.0)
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

/// How the knots `ζ_i` of a [`WaypointSpline`] are spaced: `ζ_{i+1} − ζ_i = ‖w_{i+1} − w_i‖^α`.
///
/// `uniform` (α = 0, ζ is the waypoint index) swings wide where consecutive legs differ in length;
/// `chord-length` (α = 1, ζ ≈ arc length in m) keeps ζ close to arc length but swings as wide on routes
/// where long legs meet short ones (a lawn-mower survey); `centripetal` (α = ½, the default) follows
/// such routes most closely (Lee 1989, "Choosing nodes in parametric curve interpolation",
/// *Computer-Aided Design* 21(6)): on a lawn-mower route with lanes up to 20 times their spacing `d`
/// it stays within the waypoints' convex hull grown by `d` (measured: ≤ 0.83 d; uniform and
/// chord-length up to 3.8 d; `tests/paths.rs`). No cubic interpolant stays near the hull through
/// reversals in general: for straight legs use the polyline path ([`FilletedPolyline`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Knots {
    /// Unit spacing: ζ is the waypoint index (the original behaviour).
    Uniform,
    /// Spacing = chord length: ζ is close to arc length (m).
    ChordLength,
    /// Spacing = √(chord length) (the default).
    #[default]
    Centripetal,
}

impl Knots {
    fn spacing(self, chord: f64) -> f64 {
        match self {
            Knots::Uniform => 1.0,
            Knots::ChordLength => chord,
            Knots::Centripetal => chord.sqrt(),
        }
    }
}

/// C² cubic spline through waypoints with *natural* end conditions (zero second derivative at the
/// ends), parametrised by knots `ζ_0 = 0 < ζ_1 < … < ζ_{n−1}` spaced as [`Knots`] says. Beyond the ends
/// the path continues as the tangent line, so ζ may run past the last waypoint (but see the end of an
/// open path in [`crate::sim`]).
///
/// On segment `i` with `h = ζ_{i+1} − ζ_i`, `A = (ζ_{i+1} − ζ)/h`, `B = 1 − A` (de Boor 1978, Ch. IV):
/// `P(ζ) = A w_i + B w_{i+1} + ((A³ − A) M_i + (B³ − B) M_{i+1}) h²/6` with the knot second derivatives
/// `M` from `h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6((w_{i+1} − w_i)/h_i − (w_i − w_{i−1})/h_{i−1})`.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointSpline {
    pts: Vec<[f64; 2]>,
    /// Knots ζ_i.
    knots: Vec<f64>,
    /// Second derivatives at the knots (per axis), from the tridiagonal system.
    m: Vec<[f64; 2]>,
}

impl WaypointSpline {
    /// Spline through `waypoints` (m) with unit knot spacing (ζ = waypoint index). Needs ≥ 2 distinct
    /// consecutive points.
    pub fn new(waypoints: &[[f64; 2]]) -> Result<Self, ConfigError> {
        Self::with_knots(waypoints, Knots::Uniform)
    }

    /// Spline through `waypoints` (m) with the given knot spacing.
    pub fn with_knots(waypoints: &[[f64; 2]], knots: Knots) -> Result<Self, ConfigError> {
        let n = waypoints.len();
        check_waypoints(waypoints, Self::MAX_WAYPOINTS)?;
        let mut t = vec![0.0; n];
        for i in 1..n {
            let (a, b) = (waypoints[i - 1], waypoints[i]);
            t[i] = t[i - 1] + knots.spacing((b[0] - a[0]).hypot(b[1] - a[1]));
        }
        let h = |i: usize| t[i + 1] - t[i];
        // Thomas algorithm on the interior knots 1..n−2 (diagonally dominant: no pivoting needed).
        let mut m = vec![[0.0; 2]; n];
        if n > 2 {
            let k = n - 2;
            let mut c = vec![0.0; k];
            let mut d = vec![[0.0; 2]; k];
            for j in 0..k {
                let i = j + 1;
                let (hl, hr) = (h(i - 1), h(i));
                let rhs = [
                    6.0 * ((waypoints[i + 1][0] - waypoints[i][0]) / hr
                        - (waypoints[i][0] - waypoints[i - 1][0]) / hl),
                    6.0 * ((waypoints[i + 1][1] - waypoints[i][1]) / hr
                        - (waypoints[i][1] - waypoints[i - 1][1]) / hl),
                ];
                let diag = 2.0 * (hl + hr);
                let denom = if j == 0 { diag } else { diag - hl * c[j - 1] };
                c[j] = hr / denom;
                for a in 0..2 {
                    let prev = if j == 0 { 0.0 } else { hl * d[j - 1][a] };
                    d[j][a] = (rhs[a] - prev) / denom;
                }
            }
            for j in (0..k).rev() {
                for a in 0..2 {
                    let next = if j + 1 < k { m[j + 2][a] } else { 0.0 };
                    m[j + 1][a] = d[j][a] - c[j] * next;
                }
            }
        }
        let spline = Self {
            pts: waypoints.to_vec(),
            knots: t,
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
    /// search; the minimum must exceed 10⁻³ × the segment's mean speed (chord / knot spacing).
    fn check_regular(&self) -> Result<(), ConfigError> {
        const N: usize = 64;
        for i in 0..self.pts.len() - 1 {
            let speed = |t: f64| self.segment(i, t).speed();
            let chord = {
                let (a, b) = (self.pts[i], self.pts[i + 1]);
                (b[0] - a[0]).hypot(b[1] - a[1])
            };
            let mean = chord / (self.knots[i + 1] - self.knots[i]);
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
            if min.is_nan() || min <= 1e-3 * mean {
                let z = self.knots[i] + at * (self.knots[i + 1] - self.knots[i]);
                return Err(ConfigError::Invalid {
                    field: format!("path.waypoints[{}]", i + 1),
                    message: format!(
                        "the spline's derivative norm falls to {min:.3e} m per unit zeta at zeta = {z:.4} \
                         (a cusp: the path reverses); it must stay > 1e-3 x the segment's mean {mean:.3e}"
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

    /// The knots ζ_i (ζ at each waypoint).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Segment `i` at local fraction `f ∈ [0, 1]` (derivatives with respect to ζ).
    fn segment(&self, i: usize, f: f64) -> PathPoint {
        let (p0, p1, m0, m1) = (self.pts[i], self.pts[i + 1], self.m[i], self.m[i + 1]);
        let h = self.knots[i + 1] - self.knots[i];
        let (a, b) = (1.0 - f, f);
        let mut out = PathPoint {
            p: [0.0; 2],
            d1: [0.0; 2],
            d2: [0.0; 2],
        };
        for k in 0..2 {
            out.p[k] = a * p0[k]
                + b * p1[k]
                + ((a * a * a - a) * m0[k] + (b * b * b - b) * m1[k]) * h * h / 6.0;
            out.d1[k] = (p1[k] - p0[k]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0[k]
                + (3.0 * b * b - 1.0) / 6.0 * h * m1[k];
            out.d2[k] = a * m0[k] + b * m1[k];
        }
        out
    }
}

/// Count, finiteness and distinct consecutive points of a waypoint list (errors name `path.waypoints[i]`).
fn check_waypoints(waypoints: &[[f64; 2]], max: usize) -> Result<(), ConfigError> {
    let n = waypoints.len();
    if n > max {
        return Err(ConfigError::Invalid {
            field: "path.waypoints".into(),
            message: format!("{n} waypoints given; at most {max} are accepted"),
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
    Ok(())
}

impl Path for WaypointSpline {
    fn eval(&self, zeta: f64) -> PathPoint {
        let n = self.pts.len();
        let last = self.knots[n - 1];
        if zeta < 0.0 || zeta > last {
            // Tangent-line extension.
            let (z0, end) = if zeta < 0.0 {
                (0.0, self.segment(0, 0.0))
            } else {
                (last, self.segment(n - 2, 1.0))
            };
            let dz = zeta - z0;
            return PathPoint {
                p: [end.p[0] + dz * end.d1[0], end.p[1] + dz * end.d1[1]],
                d1: end.d1,
                d2: [0.0, 0.0],
            };
        }
        // Segment i with knots[i] ≤ ζ (the last segment includes ζ = ζ_{n−1}).
        let i = self
            .knots
            .partition_point(|&k| k <= zeta)
            .saturating_sub(1)
            .min(n - 2);
        let h = self.knots[i + 1] - self.knots[i];
        self.segment(i, (zeta - self.knots[i]) / h)
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, self.knots[self.pts.len() - 1])
    }
}

/// Straight legs through waypoints, for the LOS laws' waypoint switching ([`Path::legs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Legs<'a> {
    /// The waypoints (m), ≥ 2.
    pub waypoints: &'a [[f64; 2]],
    /// Radius of acceptance `R_switch` (m) of the switching rule.
    pub acceptance_radius: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// From `start` along the unit vector `dir`.
    Line { start: [f64; 2], dir: [f64; 2] },
    /// Arc about `center` of radius `r`, starting at angle `phi0` (atan2 of the radius vector), turning
    /// with sign `sigma` (+1 towards increasing γ).
    Arc {
        center: [f64; 2],
        r: f64,
        phi0: f64,
        sigma: f64,
    },
}

/// A route of straight legs through waypoints, joined by circular fillets of one radius: the path a
/// survey planner produces, made C¹ (continuous tangent) so that the VRP laws have γ_d and a curvature
/// (`0` on the legs, `±1/R` on the fillets). ζ is arc length (m), ζ ∈ [0, length].
///
/// At an interior waypoint `w_i` where the route turns by `θ_i` (the angle between the incoming and
/// outgoing legs), the fillet is tangent to both legs at the distance `T_i = R·tan(θ_i/2)` from `w_i`;
/// it needs `T_i + T_{i+1}` to fit on the leg between, `T_1` on the first leg and `T_{n−2}` on the last
/// (the waypoints themselves are then not on the path: it cuts each corner by `R(1/cos(θ/2) − 1)`). The
/// straight legs themselves are kept for the LOS laws ([`Path::legs`]), which switch between them.
#[derive(Debug, Clone, PartialEq)]
pub struct FilletedPolyline {
    pts: Vec<[f64; 2]>,
    radius: f64,
    acceptance_radius: f64,
    /// Pieces and the arc length at which each starts; a last entry holds the total length.
    pieces: Vec<(f64, Piece)>,
    length: f64,
}

/// Largest turn accepted at a waypoint (deg): a sharper turn back makes `tan(θ/2)` and so the fillet's
/// tangent length explode.
pub const MAX_TURN_DEG: f64 = 179.0;

impl FilletedPolyline {
    /// Legs through `waypoints` (m) joined by fillets of `radius` (m); `acceptance_radius` (m) is the
    /// LOS laws' `R_switch`, which (as in MSS) must be below every leg's length.
    pub fn new(
        waypoints: &[[f64; 2]],
        radius: f64,
        acceptance_radius: f64,
    ) -> Result<Self, ConfigError> {
        check_waypoints(waypoints, WaypointSpline::MAX_WAYPOINTS)?;
        ConfigError::require_in_range(
            "path.fillet_radius",
            radius,
            MIN_PATH_SCALE,
            MAX_COORDINATE,
        )?;
        ConfigError::require_in_range(
            "path.acceptance_radius",
            acceptance_radius,
            0.0,
            MAX_COORDINATE,
        )?;
        let n = waypoints.len();
        let sub = |a: [f64; 2], b: [f64; 2]| [b[0] - a[0], b[1] - a[1]];
        let len: Vec<f64> = (0..n - 1)
            .map(|i| {
                let d = sub(waypoints[i], waypoints[i + 1]);
                d[0].hypot(d[1])
            })
            .collect();
        let dir: Vec<[f64; 2]> = (0..n - 1)
            .map(|i| {
                let d = sub(waypoints[i], waypoints[i + 1]);
                [d[0] / len[i], d[1] / len[i]]
            })
            .collect();
        let min_leg = len.iter().cloned().fold(f64::INFINITY, f64::min);
        if acceptance_radius >= min_leg {
            return Err(ConfigError::Invalid {
                field: "path.acceptance_radius".into(),
                message: format!(
                    "{acceptance_radius} m must be below the shortest leg ({min_leg:.3} m) for the waypoint switching"
                ),
            });
        }
        // Tangent lengths T_i at the interior waypoints (0 at the ends).
        let mut tl = vec![0.0; n];
        let mut turn = vec![(0.0, 0.0); n]; // (θ, σ)
        for i in 1..n - 1 {
            let (a, b) = (dir[i - 1], dir[i]);
            let cross = a[0] * b[1] - a[1] * b[0];
            let dot = a[0] * b[0] + a[1] * b[1];
            let theta = cross.abs().atan2(dot);
            if theta.to_degrees() > MAX_TURN_DEG {
                return Err(ConfigError::Invalid {
                    field: format!("path.waypoints[{i}]"),
                    message: format!(
                        "the route turns by {:.2} deg here; at most {MAX_TURN_DEG} deg can be filleted",
                        theta.to_degrees()
                    ),
                });
            }
            tl[i] = radius * (0.5 * theta).tan();
            turn[i] = (theta, if cross >= 0.0 { 1.0 } else { -1.0 });
        }
        for i in 0..n - 1 {
            if tl[i] + tl[i + 1] > len[i] * (1.0 + 1e-12) {
                // The largest radius that fits on this leg.
                let k = |j: usize| (0.5 * turn[j].0).tan();
                let rmax = len[i] / (k(i) + k(i + 1));
                return Err(ConfigError::Invalid {
                    field: "path.fillet_radius".into(),
                    message: format!(
                        "{radius} m is too large for the leg from waypoint {i} to {} ({:.3} m long): the \
                         fillets need {:.3} m of it; at most {rmax:.3} m fits",
                        i + 1,
                        len[i],
                        tl[i] + tl[i + 1]
                    ),
                });
            }
        }
        let mut pieces = Vec::new();
        let mut s = 0.0;
        for i in 0..n - 1 {
            let d = dir[i];
            let start = [
                waypoints[i][0] + tl[i] * d[0],
                waypoints[i][1] + tl[i] * d[1],
            ];
            let straight = len[i] - tl[i] - tl[i + 1];
            if straight > 0.0 {
                pieces.push((s, Piece::Line { start, dir: d }));
                s += straight;
            }
            let j = i + 1;
            if j < n - 1 && tl[j] > 0.0 {
                let (theta, sigma) = turn[j];
                let entry = [
                    waypoints[j][0] - tl[j] * d[0],
                    waypoints[j][1] - tl[j] * d[1],
                ];
                // Centre: a quarter turn from the heading, towards the turn.
                let center = [
                    entry[0] - sigma * radius * d[1],
                    entry[1] + sigma * radius * d[0],
                ];
                let phi0 = (entry[1] - center[1]).atan2(entry[0] - center[0]);
                pieces.push((
                    s,
                    Piece::Arc {
                        center,
                        r: radius,
                        phi0,
                        sigma,
                    },
                ));
                s += radius * theta;
            }
        }
        Ok(Self {
            pts: waypoints.to_vec(),
            radius,
            acceptance_radius,
            pieces,
            length: s,
        })
    }

    /// The waypoints (m).
    pub fn waypoints(&self) -> &[[f64; 2]] {
        &self.pts
    }

    /// The fillet radius (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Total arc length (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Arc length at which each piece starts, and whether it is a fillet (for tests and plots).
    pub fn breakpoints(&self) -> Vec<(f64, bool)> {
        self.pieces
            .iter()
            .map(|(s, p)| (*s, matches!(p, Piece::Arc { .. })))
            .collect()
    }

    fn piece_at(&self, s: f64, k: usize) -> PathPoint {
        let (s0, piece) = self.pieces[k];
        let ds = s - s0;
        match piece {
            Piece::Line { start, dir } => PathPoint {
                p: [start[0] + ds * dir[0], start[1] + ds * dir[1]],
                d1: dir,
                d2: [0.0, 0.0],
            },
            Piece::Arc {
                center,
                r,
                phi0,
                sigma,
            } => {
                let phi = phi0 + sigma * ds / r;
                let (sn, cs) = phi.sin_cos();
                PathPoint {
                    p: [center[0] + r * cs, center[1] + r * sn],
                    d1: [-sigma * sn, sigma * cs],
                    d2: [-cs / r, -sn / r],
                }
            }
        }
    }
}

impl Path for FilletedPolyline {
    fn eval(&self, zeta: f64) -> PathPoint {
        // Beyond the ends: the first / last leg's straight line (tangent-line extension).
        let last = self.pieces.len() - 1;
        let k = if zeta <= 0.0 {
            0
        } else {
            self.pieces
                .partition_point(|(s0, _)| *s0 <= zeta)
                .saturating_sub(1)
                .min(last)
        };
        let pt = self.piece_at(zeta, k);
        if zeta > self.length {
            // The last piece is the last leg's straight part (or, with no straight part, an arc whose
            // end tangent is the last leg's direction): continue along that leg.
            let end = self.piece_at(self.length, k);
            let dir = {
                let (a, b) = (self.pts[self.pts.len() - 2], self.pts[self.pts.len() - 1]);
                let l = (b[0] - a[0]).hypot(b[1] - a[1]);
                [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
            };
            let dz = zeta - self.length;
            return PathPoint {
                p: [end.p[0] + dz * dir[0], end.p[1] + dz * dir[1]],
                d1: dir,
                d2: [0.0, 0.0],
            };
        }
        if zeta < 0.0 {
            let d = {
                let (a, b) = (self.pts[0], self.pts[1]);
                let l = (b[0] - a[0]).hypot(b[1] - a[1]);
                [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
            };
            return PathPoint {
                p: [self.pts[0][0] + zeta * d[0], self.pts[0][1] + zeta * d[1]],
                d1: d,
                d2: [0.0, 0.0],
            };
        }
        pt
    }
    fn domain(&self) -> (f64, f64) {
        (0.0, self.length)
    }
    fn legs(&self) -> Option<Legs<'_>> {
        Some(Legs {
            waypoints: &self.pts,
            acceptance_radius: self.acceptance_radius,
        })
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
    fn closed_form_speed_and_curvature_match_the_evaluated_path() {
        // The overrides against the trait's default (evaluate, then PathPoint::speed/curvature).
        let circle = Circle::new([3.0, -4.0], 30.0).unwrap();
        let line = StraightLine {
            start: [1.0, 2.0],
            course: 0.7,
        };
        let mut rng = crate::math::Rng::new(29);
        for _ in 0..2000 {
            let z = rng.uniform_in(-100.0, 100.0);
            for path in [&circle as &dyn Path, &line] {
                let (s, k) = path.speed_and_curvature(z);
                let p = path.eval(z);
                assert!(
                    (s - p.speed()).abs() <= 4.0 * f64::EPSILON * s,
                    "{path:?} {z}"
                );
                assert!(
                    (k - p.curvature()).abs() <= 4.0 * f64::EPSILON * k.abs(),
                    "{path:?} {z}: {k} vs {}",
                    p.curvature()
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
