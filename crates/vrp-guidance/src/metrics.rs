//! Performance indices of a closed-loop run, computed from its recorded [`Sample`]s.
//!
//! The paper's robustness analysis (Sect. 6.2) normalises the VRP errors by `x_e,max = y_e,max = 5 m`
//! and reports, for `ē = e / e_max` with `e ∈ {x_e, y_e}`,
//!
//! - IAE  = ∫ |ē(t)| dt        (s)
//! - ISE  = ∫ ē(t)² dt         (s)
//! - ITAE = ∫ (t − t₀)·|ē(t)| dt (s²)
//!
//! over the recorded horizon `[t₀, t_end]` (t₀ = the first sample's time, so ITAE weighs time since the
//! start of the run). The paper does not say how the integrals are evaluated; here every integral is the
//! **trapezoidal rule on the recorded samples** (exact for piecewise-linear signals; error O(h²·f'') for
//! smooth ones — at the default guidance period h = 0.1 s that is far below the indices' spread). Samples
//! need not be evenly spaced.
//!
//! Beside the paper's indices: RMS and maximum of `|y_e|` and `|ψ_e|`; the heading offset from the path
//! tangent `ssa(γ_d − ψ)` (what a heading-passive law such as VRP-PI settles to under a current: the crab
//! angle, Sect. 6.1 (i)); steady-state time-averages over the last `steady_window` seconds (default 100 s,
//! clipped to the run); control effort `∫τ_X² dt` (N²·s) and `∫τ_N² dt` (N²·m²·s) of the *applied*
//! (saturated) force and torque — the squared form, the usual quadratic effort measure, is chosen over
//! `∫|τ|` because it is what an LQ/MPC cost weighs and it is insensitive to sign changes; the fraction of
//! the recorded time with each actuator saturated (sample-and-hold: sample *k*'s flag holds until sample
//! *k + 1*); guidance solve-time percentiles (p50/p90/p99, nearest-rank) from
//! [`GuidanceReport::solve_time_us`](crate::guidance::GuidanceReport); and the number of samples where
//! the guidance law used its fallback.
//!
//! **Chatter index** (how well an actuator can follow the commands): over the recorded steps after the
//! transient (`t_k ≥ t₀ + transient`, default 30 s; clipped so that one step remains), for each of
//! `u_ref`, `r_ref` (the guidance command) and the applied `τ_X`, `τ_N`: the RMS of the step-to-step
//! change `Δs_k = s_k − s_{k−1}` (one step = one recorded sample, i.e. one guidance period at
//! `rates.record_every = 1`), its maximum `|Δs_k|`, and the fraction of steps with `|Δs_k|` above a
//! jump threshold; and, over the same window, the fraction of the time each actuator is saturated
//! (sample-and-hold, as for the whole run: the start-up approach far from the path saturates the
//! thruster by design, so the whole-run fraction mixes it with what the commands do afterwards). The
//! default thresholds are 10 % of each signal's range in the paper's setting:
//! the input box 𝒰 of Eq. (39d) (`u ∈ [0, 1]` m/s → 0.1 m/s, `r ∈ [−0.2, 0.2]` rad/s → 0.04 rad/s)
//! and Blucy's actuator limits (`|τ_X| ≤ 100` N → 20 N, `|τ_N| ≤ 60` N·m → 12 N·m). For scale: at
//! full thrust Blucy's surge speed changes by only ≈ 0.04 m/s in one 0.1 s step, so a surge-speed
//! reference jump above 0.1 m/s is one the vehicle cannot follow.
//!
//! Reference: Åström & Murray (2008), *Feedback Systems*, §5 (error integrals); Fossen (2021) §12 (crab angle).
//!
//! ```
//! use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
//! use vrp_guidance::sim::Sample;
//!
//! // A constant along-track error x_e = 1 m for 10 s, sampled every 0.1 s; normalised by 5 m:
//! // IAE = 10 · 1/5 = 2 s, ISE = 10 · (1/5)² = 0.4 s, ITAE = ∫₀¹⁰ t/5 dt = 10 s².
//! let samples: Vec<Sample> = (0..=100)
//!     .map(|k| {
//!         let mut s = Sample { t: 0.1 * k as f64, ..Sample::default() };
//!         s.errors.x_e = 1.0;
//!         s
//!     })
//!     .collect();
//! let m = RunMetrics::compute(&samples, &MetricsSettings::default())?;
//! assert!((m.iae_x - 2.0).abs() < 1e-12 && (m.ise_x - 0.4).abs() < 1e-12);
//! assert!((m.itae_x - 10.0).abs() < 1e-9);
//! assert_eq!(m.iae_y, 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::math::ssa;
use crate::sim::Sample;
use crate::ConfigError;

