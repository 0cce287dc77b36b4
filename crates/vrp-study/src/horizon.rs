//! The LNMPC's predicted trajectories, recorded beside a run's time series (`horizon.csv`).
//!
//! At every [`HORIZON_EVERY`]-th guidance step whose law reports a prediction
//! ([`vrp_guidance::guidance::Guidance::predicted_errors`]: the LNMPC's `χ_0 … χ_N`), the predicted
//! errors are mapped to pivot-point poses by [`vrp_guidance::vrp::predicted_poses`] (ζ advanced at U_d
//! by Eq. 8, β̂ held, as the prediction itself does) and kept. `vrpg view` draws them.
//!
//! CSV columns: `t` (s, the guidance step's time), `stage` (k = 0 … N, at t + k·δ with δ the LNMPC's
//! prediction step), `x`, `y` (m, NED), `psi` (rad).

use std::io::Write;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::{Recorder, RunSummary, SimError, Simulation};

/// Record a prediction every this many guidance steps (0.5 s at the default δ = 0.1 s).
pub const HORIZON_EVERY: u64 = 5;

/// Header of `horizon.csv`.
pub const HORIZON_COLUMNS: &[&str] = &["t", "stage", "x", "y", "psi"];

/// One recorded prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct HorizonStep {
    /// Time of the guidance step (s).
    pub t: f64,
    /// Predicted pivot-point poses `[x, y, ψ]`, stage 0 first.
    pub poses: Vec<[f64; 3]>,
}

/// Run `sim` (built from `scn`) for `duration` seconds into `rec`, and return the run summary and the
/// predictions recorded every [`HORIZON_EVERY`] guidance steps (none for a law without a prediction).
///
/// `stop` is asked after every plant step; when it says true the run ends there (a recorder whose
/// file write failed stops the run at once instead of at its end: docs/outputs.md, "Write failures").
pub fn run_with_horizon<R: Recorder>(
    sim: &mut Simulation,
    scn: &Scenario,
    duration: f64,
    rec: &mut R,
    stop: impl Fn(&R) -> bool,
) -> Result<(RunSummary, Vec<HorizonStep>), SimError> {
    let path = scn.path.build().ok().map(|(p, _)| p);
    let dt = (scn.guidance.law == "lnmpc").then_some(scn.guidance.lnmpc.dt);
    let mut out = Vec::new();
    let n = (duration / scn.rates.plant_dt).round() as u64;
    // As `Simulation::run_for`: `mission.end = "at-path-end"` ends the run when the mission is complete.
    let stop_at_end = scn.mission.end == vrp_guidance::sim::MissionEnd::AtPathEnd;
    for _ in 0..n {
        let before = sim.summary().guidance_steps;
        sim.step(rec)?;
        if stop(rec) || (stop_at_end && sim.summary().mission_complete.is_some()) {
            break;
        }
        let g = sim.summary().guidance_steps;
        if g == before || !(g - 1).is_multiple_of(HORIZON_EVERY) {
            continue;
        }
        let (Some(path), Some(dt), Some(s), Some(pred)) = (
            path.as_deref(),
            dt,
            sim.last_sample(),
            sim.guidance().predicted_errors(),
        ) else {
            continue;
        };
        out.push(HorizonStep {
            t: s.t,
            poses: vrp_guidance::vrp::predicted_poses(
                path,
                s.zeta,
                scn.reference.ud,
                scn.reference.ex,
                s.beta_hat.unwrap_or(0.0),
                dt,
                pred,
            ),
        });
    }
    Ok((*sim.summary(), out))
}

/// The rows of `horizon.csv` column by column ([`HORIZON_COLUMNS`]: `t`, `stage`, `x`, `y`, `psi`), as
/// the Python package returns them.
pub fn columns(steps: &[HorizonStep]) -> [Vec<f64>; 5] {
    let mut cols: [Vec<f64>; 5] = Default::default();
    for s in steps {
        for (k, p) in s.poses.iter().enumerate() {
            for (c, v) in cols.iter_mut().zip([s.t, k as f64, p[0], p[1], p[2]]) {
                c.push(v);
            }
        }
    }
    cols
}

/// Write `steps` as `horizon.csv` rows (header first).
pub fn write_csv<W: Write>(mut w: W, steps: &[HorizonStep]) -> std::io::Result<W> {
    writeln!(w, "{}", HORIZON_COLUMNS.join(","))?;
    for s in steps {
        for (k, p) in s.poses.iter().enumerate() {
            writeln!(w, "{},{k},{},{},{}", s.t, p[0], p[1], p[2])?;
        }
    }
    w.flush()?;
    Ok(w)
}
