//! Navigation filters: [`PositionFilter`], the horizontal position by dead reckoning on the
//! measured ground velocity, corrected by position fixes that may arrive late (a linear Kalman
//! filter, the same on both axes); and [`HeadingFilter`], a rate gyro integrated and corrected by a
//! compass, its bias estimated (its own docs have the model).
//!
//! A GNSS or USBL fix comes at ≈ 1 Hz with ≈ 1 m of noise; a DVL gives the ground velocity at
//! 10 Hz with ≈ 1 cm/s. Handing the guidance law the newest fix unchanged (zero-order hold) makes
//! its position input jump by the fix noise once a second; the law turns every jump into a command
//! step. Integrating the DVL between fixes and blending each fix in with a Kalman gain is what a
//! vehicle's navigation system does (Fossen 2021, *Handbook of Marine Craft Hydrodynamics and
//! Motion Control*, 2nd ed., the chapters on sensor fusion and aided navigation; here without the
//! inertial part: the DVL is the velocity source). `docs/sensors.md`, "Navigation filter", has the measured effect.
//!
//! **Model** (per NED axis, p the position):
//!
//! ```text
//! prediction   ṗ = v_NED + w,   v_NED = R(ψ_m) [u_m, v_m]ᵀ   (measured heading and ground velocity)
//!              E[w wᵀ] = q I δ(t),   q = (σ_v² + ‖v‖² σ_ψ²) · T_v      (m²/s)
//! correction   z = p(t_f) + e,  E[e eᵀ] = σ_p² I                  (a fix taken at t_f ≤ now)
//!              K = P⁻(t_f) / (P⁻(t_f) + σ_p²),  p̂ ← p̂ + K (z − p̂(t_f)),  P⁺(t_f) = (1 − K) P⁻(t_f)
//! ```
//!
//! The prediction is integrated by the trapezoidal rule between consecutive velocity samples, at
//! the times the samples were taken (the caller says when; [`PositionFilter::estimate_at`]
//! extrapolates to the instant of use, which is later by the velocity sensor's latency).
//!
//! `q`: white noise of standard deviation σ per velocity sample of period T_v integrates to a random
//! walk of intensity σ²·T_v; a heading error σ_ψ turns the velocity by ‖v‖σ_ψ across it. The
//! covariance is kept isotropic (the heading term acts only across the velocity, so it is
//! conservative along it). A fix that arrives late is blended in at the time it was taken: the
//! prediction is additive, so the correction of p̂(t_f) carries unchanged to p̂(now), and
//! P(now) = P⁺(t_f) + ∫_{t_f}^{now} q dt. The estimate and the accumulated process variance at the
//! last propagation times are kept in a delay line allocated once ([`PositionFilter::new`]).
//!
//! Without a velocity (no DVL) there is nothing to dead-reckon on: the caller should
//! [`PositionFilter::reset`] before each fix, which makes the estimate the fix itself.

use crate::math::ssa;
use crate::ConfigError;
use std::collections::VecDeque;

/// A filter input that is not finite is refused (the state is left as it was), naming it.
fn require_finite(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            field: format!("navigation.{field}"),
            message: format!("not finite: {values:?}"),
        })
    }
}

/// Both filters' `navigation.heading_sigma` (rad), in [0, 2π].
fn validate_heading_sigma(value: f64) -> Result<(), ConfigError> {
    ConfigError::require_in_range_unit(
        "navigation.heading_sigma",
        value,
        0.0,
        std::f64::consts::TAU,
        "rad",
    )
}

/// Noise parameters of [`PositionFilter`], SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionFilterParams {
    /// Standard deviation of a position fix per axis, σ_p (m), in [0, 100].
    pub fix_sigma: f64,
    /// Standard deviation of one ground-velocity sample per axis, σ_v (m/s), in [0, 10].
    pub velocity_sigma: f64,
    /// Standard deviation of the heading used to rotate the velocity into NED, σ_ψ (rad), in [0, 2π].
    pub heading_sigma: f64,
    /// Sample period of the ground velocity, T_v (s), in (0, 100]: the correlation time of its noise.
    pub velocity_period: f64,
}

