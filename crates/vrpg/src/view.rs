//! `vrpg view`: one self-contained HTML replay of one or more runs (scripts, styles and data inlined;
//! nothing is fetched when it is opened).
//!
//! Inputs: a run folder of `vrpg run` (`timeseries.csv`, `summary.json`, optional `horizon.csv`), or a
//! results folder of `vrpg reproduce` (`study.json`, `runs/scenario/<id>.csv`, optional
//! `runs/scenario/<id>.horizon.csv`), whose scenario runs of one current type are overlaid in the
//! report's colours. The page (`assets/viewer/replay.{html,css,js}`, hand-written canvas drawing, no
//! JavaScript library) draws the top-down NED view to scale, linked time-series panels and controls;
//! see `docs/viewer.md`.

use anyhow::{anyhow, bail, Context, Result};
use serde_json::{json, Value};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use vrp_guidance::scenario::Scenario;

static TEMPLATE: &str = include_str!("../assets/viewer/replay.html");
static STYLE: &str = include_str!("../assets/viewer/replay.css");
static SCRIPT: &str = include_str!("../assets/viewer/replay.js");

/// The marker in every page `vrpg view` writes; a file without it is not replaced without `--force`.
pub const GENERATOR_MARK: &str = "<meta name=\"generator\" content=\"vrpg view\">";

/// Points drawn for the reference path.
const PATH_POINTS: usize = 721;

/// Hull outlines by vehicle preset: (length, beam) in metres, from each vehicle's public model
/// (`docs/viewer.md`). Other vehicles get a nominal outline scaled from the VRP offset.
const HULLS: &[(&str, f64, f64)] = &[("blucy", 2.0, 0.5), ("otter", 2.0, 1.08)];

/// Report label and colour of the paper-set controller a run folder's scenario is (run folders do
/// not carry a colour): the first controller with the run's guidance law whose own settings
/// (overrides) agree with the run's guidance section — so a run with `formulation = "paper"` is
/// "LNMPC (paper)" and one with the default smooth formulation is "LNMPC".
fn known_colour(scenario: &Scenario) -> Option<(String, [u8; 3])> {
    vrp_study::study::paper_set(true)
        .into_iter()
        .find(|c| {
            c.law == scenario.guidance.law
                && c.apply(scenario)
                    .is_ok_and(|s| s.guidance == scenario.guidance)
        })
        .map(|c| (c.label, c.colour))
}

/// Fallback palette (Okabe–Ito) for runs without a known colour.
const PALETTE: &[[u8; 3]] = &[
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [230, 159, 0],
    [86, 180, 233],
];

/// One run to replay.
#[derive(Debug, Clone)]
pub struct ReplayRun {
    /// Legend label.
    pub label: String,
    /// Colour.
    pub colour: [u8; 3],
    /// The run's scenario (path, E_x, vehicle).
    pub scenario: Scenario,
    /// The time series, by CSV column name (`None` = empty cell).
    pub columns: HashMap<String, Vec<Option<f64>>>,
    /// Recorded predictions: (t, stage, x, y) rows of `horizon.csv`.
    pub horizon: Vec<[f64; 4]>,
}

fn read_csv(path: &Path) -> Result<HashMap<String, Vec<Option<f64>>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines
        .next()
        .ok_or_else(|| anyhow!("{}: empty file", path.display()))?
        .split(',')
        .collect();
    let mut cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); head.len()];
    for (n, line) in lines.enumerate() {
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != head.len() {
            bail!(
                "{} line {}: {} cells, the header has {}",
                path.display(),
                n + 2,
                cells.len(),
                head.len()
            );
        }
        for (c, v) in cols.iter_mut().zip(cells) {
            c.push(if v.is_empty() {
                None
            } else {
                Some(v.parse::<f64>().map_err(|_| {
                    anyhow!("{} line {}: '{v}' is not a number", path.display(), n + 2)
                })?)
            });
        }
    }
    Ok(head.into_iter().map(String::from).zip(cols).collect())
}

fn read_horizon(path: &Path) -> Result<Vec<[f64; 4]>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let c = read_csv(path)?;
    let col = |k: &str| {
        c.get(k)
            .ok_or_else(|| anyhow!("{}: no column '{k}'", path.display()))
    };
    let (t, k, x, y) = (col("t")?, col("stage")?, col("x")?, col("y")?);
    Ok((0..t.len())
        .filter_map(|i| Some([t[i]?, k[i]?, x[i]?, y[i]?]))
        .collect())
}

