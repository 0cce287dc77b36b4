//! `vrpg reproduce --quick` end to end: every expected file, figure data, determinism across runs and
//! `--jobs`, overwrite protection.
//!
//! Uses `--controller-set auto`: the paper's controllers when this binary has them (after the guidance
//! laws are merged), else the foundation stand-ins; the test prints which. Two quick studies run here
//! (a few seconds each with the stand-ins; the LNMPC makes it slower, budget < 60 s for the file).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn vrpg() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vrpg"))
}

fn quick(out: &Path, jobs: usize) -> String {
    let o = vrpg()
        .args([
            "reproduce",
            "--quick",
            "--controller-set",
            "auto",
            "--seed",
            "7",
        ])
        .arg("--out")
        .arg(out)
        .args(["--jobs", &jobs.to_string()])
        .output()
        .expect("run vrpg");
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "vrpg reproduce failed:\n{err}");
    err
}

/// Every file under `dir`, relative path → bytes.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// A run CSV without the `solve_time_us` column (wall clock, the one column that may differ).
fn without_wall_clock(csv: &[u8]) -> String {
    let text = String::from_utf8(csv.to_vec()).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let Some(k) = head.iter().position(|h| *h == "solve_time_us") else {
        return text;
    };
    std::iter::once(head.join(","))
        .chain(lines.map(|l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.remove(k);
            c.join(",")
        }))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn quick_study_is_complete_deterministic_and_protected() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    let log = quick(&a, 2);
    let set = if log.contains("controller set: dev") {
        "dev (stand-ins)"
    } else {
        "paper"
    };
    println!("controller set used: {set}");
    quick(&b, 1);

    let ta = tree(&a);
    let tb = tree(&b);
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "same file list"
    );
    assert!(
        !tmp.path().join(".a.vrpg-staging").exists(),
        "no partial folder left behind"
    );

    // Every expected file exists and is non-empty.
    for f in [
        "report.md",
        "report.html",
        "metrics.csv",
        "metrics.json",
        "timing.csv",
        "study.json",
        "figures.json",
    ] {
        assert!(
            ta.get(Path::new(f)).is_some_and(|v| !v.is_empty()),
            "{f} missing or empty"
        );
    }
    let study: serde_json::Value = serde_json::from_slice(&ta[Path::new("study.json")]).unwrap();
    let jobs = study["jobs"].as_array().unwrap();
    // One replay per current type, overlaying that scenario's runs (one per controller), linked from
    // the report; each carries every sample of its runs' CSVs.
    let report_md = String::from_utf8(ta[Path::new("report.md")].clone()).unwrap();
    for current in ["constant", "varying"] {
        let name = format!("replay_{current}.html");
        let html = String::from_utf8(ta[Path::new(&name)].clone()).unwrap();
        assert!(
            report_md.contains(&format!("]({name})")),
            "report links {name}"
        );
        let open = "<script id=\"replay-data\" type=\"application/json\">";
        let start = html.find(open).unwrap() + open.len();
        let end = start + html[start..].find("</script>").unwrap();
        let doc: serde_json::Value =
            serde_json::from_str(&html[start..end].replace("<\\/", "</")).unwrap();
        let want: Vec<&serde_json::Value> = jobs
            .iter()
            .filter(|j| j["group"] == "scenario" && j["current"] == current)
            .collect();
        let runs = doc["runs"].as_array().unwrap();
        assert_eq!(runs.len(), want.len(), "{name}: runs");
        for (r, j) in runs.iter().zip(&want) {
            let c = &study["controllers"][j["controller"].as_u64().unwrap() as usize];
            assert_eq!(r["label"], c["label"], "{name}: label");
            assert_eq!(r["t"].as_array().unwrap().len(), 600, "{name}: samples");
        }
    }
    let n_ctrl = study["controllers"].as_array().unwrap().len();
    let with_role = |keep: &dyn Fn(&serde_json::Value) -> bool| {
        study["controllers"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| keep(&c["role"]))
            .count()
    };
    // Swept: every controller but the extra LOS laws; drawn (Monte Carlo): the verdicts' three, not
    // the paper's exact LNMPC either.
    let swept = with_role(&|r| r != "extra");
    let drawn = with_role(&|r| r != "extra" && r != "lnmpc-paper");
    // Quick: 2 scenario runs per controller; 3 sweep speeds, none equal to 0.3 → 2 × 3 per swept
    // controller; 2 Monte Carlo draws × 2 currents per drawn controller.
    assert_eq!(jobs.len(), 2 * n_ctrl + 2 * 3 * swept + 2 * 2 * drawn);
    for j in jobs {
        let id = j["id"].as_str().unwrap();
        let csv = ta
            .get(&PathBuf::from(format!("runs/{id}.csv")))
            .unwrap_or_else(|| panic!("no CSV for {id}"));
        let rows = csv.split(|&c| c == b'\n').filter(|l| !l.is_empty()).count() - 1;
        // 60 s at a 0.1 s guidance period = 600 samples; sweep/MC CSVs keep every 10th.
        let expect = if j["group"] == "scenario" { 600 } else { 60 };
        assert_eq!(rows, expect, "{id}: CSV rows");
    }
    let metrics: serde_json::Value =
        serde_json::from_slice(&ta[Path::new("metrics.json")]).unwrap();
    assert_eq!(metrics["runs"].as_array().unwrap().len(), jobs.len());
    let mcsv = String::from_utf8(ta[Path::new("metrics.csv")].clone()).unwrap();
    assert_eq!(mcsv.lines().count(), jobs.len() + 1);

    // Figures: both formats, non-empty, and each series has the expected number of points.
    let figs: serde_json::Value = serde_json::from_slice(&ta[Path::new("figures.json")]).unwrap();
    let figs = figs.as_array().unwrap();
    let names: Vec<&str> = figs.iter().map(|f| f["name"].as_str().unwrap()).collect();
    for stem in [
        "fig04_trajectories_constant",
        "fig05_sideslip_constant",
        "fig06_errors_constant",
        "fig07_trajectories_varying",
        "fig08_sideslip_varying",
        "fig09_errors_varying",
        "fig10_robustness_constant",
        "fig11_robustness_varying",
        "fig12_monte_carlo",
    ] {
        assert!(names.contains(&stem), "figure {stem} not drawn");
        for ext in ["png", "svg"] {
            let f = PathBuf::from(format!("figures/{stem}.{ext}"));
            assert!(
                ta.get(&f).is_some_and(|v| v.len() > 1000),
                "{} missing or tiny",
                f.display()
            );
        }
    }
    assert!(ta[Path::new("figures/fig04_trajectories_constant.png")].starts_with(b"\x89PNG"));
    for f in figs {
        let name = f["name"].as_str().unwrap();
        for p in f["panels"].as_array().unwrap() {
            let series = p["series"].as_array().unwrap();
            let count = |label: &str| {
                series
                    .iter()
                    .find(|s| s["label"] == label)
                    .map(|s| s["points"].as_u64().unwrap())
            };
            let ctrl_series: Vec<u64> = series
                .iter()
                .filter(|s| s["label"] != "reference path" && s["label"] != "start")
                .map(|s| s["points"].as_u64().unwrap())
                .collect();
            if name.contains("trajectories") {
                assert_eq!(count("reference path"), Some(721), "{name}");
                assert_eq!(count("start"), Some(1), "{name}");
                assert_eq!(ctrl_series.len(), n_ctrl, "{name}");
                assert!(
                    ctrl_series.iter().all(|&n| n == 600),
                    "{name}: {ctrl_series:?}"
                );
            } else if name.contains("errors") {
                assert_eq!(ctrl_series.len(), n_ctrl, "{name}");
                assert!(
                    ctrl_series.iter().all(|&n| n == 600),
                    "{name}: {ctrl_series:?}"
                );
            } else if name.contains("sideslip") {
                assert!(!ctrl_series.is_empty(), "{name}");
                assert!(
                    ctrl_series.iter().all(|&n| n == 600),
                    "{name}: {ctrl_series:?}"
                );
            } else if name.contains("robustness") {
                assert_eq!(ctrl_series.len(), swept, "{name}");
                assert!(
                    ctrl_series.iter().all(|&n| n == 3),
                    "{name}: {ctrl_series:?}"
                );
            } else if name.contains("monte_carlo") {
                assert_eq!(ctrl_series.len(), drawn, "{name}");
                assert!(
                    ctrl_series.iter().all(|&n| n == 2),
                    "{name}: {ctrl_series:?}"
                );
            }
        }
    }
    figure_quality(&ta, figs);
    let report = String::from_utf8(ta[Path::new("report.md")].clone()).unwrap();
    for finding in [
        "PI settles with a steady heading offset",
        "LNMPC has lower IAE than PI",
        "PI degrades sharply",
        "AO-LOS tracks slightly better",
    ] {
        assert!(report.contains(finding), "report lacks '{finding}'");
    }
    let html = String::from_utf8(ta[Path::new("report.html")].clone()).unwrap();
    assert_eq!(html.matches("data:image/png;base64,").count(), figs.len());

    // Determinism: metrics byte-identical; run CSVs byte-identical but for the wall-clock column
    // (solve_time_us), across two runs with different --jobs.
    for f in ["metrics.csv", "metrics.json", "study.json", "figures.json"] {
        assert!(
            ta[Path::new(f)] == tb[Path::new(f)],
            "{f} differs between runs"
        );
    }
    for (p, v) in &ta {
        if p.starts_with("runs") {
            assert_eq!(
                without_wall_clock(v),
                without_wall_clock(&tb[p]),
                "{} differs",
                p.display()
            );
        }
    }

    // An existing folder is not overwritten without --force.
    let o = vrpg()
        .args([
            "reproduce",
            "--quick",
            "--controller-set",
            "dev",
            "--quiet",
            "--out",
        ])
        .arg(&a)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert!(
        a.join("report.md").exists(),
        "refused run must not touch the old results"
    );
}

