//! Bounds on the work, the output and the memory of one run or one study, all checked before any
//! work starts (the CLI documents them in `docs/outputs.md`, "Bounds"; the Python package applies the
//! same ones). A refusal names the limit and how to lift it.

use crate::bail;
use crate::error::Result;
use vrp_guidance::scenario::Scenario;

/// Most simulated plant steps of one command (a run, or a whole study): about 3 h of computing for the
/// paper's controllers. Not lifted by `--allow-large`.
pub const MAX_PLANT_STEPS: u64 = 1_000_000_000;
/// Plant steps above which a command warns that it will take long (minutes or more).
pub const WARN_PLANT_STEPS: u64 = 100_000_000;
/// Estimated output above which a command warns (bytes).
pub const WARN_OUTPUT_BYTES: u64 = 100_000_000;
/// Estimated output (files, or samples held in memory) above which a command refuses unless
/// `--allow-large` (bytes).
pub const MAX_OUTPUT_BYTES: u64 = 2_000_000_000;
/// Bytes of one `timeseries.csv` row, as an estimate (measured ≈ 548 for the paper presets).
pub const CSV_ROW_BYTES: u64 = 600;
/// Bytes of one `solver_timing.csv` row, as an estimate (measured ≈ 18).
pub const TIMING_ROW_BYTES: u64 = 24;
/// `n` bytes in words (`1.5 GB`).
pub fn human_bytes(n: u64) -> String {
    let x = n as f64;
    if x >= 1e12 {
        format!("{:.1} TB", x / 1e12)
    } else if x >= 1e9 {
        format!("{:.1} GB", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.1} MB", x / 1e6)
    } else if x >= 1e3 {
        format!("{:.1} kB", x / 1e3)
    } else {
        format!("{n} B")
    }
}

/// What a command will cost, estimated before it starts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Estimate {
    /// Simulated plant steps.
    pub plant_steps: f64,
    /// Bytes written to files.
    pub output_bytes: f64,
    /// Bytes of samples held in memory at the peak.
    pub memory_bytes: f64,
}

/// Recorded samples of one run of `s` (one per `record_every` guidance steps).
pub fn samples_of(s: &Scenario) -> f64 {
    (s.duration / s.rates.guidance_dt / f64::from(s.rates.record_every.max(1))).floor() + 1.0
}

/// The estimate of `vrpg run` for `s` (time series plus solver timing, streamed to disk).
pub fn run_estimate(s: &Scenario) -> Estimate {
    let rows = samples_of(s);
    Estimate {
        plant_steps: s.duration / s.rates.plant_dt,
        output_bytes: rows * (CSV_ROW_BYTES + TIMING_ROW_BYTES) as f64,
        memory_bytes: 0.0,
    }
}

/// `x` above `limit`, or not a number (a NaN estimate is refused, never let through).
fn exceeds(x: f64, limit: u64) -> bool {
    !matches!(
        x.partial_cmp(&(limit as f64)),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

impl Estimate {
    /// Refuse past the limits (the output ones unless `allow_large`); `Ok(Some(warning))` well below.
    pub fn check(&self, allow_large: bool) -> Result<Option<String>> {
        self.check_with(allow_large, "--allow-large")
    }

    /// [`Self::check`], naming the switch that lifts the output and memory limits as `lift` (the
    /// Python package: `allow_large=True`).
    pub fn check_with(&self, allow_large: bool, lift: &str) -> Result<Option<String>> {
        if exceeds(self.plant_steps, MAX_PLANT_STEPS) {
            bail!(
                "this would simulate {:.3e} plant steps (duration / rates.plant_dt), above the limit of {:.0e}; shorten the duration or lengthen rates.plant_dt",
                self.plant_steps,
                MAX_PLANT_STEPS as f64
            );
        }
        let big = |x: f64| human_bytes(x.min(u64::MAX as f64) as u64);
        if !allow_large {
            if exceeds(self.output_bytes, MAX_OUTPUT_BYTES) {
                bail!(
                    "this would write about {} of output, above the limit of {}; shorten the duration, record less often (rates.record_every), or pass {lift}",
                    big(self.output_bytes),
                    big(MAX_OUTPUT_BYTES as f64)
                );
            }
            if exceeds(self.memory_bytes, MAX_OUTPUT_BYTES) {
                bail!(
                    "this would hold about {} of samples in memory, above the limit of {}; shorten the duration, use fewer runs, or pass {lift}",
                    big(self.memory_bytes),
                    big(MAX_OUTPUT_BYTES as f64)
                );
            }
        }
        let most = self.output_bytes.max(self.memory_bytes);
        Ok(
            (most > WARN_OUTPUT_BYTES as f64 || self.plant_steps > WARN_PLANT_STEPS as f64).then(
                || {
                    format!(
                        "warning: this simulates {:.2e} plant steps (about {:.0} min at 10 µs each), writes about {} of output and holds about {} in memory",
                        self.plant_steps,
                        self.plant_steps * 1e-5 / 60.0,
                        big(self.output_bytes),
                        big(self.memory_bytes)
                    )
                },
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::read_capped;

    #[test]
    fn dev_zero_is_refused_quickly() {
        let e = read_capped(std::path::Path::new("/dev/zero"), 1024, "scenario file").unwrap_err();
        assert!(e.to_string().contains("larger than 1024 bytes"), "{e}");
    }

    #[test]
    fn run_estimate_matches_a_measured_run() {
        // Measured: 100 s of paper-constant-current wrote 1001 rows, 548 003 + 17 652 bytes.
        let mut s = Scenario::preset("paper-constant-current").unwrap();
        s.duration = 100.0;
        let e = run_estimate(&s);
        let measured = 548_003.0 + 17_652.0;
        assert!((e.output_bytes / measured - 1.0).abs() < 0.15, "{e:?}");
        assert_eq!(e.plant_steps, 10_000.0);
    }

    #[test]
    fn limits_refuse_and_warn() {
        let e = Estimate {
            plant_steps: 1e10,
            ..Default::default()
        };
        assert!(e
            .check(true)
            .unwrap_err()
            .to_string()
            .contains("plant steps"));
        let e = Estimate {
            output_bytes: 3e9,
            ..Default::default()
        };
        assert!(e
            .check(false)
            .unwrap_err()
            .to_string()
            .contains("--allow-large"));
        assert!(e.check(true).unwrap().is_some());
        assert!(Estimate::default().check(false).unwrap().is_none());
        let nan = Estimate {
            plant_steps: f64::NAN,
            ..Default::default()
        };
        assert!(nan.check(true).is_err(), "a NaN estimate must be refused");
    }
}
