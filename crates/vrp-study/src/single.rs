//! One run, as `vrpg run` makes it: the overrides of its flags, the bounds checked before it starts,
//! its indices and its `summary.json` document. The CLI streams the samples to `timeseries.csv`; the
//! Python package's `vrp_guidance.run` keeps them in memory ([`run_in_memory`]); both build the
//! summary here, so the two agree number for number.

use crate::error::{Result, StudyError};
use crate::horizon::HorizonStep;
use crate::limits::Estimate;
use crate::output::N_COLUMNS;
use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
use vrp_guidance::model::VehicleParams;
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::{MemoryRecorder, RunSummary, Sample};

/// The overrides `vrpg run` takes as flags (`--guidance`, `--inner-loop`, `--observer`, `--vehicle`,
/// `--duration`, `--seed`) and `vrp_guidance.run` as keywords. `None` keeps the scenario's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOverrides {
    /// `guidance.law`.
    pub guidance: Option<String>,
    /// `inner_loop.kind`.
    pub inner_loop: Option<String>,
    /// `observer.kind`.
    pub observer: Option<String>,
    /// `vehicle.preset`.
    pub vehicle: Option<String>,
    /// `duration` (s).
    pub duration: Option<f64>,
    /// `seed`.
    pub seed: Option<u64>,
}

impl RunOverrides {
    /// `s` with the overrides set, validated as a scenario file is (the error names the field).
    pub fn apply(&self, mut s: Scenario) -> Result<Scenario> {
        if let Some(g) = &self.guidance {
            s.guidance.law = g.clone();
        }
        if let Some(i) = &self.inner_loop {
            s.inner_loop.kind = i.clone();
        }
        if let Some(v) = &self.vehicle {
            s.vehicle.preset = v.clone();
        }
        if let Some(o) = &self.observer {
            s.observer.kind = o.clone();
        }
        if let Some(d) = self.duration {
            s.duration = d;
        }
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        s.validate()
            .map_err(|e| crate::invalid!("{}", crate::config::one_line(&e.to_string())))?;
        Ok(s)
    }
}

/// Largest number of recorded samples a run keeps in memory to compute its indices for the summary
/// (about 1 KB each: ≈ 2 GB at this cap); longer records get `"metrics": {"not_computed": …}` with
/// the reason from `vrpg run`. `rates.record_every` decimates the record.
pub const MAX_METRICS_SAMPLES: f64 = 2e6;

/// Whether `vrpg run` keeps the samples of `s` to compute its indices ([`MAX_METRICS_SAMPLES`]).
pub fn keeps_samples(s: &Scenario) -> bool {
    s.duration / s.rates.guidance_dt / s.rates.record_every as f64 <= MAX_METRICS_SAMPLES
}

/// The `metrics` entry of `summary.json`: the core's indices without the wall-clock solve times (so
/// the summary is the same for the same seed), `{"not_computed": reason}` when they could not be
/// computed, or when the samples were not kept (`samples = None`).
pub fn metrics_entry(s: &Scenario, samples: Option<&[Sample]>) -> Result<serde_json::Value> {
    let v = match samples {
        Some(samples) => match RunMetrics::compute(samples, &MetricsSettings::default()) {
            Ok(mut m) => {
                m.solve_times = None;
                serde_json::to_value(m).map_err(|e| crate::invalid!("{e}"))?
            }
            Err(e) => serde_json::json!({ "not_computed": e.to_string() }),
        },
        None => {
            let expected = s.duration / s.rates.guidance_dt / s.rates.record_every as f64;
            serde_json::json!({ "not_computed": format!(
                "{expected:.0} recorded samples expected, above the {MAX_METRICS_SAMPLES:.0} kept in memory; raise rates.record_every"
            ) })
        }
    };
    Ok(v)
}

/// The `summary.json` document of a finished run of `scn`: counters, saturation fractions, the rows
/// recorded, the final errors, the mission end, the indices ([`metrics_entry`]), the warnings, the
/// vehicle's coefficients and the resolved scenario.
pub fn summary_document(
    scn: &Scenario,
    summary: &RunSummary,
    rows: u64,
    last: Option<&Sample>,
    metrics: serde_json::Value,
    vehicle: &VehicleParams,
) -> Result<serde_json::Value> {
    let resolved = scn
        .resolved()
        .map_err(|e| crate::invalid!("{}", crate::config::one_line(&e.to_string())))?;
    let inner = summary.inner_steps.max(1) as f64;
    Ok(serde_json::json!({
        "scenario": scn.name,
        "duration_s": summary.duration,
        "guidance_steps": summary.guidance_steps,
        "fallbacks": summary.fallbacks,
        "surge_saturated_fraction": summary.surge_saturated_steps as f64 / inner,
        "yaw_saturated_fraction": summary.yaw_saturated_steps as f64 / inner,
        "rows": rows,
        "final": last.map(|s| serde_json::json!({"x_e": s.errors.x_e, "y_e": s.errors.y_e, "psi_e": s.errors.psi_e})),
        "mission_complete": summary.mission_complete.map(|m| serde_json::json!({
            "t": m.t, "x_e": m.x_e, "y_e": m.y_e, "psi_e": m.psi_e, "distance": m.distance
        })),
        "metrics": metrics,
        "warnings": scn.warnings().iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        "vehicle": vehicle,
        "config": resolved,
    }))
}

