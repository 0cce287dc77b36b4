//! The job runner: simulate one job or many in parallel (rayon) and compute their indices.
//!
//! Nothing here writes files: what a caller keeps of each run's samples (the CLI writes a CSV, the
//! Python package keeps arrays) goes through a [`Sink`] called on the worker thread as each run ends.

use crate::error::{Result, StudyError};
use crate::horizon::HorizonStep;
use crate::study::{Group, Job, Study};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
use vrp_guidance::scenario::Scenario;
use vrp_guidance::sim::{MemoryRecorder, Sample};

/// What one job produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Index into `Study::jobs`.
    pub job: usize,
    /// The indices.
    pub metrics: RunMetrics,
    /// The samples, kept for the scenario runs (the figures need them); `None` otherwise.
    pub samples: Option<Vec<Sample>>,
    /// The LNMPC's predictions every few guidance steps ([`crate::horizon`]), kept for the scenario
    /// runs; `None` otherwise (and empty for a law that predicts nothing).
    pub horizon: Option<Vec<HorizonStep>>,
    /// Wall time of the simulation alone (excluding the sink, e.g. CSV writing).
    pub wall: Duration,
    /// What the sink returned (the CLI: rows written to the run's CSV).
    pub csv_rows: u64,
}

/// Called once per finished run with its job and every sample; returns a count kept in
/// [`RunResult::csv_rows`] or a message that fails the study.
pub type Sink<'a> = dyn Fn(&Job, &[Sample]) -> std::result::Result<u64, String> + Sync + 'a;

/// Called after each run with the number of runs finished so far and the job.
pub type Progress<'a> = dyn Fn(usize, &Job) + Sync + 'a;

/// One simulated scenario: its samples (every guidance step), indices and wall time.
#[derive(Debug, Clone)]
pub struct Simulated {
    /// Every recorded sample.
    pub samples: Vec<Sample>,
    /// The indices over all samples.
    pub metrics: RunMetrics,
    /// The law's predictions every [`crate::horizon::HORIZON_EVERY`] guidance steps
    /// ([`simulate_with_horizon`]; empty from [`simulate`]).
    pub horizon: Vec<HorizonStep>,
    /// Wall time of the simulation alone.
    pub wall: Duration,
}

/// Build and run `scenario` for its `duration`, then compute its indices. `id` names it in errors.
/// The law's predictions are not recorded (see [`simulate_with_horizon`]).
pub fn simulate(scenario: &Scenario, metrics: &MetricsSettings, id: &str) -> Result<Simulated> {
    simulate_recording(scenario, metrics, id, false)
}

/// [`simulate`], also recording the law's predictions ([`crate::horizon`]; the replays draw them).
pub fn simulate_with_horizon(
    scenario: &Scenario,
    metrics: &MetricsSettings,
    id: &str,
) -> Result<Simulated> {
    simulate_recording(scenario, metrics, id, true)
}

fn simulate_recording(
    scenario: &Scenario,
    metrics: &MetricsSettings,
    id: &str,
    with_horizon: bool,
) -> Result<Simulated> {
    let run_err = |message: String| StudyError::Run {
        id: id.to_string(),
        message,
    };
    let t0 = Instant::now();
    let mut sim = scenario.build().map_err(|e| run_err(e.to_string()))?;
    let mut rec = MemoryRecorder::default();
    let horizon = if with_horizon {
        crate::horizon::run_with_horizon(&mut sim, scenario, scenario.duration, &mut rec, |_| false)
            .map_err(|e| run_err(e.to_string()))?
            .1
    } else {
        // The same steps (and the same stop at the end of an open path) without the predictions.
        sim.run_for(scenario.duration, &mut rec)
            .map_err(|e| run_err(e.to_string()))?;
        Vec::new()
    };
    let wall = t0.elapsed();
    let metrics =
        RunMetrics::compute(&rec.samples, metrics).map_err(|e| run_err(format!("metrics: {e}")))?;
    Ok(Simulated {
        samples: rec.samples,
        metrics,
        horizon,
        wall,
    })
}

/// Relative simulation cost, used to start the slow jobs first (longest-processing-time scheduling):
/// an optimisation-based law costs far more per step than an explicit one.
pub fn cost(scenario: &Scenario) -> f64 {
    let per_s = if scenario.guidance.law == "lnmpc" {
        50.0
    } else {
        1.0
    };
    per_s * scenario.duration
}

/// Run one job of `study`, hand its samples to `sink`.
pub fn run_job(study: &Study, job: &Job, sink: &Sink) -> Result<RunResult> {
    // Only the scenario runs keep their predictions (for the replays); the others skip recording them.
    let r = if job.group == Group::Scenario {
        simulate_with_horizon(&job.scenario, &study.settings.metrics, &job.id)?
    } else {
        simulate(&job.scenario, &study.settings.metrics, &job.id)?
    };
    let csv_rows = sink(job, &r.samples).map_err(StudyError::Sink)?;
    Ok(RunResult {
        job: job.index,
        metrics: r.metrics,
        samples: (job.group == Group::Scenario).then_some(r.samples),
        horizon: (job.group == Group::Scenario).then_some(r.horizon),
        wall: r.wall,
        csv_rows,
    })
}

/// Stack of each worker thread (bytes).
pub const WORKER_STACK_BYTES: usize = 16 << 20;