/// Settings of [`RunMetrics::compute`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct MetricsSettings {
    /// Normalisation of the along-track error `x_e,max` (m) > 0. Default 5 (paper Sect. 6.2).
    pub xe_max: f64,
    /// Normalisation of the cross-track error `y_e,max` (m) > 0. Default 5 (paper Sect. 6.2).
    pub ye_max: f64,
    /// Length of the steady-state window at the end of the run (s) > 0; clipped to the run. Default 100.
    pub steady_window: f64,
    /// Start-up transient left out of the chatter index (s) ≥ 0. Default 30.
    pub transient: f64,
    /// Jump threshold of the chatter index for `u_ref` (m/s) > 0. Default 0.1.
    pub jump_u_ref: f64,
    /// Jump threshold for `r_ref` (rad/s) > 0. Default 0.04.
    pub jump_r_ref: f64,
    /// Jump threshold for `τ_X` (N) > 0. Default 20.
    pub jump_tau_x: f64,
    /// Jump threshold for `τ_N` (N·m) > 0. Default 12.
    pub jump_tau_n: f64,
}

impl Default for MetricsSettings {
    fn default() -> Self {
        Self {
            xe_max: 5.0,
            ye_max: 5.0,
            steady_window: 100.0,
            transient: 30.0,
            jump_u_ref: 0.1,
            jump_r_ref: 0.04,
            jump_tau_x: 20.0,
            jump_tau_n: 12.0,
        }
    }
}

impl MetricsSettings {
    /// Every field finite and > 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::require_positive("metrics.xe_max", self.xe_max)?;
        ConfigError::require_positive("metrics.ye_max", self.ye_max)?;
        ConfigError::require_positive("metrics.steady_window", self.steady_window)?;
        ConfigError::require_in_range_unit("metrics.transient", self.transient, 0.0, 1e9, "s")?;
        ConfigError::require_positive("metrics.jump_u_ref", self.jump_u_ref)?;
        ConfigError::require_positive("metrics.jump_r_ref", self.jump_r_ref)?;
        ConfigError::require_positive("metrics.jump_tau_x", self.jump_tau_x)?;
        ConfigError::require_positive("metrics.jump_tau_n", self.jump_tau_n)
    }
}

/// Why metrics could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// Fewer than two samples: no interval to integrate over.
    #[error("need at least 2 samples to integrate, got {0}")]
    TooFewSamples(usize),
    /// Sample times not strictly increasing (or not finite).
    #[error("sample times must be finite and strictly increasing (sample {index}: t = {t})")]
    BadTime {
        /// Index of the offending sample.
        index: usize,
        /// Its time (s).
        t: f64,
    },
    /// A signal was NaN or infinite.
    #[error("non-finite {signal} at sample {index}")]
    NonFinite {
        /// Which signal.
        signal: &'static str,
        /// Index of the offending sample.
        index: usize,
    },
    /// Bad settings.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// Solve-time percentiles (µs), nearest-rank over the samples that report a solve time.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SolveTimes {
    /// Samples with a solve time.
    pub count: usize,
    /// Median (µs).
    pub p50: f64,
    /// 90th percentile (µs).
    pub p90: f64,
    /// 99th percentile (µs).
    pub p99: f64,
    /// Maximum (µs).
    pub max: f64,
}

