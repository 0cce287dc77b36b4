//! The vehicle's ground sway as a **drift velocity held in NED** over a prediction horizon: the
//! reference that the LNMPC's error dynamics (36) then follow exactly at the first stage
//! (`docs/solver.md`, "Sideslip as a drift").
//!
//! # Why
//! Model (36) carries the sideslip as an angle: `ψ_e = γ_d − β̂ − ψ` (Eq. 21) with β̂ held over the
//! horizon, i.e. the lateral ground velocity `u·tan β̂` is predicted to turn with the vehicle and to
//! scale with its surge speed. A sea current does neither: it stays fixed in NED while the vehicle
//! turns, and slowing down does not reduce it. Under a current of 0.4 m/s against `U_d` = 0.5 m/s the
//! two predictions differ by a heading gain `∂β/∂ψ ≈ ±V_c/U_d = ±0.8` and the optimiser modulates the
//! surge speed to steer the drift, which drives the thruster bang-bang (measured in `docs/solver.md`).
//!
//! # The frame
//! With the measured ground velocity `[u, v]` in body axes (Fossen 2021 §2.5, SNAME notation), take
//! the drift as the lateral part fixed in NED, `d = R(ψ)[0, v]ᵀ = v·[−sin ψ, cos ψ]ᵀ`. Its component along
//! the heading is not observable from ground velocity alone; at the first stage it is part of the
//! ground surge `u` that the inner loop tracks, so leaving it out costs nothing there. The path point
//! moves at `U_d t̂`, `t̂ = [cos γ_d, sin γ_d]ᵀ` (Eq. 15), so the velocity the vehicle must make **relative
//! to the drift** is
//!
//! ```text
//! w = U_d t̂ − d,   W = ‖w‖,   γ_w = atan2(w_E, w_N).
//! ```
//!
//! In body axes `w = W[cos(γ_w − ψ), sin(γ_w − ψ)]ᵀ = [U_d cos(γ_d − ψ), U_d sin(γ_d − ψ) − v]ᵀ`, so the
//! exact VRP error kinematics ([`crate::vrp::error_rates`])
//!
//! ```text
//! ẋ_e =  r y_e + U_d cos(γ_d − ψ) − u       =  r y_e + W cos ψ_w − u
//! ẏ_e = −r x_e + U_d sin(γ_d − ψ) − v − E_x r = −r x_e + W sin ψ_w − E_x r,   ψ_w = γ_w − ψ
//! ```
//!
//! are (36) with `U_d → W` and `ψ_e → ψ_w`, exactly, for any v. Over the horizon d is held in NED
//! while t̂ turns at `γ̇_d`; then `ẇ = U_d γ̇_d [−sin γ_d, cos γ_d]ᵀ` and
//!
//! ```text
//! γ̇_w = (w_N ẇ_E − w_E ẇ_N) / W² = U_d γ̇_d (U_d − d·t̂) / W²,
//! ```
//!
//! which replaces `ψ̇_d = γ̇_d` in (36c); W itself is held at its first-stage value (on the paper's
//! circle t̂ turns by 0.08 rad over T_p = 5 s, and W by at most ‖d‖·0.08).
//!
//! # Near W = 0
//! When the drift alone carries the vehicle along the path at `U_d`, w vanishes and its direction
//! turns at up to `U_d² γ̇_d / W²`. W is floored at [`MIN_SPEED_FRACTION`]`·U_d` (the OCP needs a
//! positive speed, and `γ̇_w` stays bounded by `U_d γ̇_d (U_d + ‖d‖)/W_min²`); above the floor the
//! relations are exact.

use crate::math::ssa;

/// Floor of `W` as a fraction of `U_d` (module docs, "Near W = 0").
pub const MIN_SPEED_FRACTION: f64 = 0.1;

/// The drift-relative reference at one instant (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftFrame {
    /// The drift `d` in NED (m/s): the measured ground sway, fixed in NED.
    pub drift: [f64; 2],
    /// `W = ‖U_d t̂ − d‖`, floored at [`MIN_SPEED_FRACTION`]`·U_d` (m/s).
    pub speed: f64,
    /// `γ_w`, the direction of `U_d t̂ − d` (rad, in [−π, π]).
    pub course: f64,
}

impl DriftFrame {
    /// The frame for path speed `ud` (m/s, > 0), path tangent `gamma_d` (rad), heading `psi` (rad)
    /// and measured ground sway `v` (m/s, body y axis).
    pub fn new(ud: f64, gamma_d: f64, psi: f64, v: f64) -> Self {
        let (s, c) = psi.sin_cos();
        let drift = [-v * s, v * c];
        let (w, speed) = relative_velocity(ud, gamma_d, drift);
        Self {
            drift,
            speed,
            course: w[1].atan2(w[0]),
        }
    }