impl PositionFilterParams {
    /// Check every field (names as `navigation.<field>`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::require_in_range_unit(
            "navigation.fix_sigma",
            self.fix_sigma,
            0.0,
            100.0,
            "m",
        )?;
        ConfigError::require_in_range_unit(
            "navigation.velocity_sigma",
            self.velocity_sigma,
            0.0,
            10.0,
            "m/s",
        )?;
        validate_heading_sigma(self.heading_sigma)?;
        ConfigError::require_in_range_unit(
            "navigation.velocity_period",
            self.velocity_period,
            f64::MIN_POSITIVE,
            100.0,
            "s",
        )
    }

    /// Process-noise intensity q (m²/s per axis) at the NED velocity `v` (m/s): module docs.
    pub fn process_noise(&self, v: [f64; 2]) -> f64 {
        let speed2 = v[0] * v[0] + v[1] * v[1];
        (self.velocity_sigma.powi(2) + speed2 * self.heading_sigma.powi(2)) * self.velocity_period
    }
}

/// One propagation time in the delay line.
#[derive(Debug, Clone, Copy)]
struct Entry {
    t: f64,
    /// Dead-reckoned displacement from the filter's start to `t` (m, NED).
    d: [f64; 2],
    /// ∫ q dt from the filter's start to `t` (m²).
    q_acc: f64,
}

/// The filter's state (module docs for the equations).
///
/// The estimate is kept as the dead-reckoned displacement plus an offset, p̂(t) = d(t) + o: the
/// prediction moves only d, a correction only o, so a late fix needs d at the time it was taken
/// and nothing recorded after it changes.
#[derive(Debug, Clone)]
pub struct PositionFilter {
    params: PositionFilterParams,
    /// Displacement at the newest propagation time; `None` before the first call.
    now: Option<Entry>,
    /// NED velocity held since `now.t` (m/s).
    velocity: [f64; 2],
    /// `None` before the first fix.
    offset: Option<[f64; 2]>,
    /// Variance right after the last correction (m²) and ∫ q dt up to that fix's time.
    p_plus: f64,
    q_at_fix: f64,
    history: VecDeque<Entry>,
}

