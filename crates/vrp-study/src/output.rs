//! Run outputs: the time-series CSV (schema in the README) and the JSON summary.

use std::io::Write;
use vrp_guidance::sim::{Recorder, Sample};

/// CSV columns, in order. SI units, radians. Empty cells mean "not produced by this run".
pub const CSV_COLUMNS: &[&str] = &[
    "t",
    "x",
    "y",
    "psi",
    "u",
    "v",
    "r",
    "zeta",
    "x_d",
    "y_d",
    "x_e",
    "y_e",
    "psi_e",
    "gamma_d",
    "beta_true",
    "beta_hat",
    "u_ref",
    "r_ref",
    "u_e",
    "r_e",
    "tau_x",
    "tau_n",
    "sat_x",
    "sat_n",
    "current_speed",
    "current_dir",
    "iterations",
    "status",
    "cost",
    "clf_active",
    "fallback",
    "beta_law",
    "s_eps_11",
    "s_eps_12",
    "s_eps_22",
    "s_beta",
    "s_u",
    "s_r",
    "x_meas",
    "y_meas",
    "psi_meas",
    "u_meas",
    "v_meas",
    "r_meas",
];

/// Number of time-series columns ([`CSV_COLUMNS`]).
pub const N_COLUMNS: usize = CSV_COLUMNS.len();

/// The values of one sample, column by column ([`CSV_COLUMNS`]): `None` where the CSV cell is empty
/// ("not produced by this run"). Counts, status codes and flags are whole numbers (exact in `f64`).
/// The CSV ([`csv_row`]) and the Python package's arrays are both made from these values.
pub fn sample_values(s: &Sample) -> [Option<f64>; N_COLUMNS] {
    let obs = s.observer;
    let g = &s.guidance;
    let m = s.measured;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    [
        Some(s.t),
        Some(s.eta[0]),
        Some(s.eta[1]),
        Some(s.eta[2]),
        Some(s.nu[0]),
        Some(s.nu[1]),
        Some(s.nu[2]),
        Some(s.zeta),
        Some(s.pd[0]),
        Some(s.pd[1]),
        Some(s.errors.x_e),
        Some(s.errors.y_e),
        Some(s.errors.psi_e),
        Some(s.errors.gamma_d),
        Some(s.beta_true),
        s.beta_hat,
        Some(s.command.u_ref),
        Some(s.command.r_ref),
        Some(s.nu[0] - s.command.u_ref),
        Some(s.nu[2] - s.command.r_ref),
        Some(s.tau.surge),
        Some(s.tau.yaw),
        Some(flag(s.saturated.0)),
        Some(flag(s.saturated.1)),
        Some(s.current.speed),
        Some(s.current.direction),
        g.iterations.map(f64::from),
        g.status.map(f64::from),
        g.cost,
        g.clf_active.map(flag),
        Some(flag(g.fallback)),
        g.beta_estimate,
        obs.map(|o| o.s_eps[0][0]),
        obs.map(|o| o.s_eps[0][1]),
        obs.map(|o| o.s_eps[1][1]),
        obs.map(|o| o.s_beta),
        Some(s.inner.s_u),
        Some(s.inner.s_r),
        // What the sensors handed to the guidance system (empty with ideal sensors, when it held,
        // and for a velocity or yaw rate that did not arrive this instant).
        m.map(|m| m.x),
        m.map(|m| m.y),
        m.map(|m| m.psi),
        m.and_then(|m| m.ground_velocity).map(|v| v[0]),
        m.and_then(|m| m.ground_velocity).map(|v| v[1]),
        m.and_then(|m| m.yaw_rate),
    ]
}

/// One CSV line for a sample (no newline). Numbers use Rust's shortest round-trip formatting, so a
/// seed gives byte-identical files (whole numbers print without a decimal point: `3`, `0`, `1`).
pub fn csv_row(s: &Sample) -> String {
    let mut line = String::with_capacity(600);
    for (i, v) in sample_values(s).iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        if let Some(x) = v {
            use std::fmt::Write as _;
            let _ = write!(line, "{x}");
        }
    }
    line
}

/// Header of the optional solver-timing CSV (`t`, wall-clock solve time in µs).
pub const TIMING_COLUMNS: &[&str] = &["t", "solve_time_us"];

/// Rows between two flushes of [`CsvRecorder`]: a write failure (disk full) shows within this many rows.
pub const FLUSH_EVERY_ROWS: u64 = 1000;