    /// `ψ_w = γ_w − ψ` wrapped to [−π, π) (rad): the heading error of (36) in this frame.
    pub fn heading_error(&self, psi: f64) -> f64 {
        ssa(self.course - psi)
    }

    /// `γ̇_w` (rad/s) where the path tangent is `gamma_d` (rad) and turns at `gamma_d_rate`
    /// (rad/s), the drift held (module docs; W floored as there).
    pub fn course_rate(&self, ud: f64, gamma_d: f64, gamma_d_rate: f64) -> f64 {
        let (s, c) = gamma_d.sin_cos();
        let (_, w) = relative_velocity(ud, gamma_d, self.drift);
        ud * gamma_d_rate * (ud - (self.drift[0] * c + self.drift[1] * s)) / (w * w)
    }

    /// Replaces the per-stage `ψ̇_d,k = γ̇_d(t_k + δ/2)` (the LNMPC's stage data) by `γ̇_w` at the
    /// same instants; the tangent at stage k's midpoint is `γ_d + δ(Σ_{j<k} ψ̇_d,j + ψ̇_d,k/2)`.
    /// `gamma_d` (rad) is the tangent now, `dt` the stage length δ (s). Writes `γ_d,k − γ_w,k` at
    /// the stage boundaries k = 0..N (both integrated as (36c) does) into `tangent_minus_course`
    /// (length N + 1), which maps a predicted heading error `γ_w,k − ψ_k` back to `γ_d,k − ψ_k`.
    pub fn course_rates(
        &self,
        ud: f64,
        gamma_d: f64,
        dt: f64,
        rates: &mut [f64],
        tangent_minus_course: &mut [f64],
    ) {
        assert_eq!(tangent_minus_course.len(), rates.len() + 1);
        let (mut gd, mut gw) = (gamma_d, self.course);
        for (w, lag) in rates.iter_mut().zip(tangent_minus_course.iter_mut()) {
            *lag = gd - gw;
            let rate = *w;
            *w = self.course_rate(ud, gd + 0.5 * dt * rate, rate);
            gd += dt * rate;
            gw += dt * *w;
        }
        tangent_minus_course[rates.len()] = gd - gw;
    }
}