/// The indices of one run. Integrals in seconds of the normalised (dimensionless) error; angles in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunMetrics {
    /// Recorded horizon `t_end − t₀` (s).
    pub horizon: f64,
    /// Number of samples.
    pub samples: usize,
    /// ∫|x_e/x_e,max| dt (s).
    pub iae_x: f64,
    /// ∫(x_e/x_e,max)² dt (s).
    pub ise_x: f64,
    /// ∫(t − t₀)|x_e/x_e,max| dt (s²).
    pub itae_x: f64,
    /// ∫|y_e/y_e,max| dt (s).
    pub iae_y: f64,
    /// ∫(y_e/y_e,max)² dt (s).
    pub ise_y: f64,
    /// ∫(t − t₀)|y_e/y_e,max| dt (s²).
    pub itae_y: f64,
    /// RMS of y_e over the run (m): √(∫y_e² dt / horizon).
    pub rms_y_e: f64,
    /// max |y_e| (m).
    pub max_abs_y_e: f64,
    /// RMS of ψ_e (rad).
    pub rms_psi_e: f64,
    /// max |ψ_e| (rad).
    pub max_abs_psi_e: f64,
    /// Length of the steady-state window actually used (s).
    pub steady_window: f64,
    /// Time-average of x_e over the steady-state window (m).
    pub ss_mean_x_e: f64,
    /// Time-average of y_e over the steady-state window (m).
    pub ss_mean_y_e: f64,
    /// Time-average of ψ_e over the steady-state window (rad).
    pub ss_mean_psi_e: f64,
    /// RMS of y_e over the steady-state window (m).
    pub ss_rms_y_e: f64,
    /// max |y_e| over the steady-state window (m).
    pub ss_max_abs_y_e: f64,
    /// RMS of ψ_e over the steady-state window (rad).
    pub ss_rms_psi_e: f64,
    /// RMS of the heading offset from the path tangent `ssa(γ_d − ψ)` over the steady-state window (rad).
    pub ss_rms_heading_offset: f64,
    /// Time-average of `|ssa(γ_d − ψ)|` over the steady-state window (rad).
    pub ss_mean_abs_heading_offset: f64,
    /// ∫τ_X² dt of the applied surge force (N²·s).
    pub effort_surge: f64,
    /// ∫τ_N² dt of the applied yaw torque (N²·m²·s).
    pub effort_yaw: f64,
    /// Fraction of the horizon with the surge force saturated, in [0, 1].
    pub sat_fraction_surge: f64,
    /// Fraction of the horizon with the yaw torque saturated, in [0, 1].
    pub sat_fraction_yaw: f64,
    /// RMS surge-speed tracking error u − u_ref (m/s).
    pub rms_u_e: f64,
    /// RMS yaw-rate tracking error r − r_ref (rad/s).
    pub rms_r_e: f64,
    /// Samples where the guidance law used its fallback.
    pub fallbacks: u64,
    /// Chatter index: steps counted (after the transient).
    pub chatter_steps: usize,
    /// Chatter index: RMS step change of `u_ref` (m/s).
    pub chatter_rms_du_ref: f64,
    /// Chatter index: RMS step change of `r_ref` (rad/s).
    pub chatter_rms_dr_ref: f64,
    /// Chatter index: RMS step change of the applied `τ_X` (N).
    pub chatter_rms_dtau_x: f64,
    /// Chatter index: RMS step change of the applied `τ_N` (N·m).
    pub chatter_rms_dtau_n: f64,
    /// Chatter index: largest `|Δu_ref|` (m/s).
    pub chatter_max_du_ref: f64,
    /// Chatter index: largest `|Δr_ref|` (rad/s).
    pub chatter_max_dr_ref: f64,
    /// Chatter index: largest `|Δτ_X|` (N).
    pub chatter_max_dtau_x: f64,
    /// Chatter index: largest `|Δτ_N|` (N·m).
    pub chatter_max_dtau_n: f64,
    /// Chatter index: fraction of steps with `|Δu_ref|` above [`MetricsSettings::jump_u_ref`], in [0, 1].
    pub chatter_jumps_u_ref: f64,
    /// Chatter index: fraction of steps with `|Δr_ref|` above [`MetricsSettings::jump_r_ref`].
    pub chatter_jumps_r_ref: f64,
    /// Chatter index: fraction of steps with `|Δτ_X|` above [`MetricsSettings::jump_tau_x`].
    pub chatter_jumps_tau_x: f64,
    /// Chatter index: fraction of steps with `|Δτ_N|` above [`MetricsSettings::jump_tau_n`].
    pub chatter_jumps_tau_n: f64,
    /// Fraction of the time after the chatter index's transient (`t ≥ t₀ + transient`) with the surge
    /// force saturated, in [0, 1] (sample-and-hold, as [`Self::sat_fraction_surge`]).
    pub sat_fraction_surge_after_transient: f64,
    /// Fraction of the time after the transient with the yaw torque saturated, in [0, 1].
    pub sat_fraction_yaw_after_transient: f64,
    /// Guidance solve-time percentiles, if the law reports solve times (wall clock: not deterministic).
    pub solve_times: Option<SolveTimes>,
}