impl PositionFilter {
    /// A filter with the noise `params` whose delay line holds `history_len` ≥ 1 propagation times:
    /// enough for the longest fix latency divided by the shortest interval between
    /// [`PositionFilter::propagate`] calls, plus one. A fix older than the delay line is blended in
    /// at the oldest time held.
    pub fn new(params: PositionFilterParams, history_len: usize) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self {
            params,
            now: None,
            velocity: [0.0; 2],
            offset: None,
            p_plus: 0.0,
            q_at_fix: 0.0,
            history: VecDeque::with_capacity(history_len.max(1)),
        })
    }

    /// Forget everything: the next fix becomes the estimate.
    pub fn reset(&mut self) {
        self.now = None;
        self.velocity = [0.0; 2];
        self.offset = None;
        self.history.clear();
    }

    /// The position estimate `[x, y]` (m, NED) at the newest propagation time, `None` before the
    /// first fix.
    pub fn estimate(&self) -> Option<[f64; 2]> {
        let (o, e) = (self.offset?, self.now?);
        Some([o[0] + e.d[0], o[1] + e.d[1]])
    }

    /// The estimate extrapolated to time `t` (s) on the newest velocity (a velocity sample is
    /// older than the instant it is used at by its latency), `None` before the first fix. A `t`
    /// before the newest propagation time gives [`PositionFilter::estimate`].
    pub fn estimate_at(&self, t: f64) -> Option<[f64; 2]> {
        let (o, e) = (self.offset?, self.now?);
        let dt = (t - e.t).max(0.0);
        Some([
            o[0] + e.d[0] + self.velocity[0] * dt,
            o[1] + e.d[1] + self.velocity[1] * dt,
        ])
    }

    /// The estimate's variance per axis (m²), `None` before the first fix.
    pub fn variance(&self) -> Option<f64> {
        self.offset?;
        Some(self.p_plus + self.now?.q_acc - self.q_at_fix)
    }

    /// Dead-reckon to time `t` (s), where the NED ground velocity is `velocity_ned` (m/s): the
    /// interval since the previous call by the trapezoidal rule on the two velocities. (Holding the
    /// older one over the interval instead is first order: on a turn of radius ρ at speed U it
    /// drifts by U²·Δt/(2ρ) per second towards the outside, 1.7 mm/s for Blucy on the paper's
    /// circle at 10 Hz, which the ≈ 200 s correction time of a 1 Hz, 0.7 m fix turns into a
    /// decimetre of bias.) A `t` not after the newest propagation time moves nothing; a value that
    /// is not finite is refused.
    pub fn propagate(&mut self, t: f64, velocity_ned: [f64; 2]) -> Result<(), ConfigError> {
        require_finite("t", &[t])?;
        require_finite("velocity_ned", &velocity_ned)?;
        match self.now {
            None => self.start(t),
            Some(mut e) if t > e.t => {
                let dt = t - e.t;
                let v = [
                    0.5 * (self.velocity[0] + velocity_ned[0]),
                    0.5 * (self.velocity[1] + velocity_ned[1]),
                ];
                e.d[0] += v[0] * dt;
                e.d[1] += v[1] * dt;
                e.q_acc += self.params.process_noise(v) * dt;
                e.t = t;
                self.now = Some(e);
                self.push(e);
            }
            Some(_) => {}
        }
        self.velocity = velocity_ned;
        Ok(())
    }

    /// Blend in the fix `z` (m, NED) taken at `t_fix` (s); the caller propagates first (a fix taken
    /// after the newest propagation time is compared with the estimate extrapolated to it). The first
    /// fix (or the first after a reset) becomes the estimate, with variance σ_p². A value that is
    /// not finite is refused.
    pub fn correct(&mut self, t_fix: f64, z: [f64; 2]) -> Result<(), ConfigError> {
        require_finite("t_fix", &[t_fix])?;
        require_finite("z", &z)?;
        if self.now.is_none() {
            self.start(t_fix);
        }
        let at = self.at(t_fix);
        let r = self.params.fix_sigma.powi(2);
        match self.offset {
            None => {
                self.offset = Some([z[0] - at.d[0], z[1] - at.d[1]]);
                self.p_plus = r;
            }
            Some(o) => {
                let p_minus = self.p_plus + (at.q_acc - self.q_at_fix).max(0.0);
                // σ_p = 0 and no process noise: the fix is exact, take it.
                let k = if p_minus + r > 0.0 {
                    p_minus / (p_minus + r)
                } else {
                    1.0
                };
                self.offset = Some([
                    o[0] + k * (z[0] - (o[0] + at.d[0])),
                    o[1] + k * (z[1] - (o[1] + at.d[1])),
                ]);
                self.p_plus = (1.0 - k) * p_minus;
            }
        }
        self.q_at_fix = at.q_acc;
        // Fixes arrive in the order they were taken: what is older than this one is not needed.
        while self.history.len() > 1 && self.history[1].t <= at.t {
            self.history.pop_front();
        }
        Ok(())
    }

    fn start(&mut self, t: f64) {
        let e = Entry {
            t,
            d: [0.0; 2],
            q_acc: 0.0,
        };
        self.now = Some(e);
        self.history.clear();
        self.push(e);
    }

    fn push(&mut self, e: Entry) {
        if self.history.len() == self.history.capacity() {
            self.history.pop_front();
        }
        self.history.push_back(e);
    }

    /// Displacement and ∫ q dt at time `t`: linear between the delay line's entries (exact when
    /// `t` is an entry's time, as for fixes taken at a propagation time; within an interval the
    /// error is the velocity's change over it times a fraction of the interval), the oldest entry
    /// before it, extrapolated on the newest velocity after it.
    fn at(&self, t: f64) -> Entry {
        let newest = self.now.expect("started");
        if t > newest.t {
            let dt = t - newest.t;
            return Entry {
                t,
                d: [
                    newest.d[0] + self.velocity[0] * dt,
                    newest.d[1] + self.velocity[1] * dt,
                ],
                q_acc: newest.q_acc + self.params.process_noise(self.velocity) * dt,
            };
        }
        let first = *self.history.front().unwrap_or(&newest);
        if t <= first.t {
            return first;
        }
        for w in 1..self.history.len() {
            let (a, b) = (self.history[w - 1], self.history[w]);
            if t <= b.t {
                let s = (t - a.t) / (b.t - a.t);
                let lerp = |x: f64, y: f64| x + s * (y - x);
                return Entry {
                    t,
                    d: [lerp(a.d[0], b.d[0]), lerp(a.d[1], b.d[1])],
                    q_acc: lerp(a.q_acc, b.q_acc),
                };
            }
        }
        newest
    }
}

