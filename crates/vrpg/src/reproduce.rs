//! `vrpg reproduce`: run a [`Study`] in parallel and write every output into a folder.
//!
//! Layout of the output folder:
//! ```text
//! DIR/report.md, report.html      the report (figures embedded in the HTML)
//! DIR/metrics.csv, metrics.json   every run's indices (deterministic: a pure function of the settings)
//! DIR/timing.csv                  wall-clock per run and for the study, solve-time percentiles (not deterministic)
//! DIR/study.json                  settings, controllers, software version
//! DIR/figures.json                every figure's series and their point counts
//! DIR/figures/*.png, *.svg        Figures 4–11 (+ Monte Carlo)
//! DIR/noise.json                  the noisy-sensor comparison (with --with-noise)
//! DIR/runs/<group>/<id>.csv       the time series of every run (the CSV schema in the README)
//! DIR/runs/scenario/<id>.horizon.csv  the LNMPC's predicted trajectories (`vrp_study::horizon`)
//! DIR/replay_<current>.html       animated replay of each scenario's runs (`vrpg view`)
//! ```
//! The folder is claimed, written and committed through [`crate::outdir::OutputDir`] (docs/outputs.md):
//! everything goes into a hidden staging folder beside `DIR` that replaces `DIR` atomically once
//! complete, so an interrupted or failed run (Ctrl-C included) never leaves a folder that looks
//! finished; an existing `DIR` is replaced only with `--force` and only if vrpg made it.

use crate::figures;
use crate::limits::{self, Estimate};
use crate::note;
use crate::outdir::{create_file, write_new_file, OutputDir};
use crate::report;
use anyhow::{anyhow, bail, Context, Result};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use vrp_guidance::sim::Sample;
use vrp_study::output::CsvRecorder;
pub use vrp_study::runner::RunResult;
use vrp_study::study::{Group, Job, Study};
use vrp_study::table;

/// Options of [`run_study`] beyond the study itself.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Replace an existing output folder.
    pub force: bool,
    /// Print progress.
    pub progress: bool,
    /// Go past the output and memory limits of [`crate::limits`].
    pub allow_large: bool,
    /// Also run the ablation (`ablation.md`, `ablation.html`, `ablation.csv`; `docs/ablation.md`).
    pub ablation: bool,
    /// Also run the noisy-sensor comparison (`vrp_study::noise`) and add its section to the report.
    pub with_noise: bool,
}

/// The ablation's grid (around the paper's constant-current preset) and settings (from the study's).
fn ablation_grid(
    study: &Study,
) -> Result<(
    Vec<vrp_study::ablation::Choice>,
    vrp_study::study::StudySettings,
)> {
    let base =
        vrp_guidance::scenario::Scenario::preset(vrp_study::study::CurrentKind::Constant.preset())
            .map_err(|e| anyhow!("{e}"))?;
    Ok((
        vrp_study::ablation::grid(&base),
        vrp_study::ablation::settings(&study.settings),
    ))
}

/// Write one run's time series to `runs_dir/<id>.csv` (scenario runs every sample, the others every
/// `sweep_csv_every`-th); returns the rows written.
fn write_run_csv(study: &Study, job: &Job, samples: &[Sample], runs_dir: &Path) -> Result<u64> {
    let stride = match job.group {
        Group::Scenario => 1,
        _ => study.settings.sweep_csv_every,
    };
    let path = runs_dir.join(format!("{}.csv", job.id));
    let file = create_file(&path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut csv =
        CsvRecorder::new(file).with_context(|| format!("cannot write {}", path.display()))?;
    for s in samples.iter().step_by(stride) {
        vrp_guidance::sim::Recorder::record(&mut csv, s);
        if csv.failed() {
            break;
        }
    }
    let (_, csv_rows) = csv
        .finish()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(csv_rows)
}

enum Progress {
    Bar(indicatif::ProgressBar),
    Lines {
        total: usize,
        next_pct: Mutex<usize>,
    },
    Silent,
}

impl Progress {
    fn new(total: usize, enabled: bool) -> Self {
        if !enabled {
            Progress::Silent
        } else if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} runs  {msg}",
                )
                .expect("static template")
                .progress_chars("=> "),
            );
            Progress::Bar(bar)
        } else {
            Progress::Lines {
                total,
                next_pct: Mutex::new(10),
            }
        }
    }

    fn done(&self, finished: usize, id: &str) {
        match self {
            Progress::Bar(b) => {
                b.set_message(id.to_string());
                b.inc(1);
            }
            Progress::Lines { total, next_pct } => {
                let pct = finished * 100 / (*total).max(1);
                let mut next = next_pct.lock().unwrap_or_else(|p| p.into_inner());
                if pct >= *next || finished == *total {
                    note!("reproduce: {finished}/{total} runs done ({pct} %)");
                    while *next <= pct {
                        *next += 10;
                    }
                }
            }
            Progress::Silent => {}
        }
    }

    fn finish(&self) {
        if let Progress::Bar(b) = self {
            b.finish_and_clear();
        }
    }
}