/// Trapezoidal integral of `f(sample)` over the samples `s[lo..]` (times `t`).
fn trapz(t: &[f64], f: &[f64], lo: usize) -> f64 {
    let mut acc = 0.0;
    for k in (lo + 1)..t.len() {
        acc += 0.5 * (f[k] + f[k - 1]) * (t[k] - t[k - 1]);
    }
    acc
}

/// Nearest-rank percentile `p ∈ (0, 100]` of sorted data: the ⌈p/100·n⌉-th smallest value.
fn nearest_rank(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let rank = ((p / 100.0) * n as f64).ceil().max(1.0) as usize;
    sorted[rank.min(n) - 1]
}

impl RunMetrics {
    /// Compute every index from `samples` (time order, ≥ 2 samples, strictly increasing times).
    pub fn compute(samples: &[Sample], settings: &MetricsSettings) -> Result<Self, MetricsError> {
        settings.validate()?;
        let n = samples.len();
        if n < 2 {
            return Err(MetricsError::TooFewSamples(n));
        }
        let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
        for k in 0..n {
            if !t[k].is_finite() || (k > 0 && t[k] <= t[k - 1]) {
                return Err(MetricsError::BadTime { index: k, t: t[k] });
            }
        }
        for (k, s) in samples.iter().enumerate() {
            let e = &s.errors;
            for (name, v) in [
                ("x_e", e.x_e),
                ("y_e", e.y_e),
                ("psi_e", e.psi_e),
                ("gamma_d", e.gamma_d),
                ("psi", s.eta[2]),
                ("tau", s.tau.surge + s.tau.yaw),
                ("nu", s.nu[0] + s.nu[2]),
                ("command", s.command.u_ref + s.command.r_ref),
            ] {
                if !v.is_finite() {
                    return Err(MetricsError::NonFinite {
                        signal: name,
                        index: k,
                    });
                }
            }
        }
        let t0 = t[0];
        let horizon = t[n - 1] - t0;
        let map = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
        let (xm, ym) = (settings.xe_max, settings.ye_max);
        let int = |f: &dyn Fn(&Sample) -> f64| trapz(&t, &map(f), 0);
        let iae_x = int(&|s| (s.errors.x_e / xm).abs());
        let ise_x = int(&|s| (s.errors.x_e / xm).powi(2));
        let itae_x = int(&|s| (s.t - t0) * (s.errors.x_e / xm).abs());
        let iae_y = int(&|s| (s.errors.y_e / ym).abs());
        let ise_y = int(&|s| (s.errors.y_e / ym).powi(2));
        let itae_y = int(&|s| (s.t - t0) * (s.errors.y_e / ym).abs());
        let rms = |f: &dyn Fn(&Sample) -> f64, lo: usize, len: f64| {
            (trapz(&t, &map(&|s| f(s).powi(2)), lo) / len).sqrt()
        };
        let maxabs = |f: &dyn Fn(&Sample) -> f64, lo: usize| {
            samples[lo..].iter().map(|s| f(s).abs()).fold(0.0, f64::max)
        };
        let ye = |s: &Sample| s.errors.y_e;
        let pe = |s: &Sample| s.errors.psi_e;
        let heading = |s: &Sample| ssa(s.errors.gamma_d - s.eta[2]);

        // Steady-state window: the samples with t ≥ t_end − window (at least two samples).
        let t_start = t[n - 1] - settings.steady_window;
        let lo = t
            .iter()
            .position(|&ti| ti >= t_start)
            .unwrap_or(0)
            .min(n - 2);
        let window = t[n - 1] - t[lo];
        let mean = |f: &dyn Fn(&Sample) -> f64| trapz(&t, &map(f), lo) / window;

        // Saturation: sample-and-hold over each interval [t_k, t_{k+1}).
        let mut sat = [0.0f64; 2];
        for k in 0..n - 1 {
            let dt = t[k + 1] - t[k];
            sat[0] += dt * samples[k].saturated.0 as u8 as f64;
            sat[1] += dt * samples[k].saturated.1 as u8 as f64;
        }

        let mut st: Vec<f64> = samples
            .iter()
            .filter_map(|s| s.guidance.solve_time_us)
            .filter(|v| v.is_finite())
            .collect();
        st.sort_by(f64::total_cmp);
        let solve_times = (!st.is_empty()).then(|| SolveTimes {
            count: st.len(),
            p50: nearest_rank(&st, 50.0),
            p90: nearest_rank(&st, 90.0),
            p99: nearest_rank(&st, 99.0),
            max: st[st.len() - 1],
        });

        // Chatter index: steps k ≥ k₀ (the change from sample k − 1 to k), t_k ≥ t₀ + transient.
        let k0 = t
            .iter()
            .position(|&ti| ti >= t0 + settings.transient)
            .unwrap_or(n - 1)
            .clamp(1, n - 1);
        let chatter_steps = n - k0;
        let chatter = |f: &dyn Fn(&Sample) -> f64, threshold: f64| {
            let (mut ss, mut mx, mut jumps) = (0.0f64, 0.0f64, 0usize);
            for k in k0..n {
                let d = (f(&samples[k]) - f(&samples[k - 1])).abs();
                ss += d * d;
                mx = mx.max(d);
                jumps += (d > threshold) as usize;
            }
            let m = chatter_steps as f64;
            ((ss / m).sqrt(), mx, jumps as f64 / m)
        };
        let cu = chatter(&|s| s.command.u_ref, settings.jump_u_ref);
        let cr = chatter(&|s| s.command.r_ref, settings.jump_r_ref);
        let cx = chatter(&|s| s.tau.surge, settings.jump_tau_x);
        let cn = chatter(&|s| s.tau.yaw, settings.jump_tau_n);
        // Saturation over the chatter window: the intervals [t_k, t_{k+1}) with k ≥ k₀.
        let mut sat_after = [0.0f64; 2];
        for k in k0..n - 1 {
            let dt = t[k + 1] - t[k];
            sat_after[0] += dt * samples[k].saturated.0 as u8 as f64;
            sat_after[1] += dt * samples[k].saturated.1 as u8 as f64;
        }
        let after = t[n - 1] - t[k0];
        let after_fraction = |x: f64| if after > 0.0 { x / after } else { 0.0 };

        Ok(Self {
            horizon,
            samples: n,
            iae_x,
            ise_x,
            itae_x,
            iae_y,
            ise_y,
            itae_y,
            rms_y_e: rms(&ye, 0, horizon),
            max_abs_y_e: maxabs(&ye, 0),
            rms_psi_e: rms(&pe, 0, horizon),
            max_abs_psi_e: maxabs(&pe, 0),
            steady_window: window,
            ss_mean_x_e: mean(&|s| s.errors.x_e),
            ss_mean_y_e: mean(&ye),
            ss_mean_psi_e: mean(&pe),
            ss_rms_y_e: rms(&ye, lo, window),
            ss_max_abs_y_e: maxabs(&ye, lo),
            ss_rms_psi_e: rms(&pe, lo, window),
            ss_rms_heading_offset: rms(&heading, lo, window),
            ss_mean_abs_heading_offset: mean(&|s| heading(s).abs()),
            effort_surge: int(&|s| s.tau.surge.powi(2)),
            effort_yaw: int(&|s| s.tau.yaw.powi(2)),
            sat_fraction_surge: sat[0] / horizon,
            sat_fraction_yaw: sat[1] / horizon,
            rms_u_e: rms(&|s| s.nu[0] - s.command.u_ref, 0, horizon),
            rms_r_e: rms(&|s| s.nu[2] - s.command.r_ref, 0, horizon),
            fallbacks: samples.iter().filter(|s| s.guidance.fallback).count() as u64,
            chatter_steps,
            chatter_rms_du_ref: cu.0,
            chatter_rms_dr_ref: cr.0,
            chatter_rms_dtau_x: cx.0,
            chatter_rms_dtau_n: cn.0,
            chatter_max_du_ref: cu.1,
            chatter_max_dr_ref: cr.1,
            chatter_max_dtau_x: cx.1,
            chatter_max_dtau_n: cn.1,
            chatter_jumps_u_ref: cu.2,
            chatter_jumps_r_ref: cr.2,
            chatter_jumps_tau_x: cx.2,
            chatter_jumps_tau_n: cn.2,
            sat_fraction_surge_after_transient: after_fraction(sat_after[0]),
            sat_fraction_yaw_after_transient: after_fraction(sat_after[1]),
            solve_times,
        })
    }