/// Noise parameters of [`HeadingFilter`], SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingFilterParams {
    /// Standard deviation of one compass heading, σ_ψ (rad), in [0, 2π].
    pub heading_sigma: f64,
    /// Standard deviation of one rate-gyro sample, σ_r (rad/s), in [0, 2].
    pub rate_sigma: f64,
    /// Sample period of the rate gyro, T_r (s), in (0, 100].
    pub rate_period: f64,
    /// Standard deviation of the gyro bias before any data, σ_b0 (rad/s), in [0, 2]: how far from
    /// zero the bias may be (0.01 rad/s = 0.57 °/s covers MEMS gyros).
    pub initial_bias_sigma: f64,
}

impl HeadingFilterParams {
    /// Check every field (names as `navigation.<field>`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        validate_heading_sigma(self.heading_sigma)?;
        ConfigError::require_in_range_unit(
            "navigation.rate_sigma",
            self.rate_sigma,
            0.0,
            2.0,
            "rad/s",
        )?;
        ConfigError::require_in_range_unit(
            "navigation.rate_period",
            self.rate_period,
            f64::MIN_POSITIVE,
            100.0,
            "s",
        )?;
        ConfigError::require_in_range_unit(
            "navigation.initial_bias_sigma",
            self.initial_bias_sigma,
            0.0,
            2.0,
            "rad/s",
        )
    }
}

/// The heading by integrating a rate gyro, corrected by a compass, with the gyro's constant bias
/// estimated (a two-state linear Kalman filter, the usual gyro-aided heading filter; Fossen 2021,
/// on sensor fusion):
///
/// ```text
/// prediction   ψ̇ = r_m − b + w,  ḃ = 0,   E[w²] = q δ(t),  q = σ_r² T_r   (trapezoidal on r_m,
///              plus (Δr·Δt)²/12 per interval for a rate that changes by Δr within it)
/// correction   ψ_m = ψ + e,  E[e²] = σ_ψ²;  innovation ssa(ψ_m − ψ̂)
/// ```
///
/// With a fibre-optic gyro (σ_r = 0.01 °/s at 10 Hz) and a 0.2° compass the estimate's noise is about
/// 0.014°, a fifteenth of the compass's. The first compass reading is the estimate (variance σ_ψ²),
/// the bias starts at 0 with variance σ_b0². Angles stay wrapped to [−π, π).
#[derive(Debug, Clone)]
pub struct HeadingFilter {
    params: HeadingFilterParams,
    /// ψ̂, b̂ and their time; `None` before the first compass reading.
    state: Option<(f64, f64, f64)>,
    /// Covariance of (ψ, b).
    p: [[f64; 2]; 2],
    /// Gyro rate held since the state's time (rad/s).
    rate: f64,
}