/// Bytes one recorded sample takes in memory in [`run_in_memory`]: the sample and its column values.
pub const MEMORY_BYTES_PER_SAMPLE: usize = std::mem::size_of::<Sample>() + N_COLUMNS * 8;

/// What [`run_in_memory`] checks before it starts: the run's plant steps and the samples it holds.
pub fn memory_estimate(s: &Scenario) -> Estimate {
    Estimate {
        plant_steps: s.duration / s.rates.plant_dt,
        output_bytes: 0.0,
        memory_bytes: crate::limits::samples_of(s) * MEMORY_BYTES_PER_SAMPLE as f64,
    }
}

/// A run kept in memory.
#[derive(Debug, Clone)]
pub struct InMemoryRun {
    /// The scenario that ran (overrides applied).
    pub scenario: Scenario,
    /// Every recorded sample (the rows of `timeseries.csv`).
    pub samples: Vec<Sample>,
    /// The LNMPC's recorded predictions (the rows of `horizon.csv`; empty for other laws).
    pub horizon: Vec<HorizonStep>,
    /// The `summary.json` document ([`summary_document`]).
    pub summary: serde_json::Value,
}

/// Run `scn` as `vrpg run` does, keeping the samples in memory instead of writing files. The bounds
/// ([`memory_estimate`]) are checked first; `lift` names the switch that lifts the memory bound in
/// the refusal (`allow_large=True`).
pub fn run_in_memory(scn: &Scenario, allow_large: bool, lift: &str) -> Result<InMemoryRun> {
    memory_estimate(scn).check_with(allow_large, lift)?;
    let run_err = |message: String| StudyError::Run {
        id: scn.name.clone(),
        message,
    };
    let mut sim = scn.build().map_err(|e| run_err(e.to_string()))?;
    let mut rec = MemoryRecorder::default();
    let (summary, horizon) =
        crate::horizon::run_with_horizon(&mut sim, scn, scn.duration, &mut rec, |_| false)
            .map_err(|e| run_err(format!("run failed: {e}")))?;
    let samples = rec.samples;
    let kept = keeps_samples(scn).then_some(samples.as_slice());
    let metrics = metrics_entry(scn, kept)?;
    let summary = summary_document(
        scn,
        &summary,
        samples.len() as u64,
        sim.last_sample(),
        metrics,
        sim.plant().params(),
    )?;
    Ok(InMemoryRun {
        scenario: scn.clone(),
        samples,
        horizon,
        summary,
    })
}

/// The samples column by column ([`crate::output::CSV_COLUMNS`] order), `NaN` for an empty cell.
pub fn columns(samples: &[Sample]) -> Vec<Vec<f64>> {
    let mut cols: Vec<Vec<f64>> = (0..N_COLUMNS)
        .map(|_| Vec::with_capacity(samples.len()))
        .collect();
    for s in samples {
        for (c, v) in cols.iter_mut().zip(crate::output::sample_values(s)) {
            c.push(v.unwrap_or(f64::NAN));
        }
    }
    cols
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_are_validated_and_named() {
        let s = Scenario::preset("paper-constant-current").unwrap();
        let o = RunOverrides {
            duration: Some(-1.0),
            ..Default::default()
        };
        let e = o.apply(s.clone()).unwrap_err().to_string();
        assert!(e.starts_with("duration"), "{e}");
        let o = RunOverrides {
            guidance: Some("nope".into()),
            ..Default::default()
        };
        let e = o.apply(s.clone()).unwrap_err().to_string();
        assert!(e.contains("guidance.law") && e.contains("nope"), "{e}");
        let o = RunOverrides {
            seed: Some(7),
            guidance: Some("vrp-pi".into()),
            ..Default::default()
        };
        let t = o.apply(s).unwrap();
        assert_eq!((t.seed, t.guidance.law.as_str()), (7, "vrp-pi"));
    }

    #[test]
    fn a_long_run_in_memory_is_refused_before_it_starts() {
        let mut s = Scenario::preset("paper-constant-current").unwrap();
        s.duration = 1e7;
        let e = run_in_memory(&s, false, "allow_large=True")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("in memory") && e.contains("allow_large=True"),
            "{e}"
        );
    }
}