/// Streams samples to a CSV writer. I/O errors are kept and reported by [`CsvRecorder::finish`];
/// after the first one nothing more is written and [`CsvRecorder::failed`] turns true, so a caller
/// can stop the run. The writers are flushed every [`FLUSH_EVERY_ROWS`] rows.
///
/// Wall-clock solve times are not in the time series (they differ from run to run, and a seed must
/// give byte-identical files); [`CsvRecorder::with_timing`] sends them to a second writer.
pub struct CsvRecorder<W: Write> {
    out: W,
    timing: Option<W>,
    error: Option<std::io::Error>,
    timing_failed: bool,
    rows: u64,
}

impl<W: Write> CsvRecorder<W> {
    /// Write the header and return the recorder.
    pub fn new(mut out: W) -> std::io::Result<Self> {
        writeln!(out, "{}", CSV_COLUMNS.join(","))?;
        Ok(Self {
            out,
            timing: None,
            error: None,
            timing_failed: false,
            rows: 0,
        })
    }

    /// Like [`CsvRecorder::new`], and also write `t, solve_time_us` rows to `timing` for every sample
    /// whose guidance law reports a solve time.
    pub fn with_timing(out: W, mut timing: W) -> std::io::Result<Self> {
        writeln!(timing, "{}", TIMING_COLUMNS.join(","))?;
        let mut rec = Self::new(out)?;
        rec.timing = Some(timing);
        Ok(rec)
    }

    /// Whether a write has failed (the error is returned by [`CsvRecorder::finish`]).
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    /// Flush both writers now (the first error is returned and kept).
    pub fn flush(&mut self) -> std::io::Result<()> {
        if let Some(e) = &self.error {
            return Err(std::io::Error::new(e.kind(), e.to_string()));
        }
        if let Err(e) = self.out.flush() {
            let r = std::io::Error::new(e.kind(), e.to_string());
            self.error = Some(e);
            return Err(r);
        }
        if let Some(Err(e)) = self.timing.as_mut().map(|t| t.flush()) {
            let r = std::io::Error::new(e.kind(), e.to_string());
            self.error = Some(e);
            self.timing_failed = true;
            return Err(r);
        }
        Ok(())
    }

    /// Whether the failure (if any) was in the timing writer rather than the time series.
    pub fn timing_failed(&self) -> bool {
        self.timing_failed
    }

    /// Flush and return the writer and the row count, or the first I/O error.
    pub fn finish(mut self) -> std::io::Result<(W, u64)> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        if let Some(t) = self.timing.as_mut() {
            if let Err(e) = t.flush() {
                self.timing_failed = true;
                return Err(e);
            }
        }
        Ok((self.out, self.rows))
    }
}

impl<W: Write> Recorder for CsvRecorder<W> {
    fn record(&mut self, s: &Sample) {
        if self.error.is_none() {
            if let Err(e) = writeln!(self.out, "{}", csv_row(s)) {
                self.error = Some(e);
                return;
            }
            self.rows += 1;
            if let (Some(t), Some(us)) = (self.timing.as_mut(), s.guidance.solve_time_us) {
                if let Err(e) = writeln!(t, "{},{us}", s.t) {
                    self.error = Some(e);
                    self.timing_failed = true;
                    return;
                }
            }
            if self.rows.is_multiple_of(FLUSH_EVERY_ROWS) {
                if let Err(e) = self.out.flush() {
                    self.error = Some(e);
                } else if let Some(Err(e)) = self.timing.as_mut().map(|t| t.flush()) {
                    self.error = Some(e);
                    self.timing_failed = true;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that takes `left` bytes, then fails like a full disk.
    struct FailAfter {
        left: usize,
        taken: usize,
    }

    impl Write for FailAfter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.left {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            self.left -= buf.len();
            self.taken += buf.len();
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn write_failure_is_kept_and_stops_writing() {
        let sample = Sample::default();
        let row = csv_row(&sample).len() + 1;
        let header = CSV_COLUMNS.join(",").len() + 1;
        // Unbuffered: room for the header and exactly 3 rows.
        let mut rec = CsvRecorder::new(FailAfter {
            left: header + 3 * row,
            taken: 0,
        })
        .unwrap();
        for _ in 0..3 {
            rec.record(&sample);
            assert!(!rec.failed());
        }
        rec.record(&sample);
        assert!(rec.failed());
        rec.record(&sample); // ignored, no panic
        let err = rec.finish().err().expect("the failure is reported");
        assert_eq!(err.raw_os_error(), Some(28));
    }

    #[test]
    fn buffered_failure_shows_within_one_flush() {
        // Behind an 8 KiB buffer the failure shows at the latest at the periodic flush.
        let sample = Sample::default();
        let mut rec = CsvRecorder::new(std::io::BufWriter::new(FailAfter {
            left: 1000,
            taken: 0,
        }))
        .unwrap();
        let mut n = 0;
        while !rec.failed() {
            rec.record(&sample);
            n += 1;
            assert!(n <= FLUSH_EVERY_ROWS, "no failure after {n} rows");
        }
    }
}