#[test]
fn paper_set_fails_loudly_when_a_law_is_missing() {
    // `--controller-set paper` must either validate every law or fail naming the missing ones; it
    // never silently drops a controller. Checked without running the study (--duration 0 is invalid,
    // so a validating set fails on the duration instead, after the controller check).
    let o = vrpg()
        .args([
            "reproduce",
            "--controller-set",
            "paper",
            "--duration",
            "0",
            "--quiet",
            "--out",
        ])
        .arg(tempfile::tempdir().unwrap().path().join("x"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cannot be built by this binary") || err.contains("duration"),
        "{err}"
    );
    if err.contains("cannot be built") {
        assert!(
            err.contains("LNMPC") || err.contains("VRP-PI") || err.contains("AO-LOS"),
            "{err}"
        );
    }
}

fn rect_overlap(a: [f64; 4], b: [f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

fn arr4(v: &serde_json::Value) -> [f64; 4] {
    let a = v.as_array().expect("a 4-array");
    [0, 1, 2, 3].map(|i| a[i].as_f64().unwrap())
}

fn parse_hex(s: &str) -> [f64; 3] {
    let h = |i: usize| u8::from_str_radix(&s[1 + 2 * i..3 + 2 * i], 16).unwrap() as f64;
    [h(0), h(1), h(2)]
}

/// Figure quality from the plotted coordinates (figures.json) and the PNG pixels:
/// - every figure has a title and a legend box, and the legend overlaps no panel's plotting area, no
///   series' drawn extent and no drawn point (marker radius included);
/// - every drawn point lies inside its panel's plotting area (nothing is hidden under the axes);
/// - the PNG is anti-aliased: along every line series, and the reference path in particular, the
///   pixels include blends of the line colour with what is beneath it — the white background, or
///   another series where lines overlap (an aliased line has only pure colours).
fn figure_quality(tree: &BTreeMap<PathBuf, Vec<u8>>, figs: &[serde_json::Value]) {
    let scale = vrpg::figures::PNG_SCALE as f64;
    for f in figs {
        let name = f["name"].as_str().unwrap();
        assert!(
            f["title"].as_str().is_some_and(|t| t.starts_with("Fig. ")),
            "{name}: no title"
        );
        let legend = arr4(&f["legend"]);
        let png = &tree[&PathBuf::from(format!("figures/{name}.png"))];
        let img = resvg::tiny_skia::Pixmap::decode_png(png).expect("PNG decodes");
        let size = f["size"].as_array().unwrap();
        assert_eq!(
            (img.width() as f64, img.height() as f64),
            (
                size[0].as_f64().unwrap() * scale,
                size[1].as_f64().unwrap() * scale
            ),
            "{name}: PNG size"
        );
        let px = |x: f64, y: f64| -> Option<[f64; 3]> {
            let (i, j) = ((x * scale).round(), (y * scale).round());
            if i < 0.0 || j < 0.0 || i >= img.width() as f64 || j >= img.height() as f64 {
                return None;
            }
            let c = img.pixel(i as u32, j as u32)?;
            Some([c.red() as f64, c.green() as f64, c.blue() as f64])
        };
        let mut checked = 0;
        for p in f["panels"].as_array().unwrap() {
            let area = arr4(&p["plot_area"]);
            assert!(
                !rect_overlap(legend, area),
                "{name}: legend {legend:?} overlaps the plotting area {area:?}"
            );
            for s in p["series"].as_array().unwrap() {
                let label = s["label"].as_str().unwrap();
                let r = s["marker_radius"].as_f64().unwrap();
                let bb = arr4(&s["pixel_bbox"]);
                assert!(
                    !rect_overlap(legend, bb),
                    "{name}: legend over the data of '{label}'"
                );
                let pts: Vec<[f64; 2]> = s["pixels"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|q| [q[0].as_f64().unwrap(), q[1].as_f64().unwrap()])
                    .collect();
                assert!(!pts.is_empty(), "{name}/{label}: no pixels recorded");
                for q in &pts {
                    let dot = [q[0] - r, q[1] - r, q[0] + r + 1e-9, q[1] + r + 1e-9];
                    assert!(
                        !rect_overlap(legend, dot),
                        "{name}: legend covers a point of '{label}' at {q:?}"
                    );
                    assert!(
                        q[0] >= area[0] - 1.0
                            && q[0] <= area[2] + 1.0
                            && q[1] >= area[1] - 1.0
                            && q[1] <= area[3] + 1.0,
                        "{name}: point {q:?} of '{label}' outside the plotting area {area:?}"
                    );
                }
                // Where the line is: the recorded points of a plain line; the segment midpoints of a
                // line with markers (the markers are solid); the rims of a lone marker or of a scatter's markers.
                let on_line: Vec<[f64; 2]> = match s["style"].as_str().unwrap() {
                    // Markers alone: their rims.
                    "scatter" | "marker" if s["style"] == "scatter" || pts.len() == 1 => pts
                        .iter()
                        .flat_map(|q| {
                            (0..8).map(move |k| {
                                let a = k as f64 * std::f64::consts::FRAC_PI_4;
                                [q[0] + 0.8 * r * a.cos(), q[1] + 0.8 * r * a.sin()]
                            })
                        })
                        .collect(),
                    "marker" => pts
                        .windows(2)
                        .flat_map(|w| {
                            [0.3, 0.4, 0.5, 0.6, 0.7].map(|a| {
                                [
                                    w[0][0] + a * (w[1][0] - w[0][0]),
                                    w[0][1] + a * (w[1][1] - w[0][1]),
                                ]
                            })
                        })
                        .collect(),
                    _ => pts.clone(),
                };
                // Anti-aliasing: a pixel within 3 PNG px of the point that is a blend a·c + (1 − a)·b,
                // 0.15 ≤ a ≤ 0.85, of the series colour c with what lies beneath it (each channel within
                // 14 levels): the white background, or another series of the panel where the lines
                // overlap (the paper's and our LNMPC share most of their trajectory). An aliased line
                // still fails: its edge pixels are pure colours, no blend of any two.
                let c = parse_hex(s["colour"].as_str().unwrap());
                let mut beneath = vec![[255.0; 3]];
                beneath.extend(
                    p["series"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|o| parse_hex(o["colour"].as_str().unwrap()))
                        .filter(|o| (0..3).any(|i| (o[i] - c[i]).abs() > 40.0)),
                );
                let blend = |px: [f64; 3]| {
                    beneath.iter().any(|b| {
                        let a: Vec<f64> = (0..3)
                            .filter(|&i| (b[i] - c[i]).abs() > 40.0)
                            .map(|i| (b[i] - px[i]) / (b[i] - c[i]))
                            .collect();
                        if a.is_empty() {
                            return false;
                        }
                        let a = a.iter().sum::<f64>() / a.len() as f64;
                        (0.15..=0.85).contains(&a)
                            && (0..3).all(|i| (a * c[i] + (1.0 - a) * b[i] - px[i]).abs() <= 14.0)
                    })
                };
                let d = 1.0 / scale;
                let window = |q: &[f64; 2], f: &dyn Fn([f64; 3]) -> bool| {
                    (-3..=3).any(|i| {
                        (-3..=3)
                            .any(|j| px(q[0] + i as f64 * d, q[1] + j as f64 * d).is_some_and(f))
                    })
                };
                let pure = |p: [f64; 3]| (0..3).all(|i| (p[i] - c[i]).abs() <= 14.0);
                // Points where the line shows (not covered by a later one), and of those the ones with
                // a blended pixel beside them.
                let visible: Vec<&[f64; 2]> = on_line.iter().filter(|q| window(q, &pure)).collect();
                let hits = visible.iter().filter(|q| window(q, &blend)).count();
                if visible.len() < 5 {
                    continue;
                }
                checked += 1;
                let frac = hits as f64 / visible.len() as f64;
                assert!(
                    frac >= 0.25,
                    "{name}: '{label}' looks aliased: only {:.0} % of its visible points have a blended pixel beside them",
                    100.0 * frac
                );
            }
        }
        assert!(checked > 0, "{name}: no line was checked for anti-aliasing");
    }
}
