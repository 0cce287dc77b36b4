//! The noisy-sensor comparison (`vrpg reproduce --with-noise`): does the AEKF's filtering matter?
//!
//! The paper (§4) motivates the AEKF sideslip observer by saying that its filtering "avoids
//! high-frequency oscillations that may arise from directly feeding back β = atan(v/u)". With ideal
//! sensors the claim cannot be tested (atan2(v, u) of the true velocity *is* β). This comparison
//! runs scenario (ii) with the documented realistic sensors (preset `paper-varying-current-noisy`,
//! `docs/sensors.md`), with only the velocity and yaw-rate sensors noisy, with the realistic
//! sensors behind the navigation filters (`[sensors] navigation = "kalman"`), and, for reference,
//! with ideal sensors ([`CONDITIONS`]), for
//!
//! - LNMPC + AEKF (the paper's architecture),
//! - LNMPC + `measured` (β̂ = atan2(v, u) of the measured ground velocity, no filter),
//! - the default LNMPC, which predicts the sideslip as a drift from the measured ground sway and
//!   uses no β̂ (`docs/solver.md`, "Sideslip as a drift"), for reference,
//! - VRP-PI and AO-LOS (the paper's baselines),
//!
//! The first two hold β̂ as an angle (`sideslip_prediction = "angle"`, the paper's model (36)):
//! the claim is about feeding β̂ back, and the drift prediction does not read β̂, so with it the two
//! runs would be the same run.
//!
//! all with the NASMC inner loop, and reports per run: IAE of the true x_e and y_e (Sect. 6.2), the
//! chatter indices RMS Δr_ref and RMS Δτ_N (root mean square of the step-to-step change between
//! consecutive guidance steps, after [`CHATTER_FROM`]), RMS Δu_ref, and the RMS of the wrapped
//! sideslip-estimate error ssa(β̂ − β) after the same instant (the observer's β̂; for AO-LOS its own
//! estimate). The verdict rule is [`claim_verdict`].

use crate::error::Result;
use crate::runner::{par_map, simulate};
use crate::study::{paper_set, ControllerSpec, Role};
use serde::Serialize;
use vrp_guidance::math::ssa;
use vrp_guidance::metrics::MetricsSettings;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sensors::{HeadingSensor, PositionSensor};
use vrp_guidance::sim::Sample;

/// Chatter and estimation errors are taken from this time on (s): after the initial transient
/// (the vehicle starts 10 m inside the circle and reaches it in ≈ 20 s, paper Fig. 4).
pub const CHATTER_FROM: f64 = 30.0;

/// Relative margin of the verdict rule: a difference smaller than 10 % is "no clear difference".
pub const MARGIN: f64 = 0.10;