/// Load a `vrpg run` folder.
pub fn load_run_dir(dir: &Path, index: usize) -> Result<ReplayRun> {
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary)
        .with_context(|| format!("cannot read {}", summary.display()))?;
    let doc: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", summary.display()))?;
    let scenario: Scenario = serde_json::from_value(doc["config"].clone())
        .with_context(|| format!("{}: no valid 'config'", summary.display()))?;
    let (label, colour) = match known_colour(&scenario) {
        Some(lc) => lc,
        None => (
            scenario.guidance.law.clone(),
            PALETTE[index % PALETTE.len()],
        ),
    };
    Ok(ReplayRun {
        label: format!("{label} ({})", scenario.name),
        colour,
        columns: read_csv(&dir.join("timeseries.csv"))?,
        horizon: read_horizon(&dir.join("horizon.csv"))?,
        scenario,
    })
}

/// The current types of a `vrpg reproduce` folder's scenario runs, in study order.
pub fn results_currents(dir: &Path) -> Result<Vec<String>> {
    let study = read_study(dir)?;
    let mut out: Vec<String> = Vec::new();
    for j in study["jobs"].as_array().into_iter().flatten() {
        if j["group"] == "scenario" {
            if let Some(c) = j["current"].as_str() {
                if !out.iter().any(|x| x == c) {
                    out.push(c.to_string());
                }
            }
        }
    }
    Ok(out)
}

fn read_study(dir: &Path) -> Result<Value> {
    let p = dir.join("study.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not JSON", p.display()))
}

/// Load the scenario runs of current type `current` (`constant`, `varying`) from a `vrpg reproduce`
/// folder, in controller order, with the report's labels and colours.
pub fn load_results_dir(dir: &Path, current: &str) -> Result<Vec<ReplayRun>> {
    let study = read_study(dir)?;
    let controllers = study["controllers"]
        .as_array()
        .ok_or_else(|| anyhow!("{}: no controllers", dir.join("study.json").display()))?;
    let mut runs = Vec::new();
    for j in study["jobs"].as_array().into_iter().flatten() {
        if j["group"] != "scenario" || j["current"] != current {
            continue;
        }
        let id = j["id"]
            .as_str()
            .ok_or_else(|| anyhow!("study.json: a job without an id"))?;
        let c = &controllers[j["controller"].as_u64().unwrap_or(0) as usize];
        let colour = c["colour"]
            .as_array()
            .map(|a| [0, 1, 2].map(|i| a.get(i).and_then(Value::as_u64).unwrap_or(0) as u8))
            .unwrap_or(PALETTE[runs.len() % PALETTE.len()]);
        let scenario: Scenario = serde_json::from_value(study["scenarios"][id].clone())
            .with_context(|| format!("study.json: job {id}: no valid scenario"))?;
        runs.push(ReplayRun {
            label: c["label"].as_str().unwrap_or(id).to_string(),
            colour,
            columns: read_csv(&dir.join("runs").join(format!("{id}.csv")))?,
            horizon: read_horizon(&dir.join("runs").join(format!("{id}.horizon.csv")))?,
            scenario,
        });
    }
    if runs.is_empty() {
        let have = results_currents(dir)?;
        bail!(
            "{}: no scenario runs under '{current}' (have: {})",
            dir.display(),
            have.join(", ")
        );
    }
    Ok(runs)
}

fn round(v: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (v * s).round() / s
}