impl HeadingFilter {
    /// A filter with the noise `params`.
    pub fn new(params: HeadingFilterParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self {
            params,
            state: None,
            p: [[0.0; 2]; 2],
            rate: 0.0,
        })
    }

    /// Forget everything: the next compass reading becomes the estimate.
    pub fn reset(&mut self) {
        self.state = None;
        self.rate = 0.0;
    }

    /// The heading estimate (rad, wrapped) at its time, `None` before the first compass reading.
    pub fn estimate(&self) -> Option<f64> {
        self.state.map(|s| s.0)
    }

    /// The estimated gyro bias (rad/s), `None` before the first compass reading.
    pub fn bias(&self) -> Option<f64> {
        self.state.map(|s| s.1)
    }

    /// The heading's variance (rad²), `None` before the first compass reading.
    pub fn variance(&self) -> Option<f64> {
        self.state.map(|_| self.p[0][0])
    }

    /// The heading at time `t` (s), before or after the estimate's time, on the newest
    /// bias-corrected rate (wrapped); `None` before the first compass reading.
    pub fn estimate_at(&self, t: f64) -> Option<f64> {
        self.state
            .map(|(psi, b, t0)| ssa(psi + (self.rate - b) * (t - t0)))
    }

    /// [`HeadingFilter::propagate`] to `t` on the rate held since the last call.
    pub fn advance(&mut self, t: f64) -> Result<(), ConfigError> {
        self.propagate(t, self.rate)
    }

    /// Integrate the gyro to time `t` (s), where it reads `rate` (rad/s): trapezoidal since the
    /// previous call. A `t` not after the estimate's time moves nothing; a value that is not
    /// finite is refused.
    pub fn propagate(&mut self, t: f64, rate: f64) -> Result<(), ConfigError> {
        require_finite("t", &[t])?;
        require_finite("rate", &[rate])?;
        if let Some((psi, b, t0)) = self.state {
            let dt = t - t0;
            if dt > 0.0 {
                let r = 0.5 * (self.rate + rate);
                // P ← F P Fᵀ + Q, F = [[1, −dt], [0, 1]], Q = diag(q dt + (Δr dt)²/12, 0): the gyro's
                // white noise, and the trapezoid's error when the rate changes by Δr at an unknown
                // instant of the interval (a step at a uniform time: error Δr (dt/2 − τ), variance
                // (Δr dt)²/12). Without the second term the filter trusts a gyro sampled at 10 Hz
                // more than a manoeuvring vehicle allows and its error stops being white.
                let [[a, c], [_, d]] = self.p;
                let q = self.params.rate_sigma.powi(2) * self.params.rate_period * dt
                    + ((rate - self.rate) * dt).powi(2) / 12.0;
                let a2 = a - 2.0 * dt * c + dt * dt * d + q;
                let c2 = c - dt * d;
                self.p = [[a2, c2], [c2, d]];
                self.state = Some((ssa(psi + (r - b) * dt), b, t));
            }
        }
        self.rate = rate;
        Ok(())
    }

    /// Blend in the compass heading `psi_m` (rad) read at time `t` (s; the caller propagates to it
    /// first). The first reading (or the first after a reset) becomes the estimate. A value that
    /// is not finite is refused.
    pub fn correct(&mut self, t: f64, psi_m: f64) -> Result<(), ConfigError> {
        require_finite("t", &[t])?;
        require_finite("psi", &[psi_m])?;
        let r = self.params.heading_sigma.powi(2);
        let Some((psi, b, t0)) = self.state else {
            self.state = Some((ssa(psi_m), 0.0, t));
            self.p = [[r, 0.0], [0.0, self.params.initial_bias_sigma.powi(2)]];
            return Ok(());
        };
        let [[a, c], [_, d]] = self.p;
        let s = a + r;
        let (k0, k1) = if s > 0.0 { (a / s, c / s) } else { (1.0, 0.0) };
        let y = ssa(psi_m - psi);
        self.state = Some((ssa(psi + k0 * y), b + k1 * y, t0));
        // P ← (I − K H) P, H = [1, 0], written symmetric.
        self.p = [
            [(1.0 - k0) * a, (1.0 - k0) * c],
            [(1.0 - k0) * c, d - k1 * c],
        ];
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;

    fn params(fix: f64, vel: f64) -> PositionFilterParams {
        PositionFilterParams {
            fix_sigma: fix,
            velocity_sigma: vel,
            heading_sigma: 0.0,
            velocity_period: 0.1,
        }
    }

    #[test]
    fn dead_reckoning_is_exact_with_a_known_velocity() {
        // Constant velocity, exact fixes every 1 s, 0.1 s propagation: the estimate is the true
        // position p(t) = p0 + v t at every step (analytic), whatever the gain.
        let v = [0.3, -0.2];
        let mut f = PositionFilter::new(params(0.5, 0.01), 8).unwrap();
        for k in 0..=200u32 {
            let t = 0.1 * k as f64;
            f.propagate(t, v).unwrap();
            if k.is_multiple_of(10) {
                f.correct(t, [1.0 + v[0] * t, 2.0 + v[1] * t]).unwrap();
            }
            let p = f.estimate().unwrap();
            assert!(
                (p[0] - (1.0 + v[0] * t)).abs() < 1e-12 && (p[1] - (2.0 + v[1] * t)).abs() < 1e-12
            );
            // Extrapolated half a step on: the position then.
            let (p, t2) = (f.estimate_at(t + 0.05).unwrap(), t + 0.05);
            assert!(
                (p[0] - (1.0 + v[0] * t2)).abs() < 1e-12
                    && (p[1] - (2.0 + v[1] * t2)).abs() < 1e-12
            );
        }
    }

    #[test]
    fn variance_converges_to_the_riccati_fixed_point() {
        // Fixes every T_f = 1 s, process variance Q = q T_f between them: the a-priori variance's
        // fixed point solves P⁻² − Q P⁻ − Q R = 0 (scalar discrete Riccati equation), so
        // P⁻ = (Q + √(Q² + 4 Q R)) / 2 and P⁺ = P⁻ R / (P⁻ + R).
        let p = params(0.7, 0.01);
        let (q, r) = (p.process_noise([0.0; 2]), p.fix_sigma * p.fix_sigma);
        let big_q = q * 1.0;
        let p_minus = (big_q + (big_q * big_q + 4.0 * big_q * r).sqrt()) / 2.0;
        let p_plus = p_minus * r / (p_minus + r);
        let mut f = PositionFilter::new(p, 4).unwrap();
        for k in 0..=50_000u32 {
            let t = 0.1 * k as f64;
            f.propagate(t, [0.0; 2]).unwrap();
            if k.is_multiple_of(10) {
                if k > 40_000 {
                    let before = f.variance().unwrap();
                    assert!(
                        (before - p_minus).abs() < 1e-9 * p_minus,
                        "{before} vs {p_minus}"
                    );
                }
                f.correct(t, [0.0; 2]).unwrap();
                if k > 40_000 {
                    let after = f.variance().unwrap();
                    assert!(
                        (after - p_plus).abs() < 1e-9 * p_plus,
                        "{after} vs {p_plus}"
                    );
                }
            }
        }
    }

    #[test]
    fn a_late_fix_is_blended_in_where_it_was_taken() {
        // Same truth, same noise: fixes delivered 0.3 s late (and blended in at their time) give the
        // estimate that on-time fixes give, shifted by the dead reckoning since (additivity).
        let mut rng = Rng::new(3);
        let v = |t: f64| [0.5 * (0.2 * t).cos(), 0.4 * (0.1 * t).sin()];
        let fixes: Vec<[f64; 2]> = (0..60).map(|_| [rng.normal(), rng.normal()]).collect();
        let run = |late: usize| {
            let mut f = PositionFilter::new(params(0.7, 0.01), 8).unwrap();
            let mut out = Vec::new();
            for k in 0..600usize {
                let t = 0.1 * k as f64;
                f.propagate(t, v(t)).unwrap();
                if k >= late && (k - late).is_multiple_of(10) && (k - late) / 10 < fixes.len() {
                    let kf = k - late;
                    f.correct(0.1 * kf as f64, fixes[kf / 10]).unwrap();
                }
                out.push(f.estimate());
            }
            out
        };
        let (on_time, late) = (run(0), run(3));
        // After the first late fix has arrived both filters hold the same information at step k
        // except the fix taken in (k − 3, k]: compare at steps just before a new fix is taken.
        let mut n = 0;
        for k in (13..600).filter(|k| k % 10 == 9) {
            let (a, b) = (on_time[k].unwrap(), late[k].unwrap());
            assert!(
                (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
                "step {k}: {a:?} vs {b:?}"
            );
            n += 1;
        }
        assert!(n > 50);
    }

    #[test]
    fn the_error_matches_the_variance_over_many_runs() {
        // Monte Carlo against the filter's own claim: a random-walk truth driven exactly by the
        // model's process noise, noisy fixes; the mean of e²/P over 400 runs × 2 axes is a
        // χ²(800)/800 variable: mean 1, standard deviation √(2/800) = 0.05; accept 1 ± 0.2 (4σ).
        let p = params(0.7, 0.05);
        let q = p.process_noise([0.0; 2]);
        let mut rng = Rng::new(11);
        let mut sum = 0.0;
        let runs = 400;
        for _ in 0..runs {
            let mut f = PositionFilter::new(p, 4).unwrap();
            let mut truth = [0.0; 2];
            let mut vel = [0.0; 2];
            for k in 0..=300u32 {
                let t = 0.1 * k as f64;
                f.propagate(t, vel).unwrap();
                if k.is_multiple_of(10) {
                    f.correct(
                        t,
                        [truth[0] + 0.7 * rng.normal(), truth[1] + 0.7 * rng.normal()],
                    )
                    .unwrap();
                }
                // Velocity measured as the true one plus white noise of intensity q: the truth
                // moves by the measured velocity minus the noise (so the estimate's error is the
                // integral of the noise, as the model says).
                let w = [
                    (q / 0.1).sqrt() * rng.normal(),
                    (q / 0.1).sqrt() * rng.normal(),
                ];
                vel = [0.2 + w[0], -0.1 + w[1]];
                truth[0] += 0.2 * 0.1;
                truth[1] += -0.1 * 0.1;
            }
            let (e, var) = (f.estimate().unwrap(), f.variance().unwrap());
            sum += ((e[0] - truth[0]).powi(2) + (e[1] - truth[1]).powi(2)) / var;
        }
        let mean = sum / (2.0 * runs as f64);
        assert!(
            (mean - 1.0).abs() < 0.2,
            "mean normalised squared error {mean}"
        );
    }

    #[test]
    fn exact_fixes_and_no_noise_give_the_fix() {
        let mut f = PositionFilter::new(params(0.0, 0.0), 2).unwrap();
        f.propagate(0.0, [1.0, 0.0]).unwrap();
        f.correct(0.0, [5.0, 5.0]).unwrap();
        f.propagate(0.5, [1.0, 0.0]).unwrap();
        f.correct(0.5, [9.0, 9.0]).unwrap();
        assert_eq!(f.estimate(), Some([9.0, 9.0]));
    }

    #[test]
    fn non_finite_inputs_are_refused_and_leave_the_state() {
        let mut f = PositionFilter::new(params(0.7, 0.01), 4).unwrap();
        f.propagate(0.0, [1.0, 0.0]).unwrap();
        f.correct(0.0, [2.0, 3.0]).unwrap();
        let e = f.propagate(0.1, [f64::NAN, 0.0]).unwrap_err().to_string();
        assert!(e.contains("navigation.velocity_ned"), "{e}");
        assert!(f.correct(0.1, [f64::INFINITY, 0.0]).is_err());
        assert_eq!(f.estimate(), Some([2.0, 3.0]));
        let mut h = HeadingFilter::new(heading_params()).unwrap();
        h.correct(0.0, 1.0).unwrap();
        assert!(h
            .propagate(0.1, f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("navigation.rate"));
        assert!(h
            .correct(0.1, f64::NAN)
            .unwrap_err()
            .to_string()
            .contains("navigation.psi"));
        assert_eq!(h.estimate(), Some(1.0));
    }

    #[test]
    fn bad_parameters_name_the_field() {
        let mut p = params(0.7, 0.01);
        p.velocity_period = 0.0;
        let e = PositionFilter::new(p, 4).unwrap_err().to_string();
        assert!(
            e.contains("navigation.velocity_period") && e.contains("s"),
            "{e}"
        );
        p = params(f64::NAN, 0.01);
        assert!(PositionFilter::new(p, 4)
            .unwrap_err()
            .to_string()
            .contains("navigation.fix_sigma"));
    }

    fn heading_params() -> HeadingFilterParams {
        HeadingFilterParams {
            heading_sigma: 0.2_f64.to_radians(),
            rate_sigma: 0.01_f64.to_radians(),
            rate_period: 0.1,
            initial_bias_sigma: 0.01,
        }
    }

    /// A turning vehicle ψ(t) = ψ₀ + 0.5 sin(0.05 t) + 0.02 t through ±π, a gyro with `bias` and
    /// the parameters' noise, a compass with theirs, 10 Hz: the heading errors after `from` s.
    fn heading_run(seed: u64, bias: f64, seconds: f64, from: f64) -> (Vec<f64>, HeadingFilter) {
        let p = heading_params();
        let mut rng = Rng::new(seed);
        let psi = |t: f64| 3.0 + 0.5 * (0.05 * t).sin() + 0.02 * t;
        let r = |t: f64| 0.025 * (0.05 * t).cos() + 0.02;
        let mut f = HeadingFilter::new(p).unwrap();
        let mut e = Vec::new();
        for k in 0..=(seconds * 10.0) as u32 {
            let t = 0.1 * k as f64;
            f.propagate(t, r(t) + bias + p.rate_sigma * rng.normal())
                .unwrap();
            f.correct(t, ssa(psi(t) + p.heading_sigma * rng.normal()))
                .unwrap();
            if t >= from {
                e.push(ssa(f.estimate().unwrap() - psi(t)));
            }
        }
        (e, f)
    }

    #[test]
    fn heading_filter_learns_the_bias_and_beats_the_compass() {
        // Steady state of the heading part with the bias known (scalar Riccati, Q = σ_r² T_r · 0.1 s per
        // compass reading, R = σ_ψ²): P⁻ = (Q + √(Q² + 4QR))/2, P⁺ = P⁻R/(P⁻ + R); the bias state
        // adds to it while it is being learned, so over 30 seeds the RMS error after 600 s is within
        // [0.5, 3] × √P⁺ (≈ 0.014°), far below the compass's 0.2°.
        let p = heading_params();
        let q = p.rate_sigma.powi(2) * p.rate_period * 0.1;
        let r = p.heading_sigma.powi(2);
        let pm = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
        let pp = pm * r / (pm + r);
        let bias = 0.05_f64.to_radians(); // a MEMS-class bias, 50× the realistic default
        let mut ms = 0.0;
        let mut n = 0;
        for seed in 0..30 {
            let (e, f) = heading_run(seed, bias, 1200.0, 600.0);
            ms += e.iter().map(|x| x * x).sum::<f64>();
            n += e.len();
            assert!(
                (f.bias().unwrap() - bias).abs() < 0.1 * bias,
                "bias {} vs {bias}",
                f.bias().unwrap()
            );
        }
        let rms = (ms / n as f64).sqrt();
        assert!(
            rms >= 0.5 * pp.sqrt() && rms <= 3.0 * pp.sqrt(),
            "RMS {rms} rad vs √P⁺ {}",
            pp.sqrt()
        );
        assert!(rms < 0.2 * p.heading_sigma);
    }

    #[test]
    fn heading_filter_is_exact_with_exact_sensors_through_the_wrap() {
        let p = HeadingFilterParams {
            heading_sigma: 0.0,
            rate_sigma: 0.0,
            ..heading_params()
        };
        let mut f = HeadingFilter::new(p).unwrap();
        for k in 0..2000u32 {
            let t = 0.1 * k as f64;
            // 0.05 rad/s through ±π twice.
            f.propagate(t, 0.05).unwrap();
            f.correct(t, ssa(3.0 + 0.05 * t)).unwrap();
            assert!(
                ssa(f.estimate().unwrap() - (3.0 + 0.05 * t)).abs() < 1e-12,
                "t = {t}"
            );
            assert!(
                ssa(f.estimate_at(t + 0.05).unwrap() - (3.0 + 0.05 * (t + 0.05))).abs() < 1e-12
            );
        }
    }
}