/// What running `study` on `jobs` threads costs (see [`crate::limits`]): plant steps, files written
/// (run CSVs, plus a fixed allowance for figures and reports), and samples held in memory (every
/// scenario run's samples are kept for the figures; each worker holds one run's samples at a time).
pub fn study_estimate(study: &Study, jobs: usize) -> Estimate {
    let sample = std::mem::size_of::<Sample>() as f64;
    let mut e = Estimate {
        output_bytes: 20e6,
        ..Default::default()
    };
    let mut per_run: Vec<f64> = Vec::with_capacity(study.jobs.len());
    for j in &study.jobs {
        let n = limits::samples_of(&j.scenario);
        let stride = match j.group {
            Group::Scenario => 1,
            _ => study.settings.sweep_csv_every.max(1),
        };
        e.plant_steps += j.scenario.duration / j.scenario.rates.plant_dt;
        e.output_bytes += (n / stride as f64).ceil() * limits::CSV_ROW_BYTES as f64;
        if j.group == Group::Scenario {
            e.memory_bytes += n * sample;
        }
        per_run.push(n * sample);
    }
    per_run.sort_by(|a, b| b.total_cmp(a));
    e.memory_bytes += per_run.iter().take(jobs).sum::<f64>();
    e
}

/// Every check that needs no output folder: `--jobs` in range, every run's scenario valid, the bounds
/// of [`crate::limits`]. Returns the warning to print when the output is large.
pub fn preflight(study: &Study, opts: &RunOptions) -> Result<Option<String>> {
    if !(1..=limits::MAX_JOBS as usize).contains(&opts.jobs) {
        bail!(
            "--jobs = {} is out of range: [1, {}] threads",
            opts.jobs,
            limits::MAX_JOBS
        );
    }
    // A run that cannot start must fail here, not after the folder exists.
    for j in &study.jobs {
        j.scenario
            .validate()
            .map_err(|e| anyhow!("{}: {}", j.id, crate::config::one_line(&e.to_string())))?;
    }
    let mut estimate = study_estimate(study, opts.jobs);
    if opts.ablation {
        // The ablation's runs keep only their metrics: they add plant steps, not output or memory.
        let (choices, settings) = ablation_grid(study)?;
        let runs = vrp_study::ablation::distinct_runs(&choices, &settings)
            .map_err(|e| anyhow!("ablation: {e}"))?;
        for s in &runs {
            s.validate().map_err(|e| {
                anyhow!(
                    "ablation: {}: {}",
                    s.name,
                    crate::config::one_line(&e.to_string())
                )
            })?;
            estimate.plant_steps += s.duration / s.rates.plant_dt;
        }
    }
    Ok(estimate.check(opts.allow_large)?)
}

/// Check everything ([`preflight`]; its warning is the caller's to print), claim `opts.out`
/// (refusing before any work as docs/outputs.md says), run every job of `study`, write the outputs
/// and commit the folder. Returns the run results (in job order) and the total wall time.
pub fn run_study(study: &Study, opts: &RunOptions) -> Result<(Vec<RunResult>, Duration)> {
    preflight(study, opts)?;
    let dir = OutputDir::claim(&opts.out, "study", opts.force)?;
    let r = write_study(
        study,
        opts.jobs,
        opts.progress,
        opts.ablation,
        opts.with_noise,
        dir.staging(),
    )?;
    dir.commit()?;
    Ok(r)
}