/// The replay page for `runs` (one file: styles, script and data inlined).
pub fn replay_html(title: &str, runs: &[ReplayRun]) -> Result<String> {
    let first = runs.first().ok_or_else(|| anyhow!("nothing to replay"))?;
    let scn = &first.scenario;
    let (path, zeta0) = scn.path.build().map_err(|e| anyhow!("{e}"))?;
    let zeta = |r: &ReplayRun| r.columns.get("zeta").cloned().unwrap_or_default();
    let (lo, hi) = match path.period() {
        Some(p) => (zeta0, zeta0 + p),
        None => runs
            .iter()
            .flat_map(|r| zeta(r).into_iter().flatten())
            .fold((zeta0, zeta0), |(a, b), v| (a.min(v), b.max(v))),
    };
    let (mut pn, mut pe) = (Vec::new(), Vec::new());
    for i in 0..PATH_POINTS {
        let p = path
            .eval(lo + (hi - lo) * i as f64 / (PATH_POINTS - 1) as f64)
            .p;
        pn.push(round(p[0], 3));
        pe.push(round(p[1], 3));
    }
    let preset = scn.vehicle.preset.as_str();
    let (length, beam, hull_note) = match HULLS.iter().find(|h| h.0 == preset) {
        Some(h) => (
            h.1,
            h.2,
            format!("hull outline {} m × {} m ({preset})", h.1, h.2),
        ),
        None => {
            let l = 2.5 * scn.reference.ex;
            (
                l,
                0.25 * l,
                format!("hull outline nominal ({l:.2} m × {:.2} m): no dimensions known for vehicle '{preset}'", 0.25 * l),
            )
        }
    };
    let mut max_current: f64 = 0.0;
    let mut out_runs = Vec::new();
    for r in runs {
        let col = |k: &str| -> Result<&Vec<Option<f64>>> {
            r.columns
                .get(k)
                .ok_or_else(|| anyhow!("run '{}': no column '{k}' in its time series", r.label))
        };
        let series = |k: &str, d: i32| -> Result<Value> {
            Ok(Value::Array(
                col(k)?
                    .iter()
                    .map(|v| v.map(|x| json!(round(x, d))).unwrap_or(Value::Null))
                    .collect(),
            ))
        };
        let t = col("t")?;
        if t.iter().any(Option::is_none) || t.is_empty() {
            bail!("run '{}': time column empty or incomplete", r.label);
        }
        max_current = col("current_speed")?
            .iter()
            .flatten()
            .fold(max_current, |a, &b| a.max(b));
        // β̂: the observer's, else the law's own estimate.
        let bh: Vec<Value> = col("beta_hat")?
            .iter()
            .zip(col("beta_law")?.iter())
            .map(|(a, b)| a.or(*b).map(|x| json!(round(x, 4))).unwrap_or(Value::Null))
            .collect();
        let horizon = if r.horizon.is_empty() {
            Value::Null
        } else {
            let n = r
                .horizon
                .iter()
                .take_while(|h| h[0] == r.horizon[0][0])
                .count();
            let (mut ht, mut hx, mut hy) = (Vec::new(), Vec::new(), Vec::new());
            for (i, h) in r.horizon.iter().enumerate() {
                if i.is_multiple_of(n) {
                    ht.push(json!(h[0]));
                }
                hx.push(json!(round(h[2], 2)));
                hy.push(json!(round(h[3], 2)));
            }
            if !r.horizon.len().is_multiple_of(n) {
                bail!("run '{}': horizon.csv has ragged predictions", r.label);
            }
            json!({"t": ht, "n": n, "x": hx, "y": hy})
        };
        out_runs.push(json!({
            "label": r.label,
            "colour": format!("#{:02x}{:02x}{:02x}", r.colour[0], r.colour[1], r.colour[2]),
            "t": series("t", 3)?,
            "x": series("x", 3)?, "y": series("y", 3)?, "psi": series("psi", 4)?,
            "xd": series("x_d", 3)?, "yd": series("y_d", 3)?,
            "xe": series("x_e", 3)?, "ye": series("y_e", 3)?, "psie": series("psi_e", 4)?,
            "u": series("u", 3)?, "uref": series("u_ref", 3)?,
            "r": series("r", 4)?, "rref": series("r_ref", 4)?,
            "taux": series("tau_x", 2)?, "taun": series("tau_n", 2)?,
            "beta": series("beta_true", 4)?, "betahat": Value::Array(bh),
            "vc": series("current_speed", 3)?, "dirc": series("current_dir", 4)?,
            "horizon": horizon,
        }));
    }
    let doc = json!({
        "title": title,
        "ex": scn.reference.ex,
        "hull": {"length": length, "beam": beam},
        "path": {"n": pn, "e": pe},
        "max_current": max_current,
        "notes": format!(
            "{title}. Written by vrpg {} (vrpg view). Positions NED (m), North up; {hull_note}; \
             angles in the panels in degrees. The LNMPC's prediction is recorded every {} guidance steps.",
            env!("CARGO_PKG_VERSION"),
            vrp_study::horizon::HORIZON_EVERY
        ),
        "runs": out_runs,
    });
    // Inside <script>, "</" would end the element: escape it (JSON allows "\/").
    let data = serde_json::to_string(&doc)?.replace("</", "<\\/");
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    Ok(TEMPLATE
        .replace("__TITLE__", &esc(title))
        .replace("__STYLE__", STYLE)
        .replace("__SCRIPT__", SCRIPT)
        .replace("__DATA__", &data))
}