/// One run of the comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseRow {
    /// Controller label.
    pub label: String,
    /// The sensor condition, one of [`CONDITIONS`].
    pub sensors: String,
    /// IAE of x_e (m·s).
    pub iae_x: f64,
    /// IAE of y_e (m·s).
    pub iae_y: f64,
    /// RMS step-to-step change of r_ref after [`CHATTER_FROM`] (rad/s).
    pub rms_d_r_ref: f64,
    /// RMS step-to-step change of τ_N after [`CHATTER_FROM`] (N·m).
    pub rms_d_tau_n: f64,
    /// RMS step-to-step change of u_ref after [`CHATTER_FROM`] (m/s).
    pub rms_d_u_ref: f64,
    /// RMS of ssa(β̂ − β) after [`CHATTER_FROM`] (rad), if the controller estimates β.
    pub rms_beta_error: Option<f64>,
    /// Fraction of guidance steps at which the sensors handed nothing on (the guidance system held
    /// its command); 0 with ideal sensors.
    pub held_fraction: f64,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseComparison {
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Run duration (s).
    pub duration: f64,
    /// Every run, by condition ([`CONDITIONS`] order), then in controller order.
    pub rows: Vec<NoiseRow>,
    /// The verdict on the paper's claim under each condition, one plain sentence each with the
    /// deciding numbers.
    pub verdict: String,
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

fn rms_step(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> f64 {
    rms(samples
        .windows(2)
        .filter(|w| w[0].t >= CHATTER_FROM)
        .map(|w| f(&w[1]) - f(&w[0])))
}

/// The indices of one run (module docs).
pub fn row(label: &str, sensors: &str, samples: &[Sample], iae: (f64, f64)) -> NoiseRow {
    let beta_est = |s: &Sample| s.beta_hat.or(s.guidance.beta_estimate);
    let has_beta = samples.iter().any(|s| beta_est(s).is_some());
    let late = samples.iter().filter(|s| s.t >= CHATTER_FROM);
    NoiseRow {
        label: label.into(),
        sensors: sensors.into(),
        iae_x: iae.0,
        iae_y: iae.1,
        rms_d_r_ref: rms_step(samples, |s| s.command.r_ref),
        rms_d_tau_n: rms_step(samples, |s| s.tau.yaw),
        rms_d_u_ref: rms_step(samples, |s| s.command.u_ref),
        rms_beta_error: has_beta.then(|| {
            rms(late
                .clone()
                .filter_map(|s| beta_est(s).map(|b| ssa(b - s.beta_true))))
        }),
        held_fraction: if samples.iter().any(|s| s.measured.is_some()) {
            let held = samples.iter().filter(|s| s.measured.is_none()).count();
            held as f64 / samples.len() as f64
        } else {
            0.0
        },
    }
}

/// The controllers of the comparison: the paper's three with the LNMPC holding β̂ as an angle,
/// LNMPC (angle) with the `measured` observer, and the default LNMPC (drift) for reference.
pub fn controllers() -> Vec<ControllerSpec> {
    const ANGLE: &str = "[guidance.lnmpc]\nsideslip_prediction = \"angle\"\n";
    // The paper's exact formulation (drawn beside ours in the main study) is left out: its own
    // bursts would dominate the chatter indices the claim is judged by.
    let mut v = paper_set(false);
    v.retain(|c| c.role != Role::LnmpcPaper);
    let lnmpc = v
        .iter()
        .find(|c| c.role == Role::Lnmpc)
        .cloned()
        .expect("the paper set has the LNMPC");
    let mut drift = lnmpc.clone();
    drift.label = "LNMPC (drift, default)".into();
    drift.key = "lnmpc-drift".into();
    let mut m = lnmpc;
    m.label = "LNMPC + measured β".into();
    m.key = "lnmpc-measured".into();
    m.observer = "measured".into();
    m.overrides = ANGLE.into();
    for c in v.iter_mut() {
        if c.role == Role::Lnmpc {
            c.label = "LNMPC + AEKF".into();
            c.overrides = ANGLE.into();
        }
    }
    v.insert(2, m);
    v.insert(3, drift);
    v
}

/// The rule for the paper's claim, from one condition's runs of LNMPC + AEKF (`aekf`) and LNMPC +
/// measured (`measured`): **holds** if both chatter indices (RMS Δr_ref, RMS Δτ_N) of the AEKF run
/// are at least [`MARGIN`] below the measured run's; **contradicted** if either is at least
/// [`MARGIN`] above; otherwise **not decided** (no clear difference).
pub fn claim_verdict(aekf: &NoiseRow, measured: &NoiseRow) -> String {
    let ratio_r = aekf.rms_d_r_ref / measured.rms_d_r_ref;
    let ratio_t = aekf.rms_d_tau_n / measured.rms_d_tau_n;
    let nums = format!(
        "RMS Δr_ref = {:.2e} rad/s (AEKF) vs {:.2e} rad/s (measured β), ratio {:.2}; \
         RMS Δτ_N = {:.3} N·m vs {:.3} N·m, ratio {:.2}; IAE x_e + y_e = {:.1} m·s vs {:.1} m·s",
        aekf.rms_d_r_ref,
        measured.rms_d_r_ref,
        ratio_r,
        aekf.rms_d_tau_n,
        measured.rms_d_tau_n,
        ratio_t,
        aekf.iae_x + aekf.iae_y,
        measured.iae_x + measured.iae_y,
    );
    let lo = 1.0 - MARGIN;
    let hi = 1.0 + MARGIN;
    if ratio_r <= lo && ratio_t <= lo {
        format!("**Holds**: the AEKF's filtering removes high-frequency content that feeding back atan2(v, u) directly puts into the references and the torque ({nums}).")
    } else if ratio_r >= hi || ratio_t >= hi {
        format!("**Contradicted**: the AEKF run chatters more than feeding back atan2(v, u) directly ({nums}).")
    } else {
        format!(
            "**Not decided**: no difference of {:.0} % or more in either chatter index ({nums}).",
            MARGIN * 100.0
        )
    }
}

/// The sensor conditions of the comparison, in report order: `noisy` (the preset
/// `paper-varying-current-noisy`, every channel at its documented default), `velocity-noise` (only
/// the ground-velocity and yaw-rate channels noisy, position and heading perfect at 10 Hz: isolates
/// the signal the paper's claim is about), `noisy-kalman` (the preset
/// `paper-varying-current-noisy-kalman`: the same sensors as `noisy`, the pose handed on by the
/// navigation filters, `[sensors] navigation = "kalman"`), `ideal` (the paper's setting).
pub const CONDITIONS: [&str; 4] = ["noisy", "velocity-noise", "noisy-kalman", "ideal"];

fn condition(name: &str) -> Result<Scenario> {
    let e = |e: vrp_guidance::ConfigError| crate::invalid!("{e}");
    Ok(match name {
        "noisy" => Scenario::preset("paper-varying-current-noisy").map_err(e)?,
        "velocity-noise" => {
            let mut s = Scenario::preset("paper-varying-current-noisy").map_err(e)?;
            s.sensors.position = PositionSensor {
                period: 0.1,
                sigma: 0.0,
                latency: 0.0,
                dropout: 0.0,
            };
            s.sensors.heading = HeadingSensor {
                period: 0.1,
                sigma_deg: 0.0,
                latency: 0.0,
                dropout: 0.0,
            };
            s
        }
        "noisy-kalman" => Scenario::preset("paper-varying-current-noisy-kalman").map_err(e)?,
        _ => Scenario::preset("paper-varying-current").map_err(e)?,
    })
}

/// Run the comparison: scenario (ii) under each of [`CONDITIONS`], every controller of
/// [`controllers`], `duration` seconds (`None`: the preset's 370 s), sensor seed `seed`, on
/// `threads` worker threads. Deterministic for a seed.
pub fn run(seed: u64, duration: Option<f64>, threads: usize) -> Result<NoiseComparison> {
    let metrics = MetricsSettings::default();
    let mut jobs = Vec::new();
    for sensors in CONDITIONS {
        let mut base = condition(sensors)?;
        base.seed = seed;
        if let Some(d) = duration {
            base.duration = d;
        }
        for c in controllers() {
            let s = c.apply(&base)?;
            s.validate().map_err(|e| crate::invalid!("{e}"))?;
            jobs.push((c.label.clone(), sensors, s));
        }
    }
    let rows = par_map(
        &jobs,
        threads,
        |(_, _, s)| crate::runner::cost(s),
        |_, (label, sensors, s)| {
            let r = simulate(s, &metrics, &format!("noise/{sensors}/{label}"))?;
            Ok(row(
                label,
                sensors,
                &r.samples,
                (r.metrics.iae_x, r.metrics.iae_y),
            ))
        },
    )?;
    let find = |sensors: &str, label: &str| {
        rows.iter()
            .find(|r| r.sensors == sensors && r.label == label)
            .expect("every controller ran")
    };
    let verdict = CONDITIONS
        .iter()
        .map(|c| {
            format!(
                "{c} sensors: {}",
                claim_verdict(find(c, "LNMPC + AEKF"), find(c, "LNMPC + measured β"))
            )
        })
        .collect::<Vec<_>>()
        .join(" ");
    Ok(NoiseComparison {
        seed,
        duration: jobs[0].2.duration,
        rows,
        verdict,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(d_r: f64, d_t: f64) -> NoiseRow {
        NoiseRow {
            label: String::new(),
            sensors: "noisy".into(),
            iae_x: 1.0,
            iae_y: 1.0,
            rms_d_r_ref: d_r,
            rms_d_tau_n: d_t,
            rms_d_u_ref: 0.0,
            rms_beta_error: None,
            held_fraction: 0.0,
        }
    }

    #[test]
    fn controllers_are_distinct_and_the_claims_pair_differs_only_in_the_observer() {
        let c = controllers();
        let labels: Vec<&str> = c.iter().map(|c| c.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "VRP-PI",
                "LNMPC + AEKF",
                "LNMPC + measured β",
                "LNMPC (drift, default)",
                "AO-LOS"
            ]
        );
        let keys: std::collections::BTreeSet<&str> = c.iter().map(|c| c.key.as_str()).collect();
        assert_eq!(keys.len(), c.len());
        let (a, m, d) = (&c[1], &c[2], &c[3]);
        assert_eq!(
            (a.observer.as_str(), m.observer.as_str()),
            ("aekf", "measured")
        );
        assert_eq!(a.overrides, m.overrides);
        assert!(a.overrides.contains("sideslip_prediction = \"angle\""));
        assert!(
            d.overrides.trim().is_empty(),
            "the default LNMPC: {:?}",
            d.overrides
        );
        assert!(c.iter().all(|c| !c.overrides.contains("formulation")));
    }

    #[test]
    fn verdict_rule() {
        assert!(claim_verdict(&r(0.5, 0.5), &r(1.0, 1.0)).starts_with("**Holds**"));
        assert!(claim_verdict(&r(0.5, 1.2), &r(1.0, 1.0)).starts_with("**Contradicted**"));
        assert!(claim_verdict(&r(0.95, 0.5), &r(1.0, 1.0)).starts_with("**Not decided**"));
    }

    #[test]
    fn step_rms_is_analytic() {
        // r_ref alternating ±a from t = 30 s: every step changes by 2a.
        let a = 0.01;
        let samples: Vec<Sample> = (0..100)
            .map(|k| {
                let mut s = Sample {
                    t: 25.0 + 0.1 * k as f64,
                    ..Sample::default()
                };
                s.command.r_ref = if k % 2 == 0 { a } else { -a };
                s
            })
            .collect();
        let v = rms_step(&samples, |s| s.command.r_ref);
        assert!((v - 2.0 * a).abs() < 1e-15, "{v}");
    }
}