/// Run every job of `study` on `jobs` threads and write all outputs into the existing, empty folder
/// `tmp` (a staging folder: see [`run_study`]).
pub fn write_study(
    study: &Study,
    jobs: usize,
    progress: bool,
    ablation: bool,
    with_noise: bool,
    tmp: &Path,
) -> Result<(Vec<RunResult>, Duration)> {
    let progress_on = progress;
    let mut ab_wall = None;
    let runs_dir = tmp.join("runs");
    for g in [Group::Scenario, Group::Sweep, Group::MonteCarlo] {
        std::fs::create_dir_all(runs_dir.join(g.key()))
            .with_context(|| format!("cannot create {}", runs_dir.display()))?;
    }
    std::fs::create_dir_all(tmp.join("figures"))
        .with_context(|| format!("cannot create {}", tmp.join("figures").display()))?;

    let start = Instant::now();
    let progress = Progress::new(study.jobs.len(), progress);
    let results = vrp_study::runner::run_study_jobs(
        study,
        jobs,
        &|n, job| progress.done(n, &job.id),
        &|job, samples| write_run_csv(study, job, samples, &runs_dir).map_err(|e| format!("{e:#}")),
    )?;
    progress.finish();
    let sim_wall = start.elapsed();
    // Wall time of each phase after the simulations (timing.csv rows `study:phase:…`).
    let mut phases: Vec<(&'static str, Duration)> = Vec::new();
    let t = Instant::now();
    write_metrics(study, &results, tmp)?;
    phases.push(("metrics", t.elapsed()));
    // The figures and the replays (with the horizon files they read) need nothing of each other:
    // they are written side by side (each file is the same whichever finishes first).
    let t = Instant::now();
    let (figs, replays) = rayon::join(
        || -> Result<_> {
            let t = Instant::now();
            let figs = figures::draw_all(study, &results, &tmp.join("figures"))?;
            write_new_file(
                &tmp.join("figures.json"),
                (serde_json::to_string_pretty(&figs)? + "\n").as_bytes(),
            )?;
            Ok((figs, t.elapsed()))
        },
        || -> Result<_> {
            let t = Instant::now();
            write_horizons(study, &results, &runs_dir)?;
            let horizons = t.elapsed();
            write_replays(tmp)?;
            Ok((horizons, t.elapsed() - horizons))
        },
    );
    let (figs, figures_wall) = figs?;
    let (horizons_wall, replays_wall) = replays?;
    phases.extend([
        ("figures", figures_wall),
        ("horizon-csv", horizons_wall),
        ("replays", replays_wall),
        ("figures-and-replays", t.elapsed()),
    ]);
    let t = Instant::now();
    let ablation = if ablation {
        let ab_start = Instant::now();
        let (choices, settings) = ablation_grid(study)?;
        let bar = std::sync::OnceLock::new();
        let ab = vrp_study::ablation::run(&choices, &settings, jobs, &|n, total| {
            bar.get_or_init(|| Progress::new(total, progress_on))
                .done(n, "ablation");
        })?;
        if let Some(b) = bar.get() {
            b.finish();
        }
        report::write_ablation(&ab, tmp)?;
        ab_wall = Some((ab_start.elapsed(), ab.simulated_seconds));
        Some(ab)
    } else {
        None
    };
    let noise = if with_noise {
        if progress_on {
            crate::note!(
                "reproduce: noisy-sensor comparison (scenario (ii): noisy, velocity-noise, noisy-kalman, ideal sensors)"
            );
        }
        let n = vrp_study::noise::run(study.settings.seed, Some(study.settings.duration), jobs)?;
        write_new_file(
            &tmp.join("noise.json"),
            (serde_json::to_string_pretty(&n)? + "\n").as_bytes(),
        )?;
        Some(n)
    } else {
        None
    };
    phases.push(("ablation-noise", t.elapsed()));
    let total_wall = start.elapsed();
    let t = Instant::now();
    report::write(
        study,
        &results,
        &figs,
        &report::RunInfo {
            jobs,
            sim_wall,
            total_wall,
        },
        noise.as_ref(),
        ablation.as_ref(),
        tmp,
    )?;
    phases.push(("report", t.elapsed()));
    write_study_timing(study, jobs, sim_wall, total_wall, &phases, ab_wall, tmp)?;
    Ok((results, start.elapsed()))
}

/// The LNMPC's predictions of the scenario runs, beside their time series (for the replays).
fn write_horizons(study: &Study, results: &[RunResult], runs_dir: &Path) -> Result<()> {
    for r in results {
        if let Some(h) = r.horizon.as_deref().filter(|h| !h.is_empty()) {
            let p = runs_dir.join(format!("{}.horizon.csv", study.jobs[r.job].id));
            let f = create_file(&p).with_context(|| format!("cannot create {}", p.display()))?;
            vrp_study::horizon::write_csv(f, h)
                .and_then(|mut w| w.flush())
                .with_context(|| format!("cannot write {}", p.display()))?;
        }
    }
    Ok(())
}

/// One replay per scenario, built from the files already written in `dir` (as `vrpg view DIR`
/// would).
fn write_replays(dir: &Path) -> Result<()> {
    for current in crate::view::results_currents(dir)? {
        let source = crate::view::Source::Results(dir.to_path_buf(), current.clone());
        let (title, runs) = crate::view::load(&source)?;
        write_new_file(
            &dir.join(format!("replay_{current}.html")),
            crate::view::replay_html(&title, &runs)?.as_bytes(),
        )?;
    }
    Ok(())
}

/// Append the whole study's wall times to `timing.csv` (they used to be in the report, which must be
/// the same for the same seed): `study:simulations`, one `study:phase:<name>` row per phase after
/// them (`figures` runs beside `horizon-csv` + `replays`; `figures-and-replays` is the wall time of
/// the pair), and `study:total` (everything but the report).
fn write_study_timing(
    study: &Study,
    jobs: usize,
    sim_wall: Duration,
    total_wall: Duration,
    phases: &[(&str, Duration)],
    ablation: Option<(Duration, f64)>,
    dir: &Path,
) -> Result<()> {
    let path = dir.join("timing.csv");
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(&path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    let sim_s = study.simulated_seconds();
    let mut text = String::new();
    let rows = [(format!("study:simulations:{jobs}-threads"), sim_wall)]
        .into_iter()
        .chain(
            phases
                .iter()
                .map(|(name, w)| (format!("study:phase:{name}:{jobs}-threads"), *w)),
        )
        .chain([(format!("study:total:{jobs}-threads"), total_wall)]);
    for (id, w) in rows {
        let w = w.as_secs_f64();
        text += &format!("{id},{sim_s},{w},{},0,,,,\n", w / sim_s);
    }
    if let Some((w, sim_s)) = ablation {
        let w = w.as_secs_f64();
        text += &format!("ablation:{jobs}-threads,{sim_s},{w},{},0,,,,\n", w / sim_s);
    }
    f.write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

fn write_metrics(study: &Study, results: &[RunResult], dir: &Path) -> Result<()> {
    let rows = table::study_rows(study, results);
    use std::fmt::Write as _;
    write_new_file(
        &dir.join("metrics.json"),
        table::metrics_json(&rows)?.as_bytes(),
    )?;
    write_new_file(
        &dir.join("metrics.csv"),
        table::metrics_csv(&rows)?.as_bytes(),
    )?;
    // Timing (wall clock).
    let mut f = String::new();
    writeln!(
        f,
        "id,simulated_s,wall_s,wall_per_simulated_s,solve_count,solve_p50_us,solve_p90_us,solve_p99_us,solve_max_us"
    )?;
    for r in results {
        let j = &study.jobs[r.job];
        let st = r.metrics.solve_times;
        let o = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
        writeln!(
            f,
            "{},{},{},{},{},{},{},{},{}",
            j.id,
            j.scenario.duration,
            r.wall.as_secs_f64(),
            r.wall.as_secs_f64() / j.scenario.duration,
            st.map(|s| s.count).unwrap_or(0),
            o(st.map(|s| s.p50)),
            o(st.map(|s| s.p90)),
            o(st.map(|s| s.p99)),
            o(st.map(|s| s.max)),
        )?;
    }
    write_new_file(&dir.join("timing.csv"), f.as_bytes())?;
    write_new_file(
        &dir.join("study.json"),
        (serde_json::to_string_pretty(&serde_json::json!({
            "version": env!("CARGO_PKG_VERSION"),
            "settings": study.settings,
            "controllers": study.controllers,
            "jobs": study.jobs,
            // The resolved scenario of each scenario run (the replays draw its path and vehicle).
            "scenarios": study
                .jobs
                .iter()
                .filter(|j| j.group == Group::Scenario)
                .map(|j| (j.id.clone(), &j.scenario))
                .collect::<std::collections::BTreeMap<_, _>>(),
        }))? + "\n")
            .as_bytes(),
    )?;
    Ok(())
}