/// Run `items` on `threads` worker threads, the costliest first, and return `f`'s results in the
/// order of `items` (so results never depend on the thread count or on finishing order).
///
/// Scheduling is longest-processing-time first from one shared queue: each thread takes the next
/// costliest item as soon as it is free, so the cheap items fill the end and no thread idles while
/// another still has a long run ahead (a split of the list between the threads would leave one
/// thread with the tail of the long runs). After an error no new item is started; the error of
/// the first failed item (in `items` order) is returned.
pub fn par_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    cost: impl Fn(&T) -> f64 + Sync,
    f: impl Fn(usize, &T) -> Result<R> + Sync,
) -> Result<Vec<R>> {
    if threads == 0 {
        crate::bail!("--jobs must be >= 1");
    }
    let costs: Vec<f64> = items.iter().map(&cost).collect();
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by(|&a, &b| costs[b].total_cmp(&costs[a]).then(a.cmp(&b)));
    // An explicit stack size, so that RUST_MIN_STACK (which sets std's default) cannot shrink it.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .stack_size(WORKER_STACK_BYTES)
        .build()
        .map_err(|e| crate::invalid!("cannot start the worker threads: {e}"))?;
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let slots: Vec<Mutex<Option<Result<R>>>> = items.iter().map(|_| Mutex::new(None)).collect();
    pool.scope(|scope| {
        for _ in 0..threads.min(items.len()) {
            scope.spawn(|_| {
                while !failed.load(Ordering::SeqCst) {
                    let Some(&i) = order.get(next.fetch_add(1, Ordering::SeqCst)) else {
                        break;
                    };
                    let r = f(i, &items[i]);
                    if r.is_err() {
                        failed.store(true, Ordering::SeqCst);
                    }
                    *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
                }
            });
        }
    });
    let mut out = Vec::with_capacity(items.len());
    let mut first_error = None;
    for slot in slots {
        match slot.into_inner().unwrap_or_else(|p| p.into_inner()) {
            Some(Ok(r)) => out.push(r),
            Some(Err(e)) => {
                first_error.get_or_insert(e);
            }
            // Not started because an item failed.
            None => {}
        }
    }
    match first_error {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// Run every job of `study` on `threads` threads (the slow jobs first); results in job order.
pub fn run_study_jobs(
    study: &Study,
    threads: usize,
    progress: &Progress,
    sink: &Sink,
) -> Result<Vec<RunResult>> {
    let finished = AtomicUsize::new(0);
    par_map(
        &study.jobs,
        threads,
        |j| cost(&j.scenario),
        |_, job| {
            let r = run_job(study, job, sink);
            let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
            progress(n, job);
            r
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Costs in a shuffled order, so that item order, cost order and halves of the list all differ.
    const COSTS: [f64; 12] = [
        3.0, 50.0, 1.0, 7.0, 50.0, 2.0, 9.0, 0.5, 40.0, 4.0, 1.0, 8.0,
    ];

    /// Item indices in decreasing cost, ties in item order: the order a free thread takes them.
    fn lpt_order() -> Vec<usize> {
        let mut o: Vec<usize> = (0..COSTS.len()).collect();
        o.sort_by(|&a, &b| COSTS[b].total_cmp(&COSTS[a]).then(a.cmp(&b)));
        o
    }

    #[test]
    fn results_are_in_item_order_and_items_start_costliest_first() {
        for threads in [1, 2, 3] {
            let started = Mutex::new(Vec::new());
            let out = par_map(
                &COSTS,
                threads,
                |c| *c,
                |i, c| {
                    started.lock().unwrap().push(i);
                    // Long enough that every thread is busy before the first item ends.
                    std::thread::sleep(Duration::from_millis(3));
                    Ok((i, *c * 2.0))
                },
            )
            .unwrap();
            let expect: Vec<(usize, f64)> = COSTS
                .iter()
                .enumerate()
                .map(|(i, c)| (i, c * 2.0))
                .collect();
            assert_eq!(out, expect, "{threads} threads");
            let started = started.into_inner().unwrap();
            let lpt = lpt_order();
            if threads == 1 {
                assert_eq!(started, lpt);
            }
            // The first `threads` items started are the costliest ones, whichever thread took them
            // (a list split between the threads would start one thread in the middle of it).
            let mut first: Vec<usize> = started[..threads].to_vec();
            first.sort_unstable();
            let mut want = lpt[..threads].to_vec();
            want.sort_unstable();
            assert_eq!(first, want, "{threads} threads: started {started:?}");
        }
    }

    #[test]
    fn an_error_stops_new_items_and_is_reported() {
        let failing = lpt_order()[3];
        let started = Mutex::new(Vec::new());
        let e = par_map(
            &COSTS,
            1,
            |c| *c,
            |i, _| {
                started.lock().unwrap().push(i);
                if i == failing {
                    crate::bail!("item {i} failed");
                }
                Ok(i)
            },
        )
        .unwrap_err();
        assert!(
            e.to_string().contains(&format!("item {failing} failed")),
            "{e}"
        );
        // One thread: the three costlier items and the failing one ran, nothing after it.
        assert_eq!(started.into_inner().unwrap(), lpt_order()[..4].to_vec());
        assert!(par_map(&COSTS, 0, |c| *c, |i, _| Ok(i)).is_err());
    }
}