/// Write `content` to `path` atomically (a temporary sibling renamed over it). An existing file is
/// replaced only if `vrpg view` wrote it (it carries [`GENERATOR_MARK`]) or with `force`.
pub fn write_page(path: &Path, content: &str, force: bool) -> Result<()> {
    if path.is_dir() {
        bail!("--out {}: is a folder; name a file", path.display());
    }
    if path.exists() && !force {
        let mut head = vec![0u8; 512];
        let n = std::fs::File::open(path)
            .and_then(|mut f| std::io::Read::read(&mut f, &mut head))
            .with_context(|| format!("cannot read {}", path.display()))?;
        let ours = String::from_utf8_lossy(&head[..n]).contains(GENERATOR_MARK);
        if !ours {
            bail!(
                "{} exists and was not written by vrpg view; pass --force to replace it",
                path.display()
            );
        }
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("--out {}: no file name", path.display()))?
        .to_string_lossy()
        .into_owned();
    let tmp = dir.join(format!(".{name}.{}.partial", std::process::id()));
    let result = (|| -> Result<()> {
        let mut f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(content.as_bytes())
            .and_then(|_| f.sync_all())
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// What `vrpg view` was pointed at.
pub enum Source {
    /// One or more run folders, overlaid.
    Runs(Vec<PathBuf>),
    /// A results folder and the current type to show.
    Results(PathBuf, String),
}

/// Sort the command line's folders into a [`Source`]; `current` picks a results folder's scenario
/// (default: its first).
pub fn classify(dirs: &[PathBuf], current: Option<&str>) -> Result<Source> {
    let Some(first) = dirs.first() else {
        bail!("vrpg view: name a run folder (of vrpg run) or a results folder (of vrpg reproduce)");
    };
    if first.join("study.json").is_file() {
        if dirs.len() > 1 {
            bail!(
                "vrpg view: a results folder ({}) is viewed alone",
                first.display()
            );
        }
        let have = results_currents(first)?;
        let c = match current {
            Some(c) if have.iter().any(|h| h == c) => c.to_string(),
            Some(c) => bail!(
                "--scenario '{c}': not in {} (have: {})",
                first.display(),
                have.join(", ")
            ),
            None => have
                .first()
                .cloned()
                .ok_or_else(|| anyhow!("{}: no scenario runs", first.display()))?,
        };
        return Ok(Source::Results(first.clone(), c));
    }
    if current.is_some() {
        bail!("--scenario applies to a results folder (of vrpg reproduce) only");
    }
    for d in dirs {
        if !d.join("timeseries.csv").is_file() {
            bail!(
                "{}: neither a run folder (no timeseries.csv) nor a results folder (no study.json)",
                d.display()
            );
        }
    }
    Ok(Source::Runs(dirs.to_vec()))
}

/// Load what `source` names: (title, runs).
pub fn load(source: &Source) -> Result<(String, Vec<ReplayRun>)> {
    match source {
        Source::Runs(dirs) => {
            let runs = dirs
                .iter()
                .enumerate()
                .map(|(i, d)| load_run_dir(d, i))
                .collect::<Result<Vec<_>>>()?;
            let mut runs = runs;
            let mut names: Vec<String> = runs.iter().map(|r| r.scenario.name.clone()).collect();
            names.dedup();
            if names.len() == 1 {
                // One scenario: the labels need not repeat it.
                let suffix = format!(" ({})", names[0]);
                for r in &mut runs {
                    if let Some(l) = r.label.strip_suffix(&suffix) {
                        r.label = l.to_string();
                    }
                }
            }
            Ok((format!("vrpg replay: {}", names.join(", ")), runs))
        }
        Source::Results(dir, current) => {
            let runs = load_results_dir(dir, current)?;
            let words = match current.as_str() {
                "constant" => "scenario (i), constant current",
                "varying" => "scenario (ii), time-varying current",
                other => other,
            };
            Ok((format!("vrpg replay: {words}"), runs))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_folders_get_the_label_of_the_controller_they_are() {
        let mut s = Scenario::preset("paper-varying-current").unwrap();
        assert_eq!(known_colour(&s).unwrap().0, "LNMPC");
        s.guidance.lnmpc.formulation = vrp_guidance::solver::Formulation::Paper;
        assert_eq!(known_colour(&s).unwrap().0, "LNMPC (paper)");
        s.guidance.law = "vrp-pi".into();
        assert_eq!(known_colour(&s).unwrap().0, "VRP-PI");
    }
}