    /// IAE of x_e plus IAE of y_e (s): the single tracking index the study's verdicts compare.
    pub fn iae(&self) -> f64 {
        self.iae_x + self.iae_y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::GuidanceReport;
    use crate::model::Tau;

    fn series(n: usize, h: f64, f: impl Fn(f64) -> (f64, f64)) -> Vec<Sample> {
        (0..n)
            .map(|k| {
                let t = k as f64 * h;
                let (x, y) = f(t);
                let mut s = Sample {
                    t,
                    ..Default::default()
                };
                s.errors.x_e = x;
                s.errors.y_e = y;
                s
            })
            .collect()
    }

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol * b.abs().max(1.0), "{a} vs {b}");
    }

    #[test]
    fn ramp_integrals_are_exact() {
        // x_e = a·t on [0, T]: IAE = a T²/(2·5), ISE = a² T³/(3·25), ITAE = a T³/(3·5).
        // The trapezoidal rule is exact for IAE (linear); ISE/ITAE (quadratic) have error a²h²T/(6·25)
        // and a h² T/(6·5), which we add to the analytic value to check the rule, not just its limit.
        let (a, h, n) = (0.3, 0.1, 1001);
        let tt = (n - 1) as f64 * h;
        let s = series(n, h, |t| (a * t, -2.0 * a * t));
        let m = RunMetrics::compute(&s, &MetricsSettings::default()).unwrap();
        close(m.horizon, tt, 1e-12);
        close(m.iae_x, a * tt * tt / 10.0, 1e-9);
        close(
            m.ise_x,
            a * a * tt.powi(3) / 75.0 + a * a * h * h * tt / 150.0,
            1e-9,
        );
        close(
            m.itae_x,
            a * tt.powi(3) / 15.0 + a * h * h * tt / 30.0,
            1e-9,
        );
        close(m.iae_y, 2.0 * a * tt * tt / 10.0, 1e-9);
        close(m.max_abs_y_e, 2.0 * a * tt, 1e-12);
    }

    #[test]
    fn sinusoid_integrals_match_analytic_values() {
        // y_e = A sin(ω t) over K whole half-periods: each half-period contributes ∫|A sin| = 2A/ω;
        // ∫ sin² = T/2 so RMS = A/√2; the time-average over whole periods is 0.
        let (amp, w) = (2.0, 0.5);
        let periods = 10.0;
        let tt = periods * 2.0 * std::f64::consts::PI / w;
        let n = 200_001;
        let h = tt / (n - 1) as f64;
        let s = series(n, h, |t| (0.0, amp * (w * t).sin()));
        let set = MetricsSettings {
            steady_window: 4.0 * std::f64::consts::PI / w, // two whole periods
            ..Default::default()
        };
        let m = RunMetrics::compute(&s, &set).unwrap();
        let half_periods = 2.0 * periods;
        close(m.iae_y, half_periods * 2.0 * amp / w / 5.0, 1e-6);
        close(m.ise_y, amp * amp * tt / 2.0 / 25.0, 1e-6);
        close(m.rms_y_e, amp / 2f64.sqrt(), 1e-6);
        close(m.ss_rms_y_e, amp / 2f64.sqrt(), 1e-4);
        assert!(m.ss_mean_y_e.abs() < 1e-4, "{}", m.ss_mean_y_e);
        // ITAE of |sin| over whole half-periods: ∫ t |sin ωt| dt = Σ_j (2/ω²)(j+½)π = 2π/ω² · Σ(j+½)
        //  = 2π/ω² · K²/2 for K half periods (exact).
        let k = half_periods;
        close(
            m.itae_y,
            amp * std::f64::consts::PI * k * k / (w * w) / 5.0,
            1e-6,
        );
        close(m.iae_x, 0.0, 1e-12);
    }

    #[test]
    fn steady_window_heading_effort_and_saturation() {
        // ψ = 0 and γ_d = 0.2 rad constant: heading offset 0.2 everywhere. τ_X = 3 N constant:
        // ∫τ² = 9·T. Surge saturated on the second half of the samples: fraction ≈ 1/2.
        let n = 101;
        let h = 1.0;
        let mut s = series(n, h, |t| (if t >= 50.0 { 1.0 } else { 0.0 }, 0.0));
        for (k, x) in s.iter_mut().enumerate() {
            x.errors.gamma_d = 0.2;
            x.tau = Tau {
                surge: 3.0,
                yaw: -1.0,
            };
            x.saturated = (k >= 50, false);
            x.guidance = GuidanceReport {
                solve_time_us: Some(k as f64 + 1.0),
                fallback: k % 10 == 0,
                ..Default::default()
            };
        }
        let set = MetricsSettings {
            steady_window: 40.0,
            ..Default::default()
        };
        let m = RunMetrics::compute(&s, &set).unwrap();
        close(m.steady_window, 40.0, 1e-12);
        close(m.ss_mean_x_e, 1.0, 1e-12);
        close(m.ss_rms_heading_offset, 0.2, 1e-12);
        close(m.ss_mean_abs_heading_offset, 0.2, 1e-12);
        close(m.effort_surge, 9.0 * 100.0, 1e-12);
        close(m.effort_yaw, 100.0, 1e-12);
        close(m.sat_fraction_surge, 0.5, 1e-12);
        // After the 30 s transient: intervals k = 30 … 99 (70 s), saturated for k = 50 … 99 (50 s).
        close(m.sat_fraction_surge_after_transient, 50.0 / 70.0, 1e-12);
        assert_eq!(m.sat_fraction_yaw_after_transient, 0.0);
        assert_eq!(m.sat_fraction_yaw, 0.0);
        assert_eq!(m.fallbacks, 11);
        let st = m.solve_times.unwrap();
        // 1..=101: nearest rank p50 = ⌈50.5⌉ = 51st = 51, p90 = ⌈90.9⌉ = 91st, p99 = ⌈99.99⌉ = 100th.
        assert_eq!(
            (st.count, st.p50, st.p90, st.p99, st.max),
            (101, 51.0, 91.0, 100.0, 101.0)
        );
    }

    #[test]
    fn chatter_index_counts_step_changes_after_the_transient() {
        // u_ref alternates 0, 0.05 m/s (|Δ| = 0.05 every step), with a spike to 0.5 m/s at k = 600
        // (two changes of 0.45) and one to 1 m/s at k = 100, inside the 30 s transient (not counted);
        // r_ref ramps by 0.001 rad/s per step; τ_X is constant, τ_N alternates ±20 N·m.
        // Steps counted: k = 300 … 1000 (t_k ≥ 30 s), 701 of them.
        let n = 1001;
        let mut s = series(n, 0.1, |_| (0.0, 0.0));
        for (k, x) in s.iter_mut().enumerate() {
            x.command.u_ref = match k {
                100 => 1.0,
                600 => 0.5,
                _ => 0.05 * (k % 2) as f64,
            };
            x.command.r_ref = 0.001 * k as f64;
            x.tau = Tau {
                surge: 5.0,
                yaw: if k % 2 == 0 { 20.0 } else { -20.0 },
            };
        }
        let m = RunMetrics::compute(&s, &MetricsSettings::default()).unwrap();
        assert_eq!(m.chatter_steps, 701);
        let rms_u = ((699.0 * 0.05f64.powi(2) + 2.0 * 0.45f64.powi(2)) / 701.0).sqrt();
        close(m.chatter_rms_du_ref, rms_u, 1e-12);
        close(m.chatter_max_du_ref, 0.45, 1e-12);
        close(m.chatter_jumps_u_ref, 2.0 / 701.0, 1e-12);
        close(m.chatter_rms_dr_ref, 0.001, 1e-9);
        assert_eq!(m.chatter_jumps_r_ref, 0.0);
        assert_eq!((m.chatter_rms_dtau_x, m.chatter_max_dtau_x), (0.0, 0.0));
        close(m.chatter_rms_dtau_n, 40.0, 1e-12);
        assert_eq!(m.chatter_jumps_tau_n, 1.0); // 40 > 12 N·m every step
                                                // A run shorter than the transient keeps its last step.
        let short = RunMetrics::compute(&s[..50], &MetricsSettings::default()).unwrap();
        assert_eq!(short.chatter_steps, 1);
    }

    #[test]
    fn window_longer_than_run_is_clipped() {
        let s = series(11, 1.0, |t| (t, 0.0));
        let m = RunMetrics::compute(&s, &MetricsSettings::default()).unwrap();
        close(m.steady_window, 10.0, 1e-12);
        close(m.ss_mean_x_e, 5.0, 1e-12);
        assert!(m.solve_times.is_none());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            RunMetrics::compute(&series(1, 1.0, |_| (0.0, 0.0)), &MetricsSettings::default()),
            Err(MetricsError::TooFewSamples(1))
        );
        let mut s = series(3, 1.0, |_| (0.0, 0.0));
        s[2].t = 1.0;
        assert!(matches!(
            RunMetrics::compute(&s, &MetricsSettings::default()),
            Err(MetricsError::BadTime { index: 2, .. })
        ));
        let mut s = series(3, 1.0, |_| (0.0, 0.0));
        s[1].errors.y_e = f64::NAN;
        assert!(matches!(
            RunMetrics::compute(&s, &MetricsSettings::default()),
            Err(MetricsError::NonFinite { signal: "y_e", .. })
        ));
        let bad = MetricsSettings {
            xe_max: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            RunMetrics::compute(&series(3, 1.0, |_| (0.0, 0.0)), &bad),
            Err(MetricsError::Config(_))
        ));
    }
}