/// `(U_d t̂ − d, max(‖U_d t̂ − d‖, MIN_SPEED_FRACTION·U_d))`.
fn relative_velocity(ud: f64, gamma_d: f64, drift: [f64; 2]) -> ([f64; 2], f64) {
    let (s, c) = gamma_d.sin_cos();
    let w = [ud * c - drift[0], ud * s - drift[1]];
    (w, w[0].hypot(w[1]).max(MIN_SPEED_FRACTION * ud))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::ocp::error_dynamics;
    use crate::vrp::{error_rates, vrp_errors};

    /// Deterministic pseudo-random numbers in [lo, hi) (SplitMix64).
    fn uniform(state: &mut u64, lo: f64, hi: f64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn model_36_in_the_frame_is_the_exact_error_kinematics() {
        // Independent reference: the exact kinematics `vrp::error_rates` (ground velocity [u, v]),
        // against (36) (`error_dynamics`, U ≈ u, no sideslip) with U_d → W, ψ_e → ψ_w, wherever W
        // is above its floor.
        let path = crate::path::Circle::new([0.0, 0.0], 30.0).unwrap();
        let mut st = 7u64;
        let mut checked = 0;
        for _ in 0..2000 {
            let zeta = uniform(&mut st, 0.0, 6.3);
            let point = crate::path::Path::eval(&path, zeta);
            let eta = [
                uniform(&mut st, -40.0, 40.0),
                uniform(&mut st, -40.0, 40.0),
                uniform(&mut st, -3.1, 3.1),
            ];
            let nu = [
                uniform(&mut st, 0.0, 1.2),
                uniform(&mut st, -0.6, 0.6),
                uniform(&mut st, -0.2, 0.2),
            ];
            let (ud, ex) = (uniform(&mut st, 0.2, 1.0), 0.8);
            let err = vrp_errors(&eta, &point, ex, ud, 0.0);
            let frame = DriftFrame::new(ud, err.gamma_d, eta[2], nu[1]);
            let w = [ud * err.gamma_d.cos(), ud * err.gamma_d.sin()];
            if (w[0] - frame.drift[0]).hypot(w[1] - frame.drift[1]) < MIN_SPEED_FRACTION * ud {
                continue;
            }
            let exact = error_rates(&err, eta[2], &nu, ex, ud);
            let chi = [err.x_e, err.y_e, frame.heading_error(eta[2])];
            let model = error_dynamics(&chi, [nu[0], nu[2]], 0.0, frame.speed, ex);
            for i in 0..2 {
                assert!(
                    (exact[i] - model[i]).abs() < 1e-12,
                    "{i}: {exact:?} vs {model:?}"
                );
            }
            checked += 1;
        }
        assert!(checked > 1900, "{checked}");
    }

    #[test]
    fn course_rate_is_the_derivative_of_the_relative_velocity_direction() {
        // Central differences of atan2(U_d t̂(γ) − d) as the tangent turns, d held.
        let mut st = 11u64;
        for _ in 0..500 {
            let ud = uniform(&mut st, 0.2, 1.0);
            let psi = uniform(&mut st, -3.1, 3.1);
            let v = uniform(&mut st, -0.6, 0.6);
            let g0 = uniform(&mut st, -3.1, 3.1);
            let rate = uniform(&mut st, -0.1, 0.1);
            let f = DriftFrame::new(ud, g0, psi, v);
            let dir = |g: f64| {
                let w = [ud * g.cos() - f.drift[0], ud * g.sin() - f.drift[1]];
                (w[1].atan2(w[0]), w[0].hypot(w[1]))
            };
            let (_, w0) = dir(g0);
            if w0 < 2.0 * MIN_SPEED_FRACTION * ud {
                continue;
            }
            let h = 1e-5;
            let fd = ssa(dir(g0 + rate * h).0 - dir(g0 - rate * h).0) / (2.0 * h);
            let got = f.course_rate(ud, g0, rate);
            assert!(
                (fd - got).abs() < 1e-6 * (1.0 + got.abs()),
                "{fd} vs {got} (W = {w0})"
            );
        }
    }

    #[test]
    fn course_rates_follow_the_turning_tangent_with_the_drift_held() {
        // On the circle (γ̇_d = U_d/R) against a direct evaluation at each stage's midpoint tangent,
        // and the integrated headings against the sum of the rates.
        let (ud, r, dt, n) = (0.5, 30.0, 0.1, 50);
        let f = DriftFrame::new(ud, 0.7, 0.2, 0.35);
        let mut rates = vec![ud / r; n];
        let mut lag = vec![0.0; n + 1];
        f.course_rates(ud, 0.7, dt, &mut rates, &mut lag);
        let mut gw = f.course;
        for (k, w) in rates.iter().enumerate() {
            let mid = 0.7 + (k as f64 + 0.5) * dt * ud / r;
            assert!(
                (w - f.course_rate(ud, mid, ud / r)).abs() < 1e-15,
                "stage {k}"
            );
            let gd = 0.7 + k as f64 * dt * ud / r;
            assert!((lag[k] - (gd - gw)).abs() < 1e-12, "state {k}");
            gw += dt * w;
        }
        assert!((lag[n] - (0.7 + n as f64 * dt * ud / r - gw)).abs() < 1e-12);
        // The drift turns the needed water-relative velocity faster than the tangent here.
        assert!(rates[0] != ud / r);
    }

    #[test]
    fn without_drift_the_frame_is_the_path_tangent() {
        let f = DriftFrame::new(0.5, 1.2, 0.3, 0.0);
        assert_eq!(f.speed, 0.5);
        assert!((f.course - 1.2).abs() < 1e-15);
        assert!((f.course_rate(0.5, 1.2, 0.02) - 0.02).abs() < 1e-15);
    }

    #[test]
    fn the_speed_is_floored_where_the_drift_carries_the_vehicle_along_the_path() {
        // Heading across the path (ψ = γ_d − π/2, so the body y axis is t̂) with a ground sway of
        // exactly U_d: d = U_d t̂, w = 0.
        let (ud, g) = (0.5, 0.4);
        let f = DriftFrame::new(ud, g, g - std::f64::consts::FRAC_PI_2, ud);
        assert!((f.drift[0] - ud * g.cos()).abs() < 1e-15);
        assert_eq!(f.speed, MIN_SPEED_FRACTION * ud);
        let bound = ud * 0.1 * (ud + ud) / (f.speed * f.speed);
        assert!(f.course_rate(ud, g, 0.1).abs() <= bound * (1.0 + 1e-12));
    }
}
