//! `report.md` and `report.html`: run configuration, the paper's findings with computed verdicts,
//! metrics tables and the figures.
//!
//! The verdicts themselves are computed in `vrp_study::verdict` (rules stated there).

use crate::figures::FigureRecord;
use anyhow::Result;
use base64::Engine;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;
use vrp_guidance::metrics::RunMetrics;
use vrp_study::ablation::Ablation;
use vrp_study::noise::NoiseComparison;
use vrp_study::runner::RunResult;
use vrp_study::study::{CurrentKind, Group, Role, Study};
use vrp_study::verdict::{controller_with, metrics_of, scenario_metrics, sweep, verdicts};

/// Wall-clock facts about the run, for the report.
#[derive(Debug, Clone, Copy)]
pub struct RunInfo {
    /// Worker threads.
    pub jobs: usize,
    /// Wall time of the simulations.
    pub sim_wall: Duration,
    /// Wall time including metrics and figures.
    pub total_wall: Duration,
}

/// A report element, rendered to both Markdown and HTML.
enum Block {
    H(u8, String),
    P(String),
    List(Vec<String>),
    Table(Vec<String>, Vec<Vec<String>>),
    Figure(String, String),
    /// Links: (text, href).
    Links(Vec<(String, String)>),
}

fn f3(v: f64) -> String {
    format!("{v:.3}")
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, s)
}

/// One table per current type: a row per sweep speed, a column per controller of `compared`, each
/// cell `cell` of that run's metrics ("–" where the run is missing).
fn sweep_tables(
    study: &Study,
    results: &[RunResult],
    compared: &[usize],
    cell: impl Fn(&RunMetrics) -> String,
) -> Vec<Block> {
    CurrentKind::ALL
        .into_iter()
        .map(|kind| {
            let mut head = vec![format!("V_c (m/s), {}", kind.words())];
            head.extend(compared.iter().map(|&c| study.controllers[c].label.clone()));
            let cols: Vec<Vec<(f64, &RunMetrics)>> = compared
                .iter()
                .map(|&c| sweep(study, results, kind, c))
                .collect();
            let rows = study
                .settings
                .sweep_speeds
                .iter()
                .map(|&v| {
                    let mut r = vec![format!("{v:.2}")];
                    for col in &cols {
                        r.push(
                            col.iter()
                                .find(|x| (x.0 - v).abs() < 1e-9)
                                .map(|x| cell(x.1))
                                .unwrap_or_else(|| "–".into()),
                        );
                    }
                    r
                })
                .collect();
            Block::Table(head, rows)
        })
        .collect()
}

fn build(
    study: &Study,
    results: &[RunResult],
    figs: &[FigureRecord],
    _info: &RunInfo,
) -> Vec<Block> {
    use Block::*;
    let st = &study.settings;
    let mut b = Vec::new();
    b.push(H(
        1,
        "vrp-guidance: the paper's simulation study (Sect. 6), reproduced".into(),
    ));
    let dev = study.controllers.iter().all(|c| c.law == "lyapunov");
    if dev {
        b.push(P("**Test controller set** (`--controller-set dev`). This study ran the auxiliary Lyapunov law (Eq. 43) with the PI inner loop in place of the paper's controllers (LNMPC, VRP-PI, AO-LOS); the verdicts below compare those two and say nothing about the paper.".into()));
    }
    if st.quick {
        b.push(P(format!("**Quick mode** (`--quick`): {} s runs, {} sweep points, {} Monte Carlo draws. The paper's study is `vrpg reproduce` without `--quick`.", st.duration, st.sweep_speeds.len(), st.mc_count)));
    }

    b.push(H(2, "Findings of the paper (§6.1–6.2)".into()));
    let v = verdicts(study, results);
    b.push(Table(
        vec![
            "finding".into(),
            "verdict".into(),
            "deciding numbers".into(),
            "rule".into(),
        ],
        v.iter()
            .map(|x| {
                vec![
                    x.finding.clone(),
                    format!("**{}**", x.word()),
                    x.evidence.clone(),
                    x.rule.clone(),
                ]
            })
            .collect(),
    ));

    b.push(H(2, "Run configuration".into()));
    let sim_s = study.simulated_seconds();
    b.push(List(vec![
        format!("software: vrpg {} (vrp-guidance {})", env!("CARGO_PKG_VERSION"), env!("CARGO_PKG_VERSION")),
        format!("seed: {} (Monte Carlo draws and every scenario's seed)", st.seed),
        format!("duration: {} s per run; guidance period 0.1 s, plant step 0.01 s (scenario defaults)", st.duration),
        "scenarios: `paper-constant-current` (0.3 m/s toward 30°) and `paper-varying-current` (0.3 m/s, direction 105°·sin(0.1 t) − 75°, Eq. 78); circle R = 30 m, U_d = 0.5 m/s, E_x = 0.8 m, start (20, 0) m, ψ0 = 0".into(),
        format!("robustness sweep: V_c ∈ {{{}}} m/s, both current types", st.sweep_speeds.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(", ")),
        format!(
            "Monte Carlo: {} draws per current type, plant inertia and damping scaled by 1+δ with δ uniform in ±{:.0} % / ±{:.0} % (same draws for every controller; the controllers keep the nominal model)",
            st.mc_count, st.mc_mass_spread * 100.0, st.mc_damping_spread * 100.0
        ),
        format!(
            "indices: errors normalised by x_e,max = {} m, y_e,max = {} m; trapezoidal integration; steady state = last {} s",
            st.metrics.xe_max, st.metrics.ye_max, st.metrics.steady_window
        ),
        // Wall times and thread counts vary between runs: they are in timing.csv, so the report is
        // the same for the same seed (docs/outputs.md).
        format!(
            "{} runs, {:.0} s simulated; wall times and guidance solve times are in `timing.csv`",
            study.jobs.len(),
            sim_s,
        ),
    ]));
    b.push(Table(
        vec![
            "controller".into(),
            "role".into(),
            "guidance.law".into(),
            "observer.kind".into(),
            "inner_loop.kind".into(),
            "overrides".into(),
            "colour".into(),
        ],
        study
            .controllers
            .iter()
            .map(|c| {
                vec![
                    c.label.clone(),
                    c.role.describe().into(),
                    c.law.clone(),
                    c.observer.clone(),
                    c.inner_loop.clone(),
                    c.overrides.trim().replace('\n', "; "),
                    format!("#{:02x}{:02x}{:02x}", c.colour[0], c.colour[1], c.colour[2]),
                ]
            })
            .collect(),
    ));

    for kind in CurrentKind::ALL {
        b.push(H(
            2,
            format!(
                "Scenario {}: {}",
                if kind == CurrentKind::Constant {
                    "(i)"
                } else {
                    "(ii)"
                },
                kind.words()
            ),
        ));
        let head = [
            "controller",
            "IAE x_e",
            "IAE y_e",
            "ISE x_e",
            "ISE y_e",
            "ITAE x_e",
            "ITAE y_e",
            "RMS y_e (m)",
            "max |y_e| (m)",
            "RMS ψ_e (°)",
            "ss mean y_e (m)",
            "ss RMS ψ_e (°)",
            "ss RMS γ_d−ψ (°)",
            "∫τ_X² (N²s)",
            "∫τ_N² (N²m²s)",
            "sat X / N (%)",
            "fallbacks",
        ];
        let rows = (0..study.controllers.len())
            .filter_map(|ci| scenario_metrics(study, results, kind, ci).map(|m| (ci, m)))
            .map(|(ci, m)| {
                vec![
                    study.controllers[ci].label.clone(),
                    f3(m.iae_x),
                    f3(m.iae_y),
                    f3(m.ise_x),
                    f3(m.ise_y),
                    format!("{:.1}", m.itae_x),
                    format!("{:.1}", m.itae_y),
                    f3(m.rms_y_e),
                    f3(m.max_abs_y_e),
                    format!("{:.2}", m.rms_psi_e.to_degrees()),
                    format!("{:+.3}", m.ss_mean_y_e),
                    format!("{:.2}", m.ss_rms_psi_e.to_degrees()),
                    format!("{:.2}", m.ss_rms_heading_offset.to_degrees()),
                    format!("{:.4e}", m.effort_surge),
                    format!("{:.4e}", m.effort_yaw),
                    format!(
                        "{:.1} / {:.1}",
                        100.0 * m.sat_fraction_surge,
                        100.0 * m.sat_fraction_yaw
                    ),
                    m.fallbacks.to_string(),
                ]
            })
            .collect();
        b.push(Table(head.iter().map(|s| s.to_string()).collect(), rows));
        b.push(P("IAE/ISE in s, ITAE in s² (errors normalised by 5 m); ss = steady state (last window); γ_d − ψ is the heading offset from the path tangent.".into()));
    }

    // Command smoothness (chatter index, `metrics` module docs) of every controller and scenario.
    let ms = &st.metrics;
    b.push(H(2, "Command smoothness (chatter index)".into()));
    b.push(P(format!(
        "Step-to-step changes of the guidance command (u_ref, r_ref) and of the applied force and torque (τ_X, τ_N), one step = one guidance period (0.1 s), over t ≥ {} s (after the start-up transient). A jump is a change above {} m/s (u_ref), {} rad/s (r_ref), {} N (τ_X), {} N·m (τ_N): 10 % of each signal's range (the input box, Blucy's actuator limits). At full thrust Blucy's surge speed changes by only ≈ 0.04 m/s per step. ×VRP-PI: RMS Δτ_X over VRP-PI's in the same scenario. τ_X sat: the fraction of the time with the surge force at its limit, over the whole run and after the transient (the whole run includes the approach from the initial offset, where every law saturates).",
        ms.transient, ms.jump_u_ref, ms.jump_r_ref, ms.jump_tau_x, ms.jump_tau_n
    )));
    let pi = controller_with(study, Role::Pi);
    let head = [
        "scenario",
        "controller",
        "RMS Δu_ref (m/s)",
        "max |Δu_ref| (m/s)",
        "jumps u_ref (%)",
        "RMS Δr_ref (rad/s)",
        "RMS Δτ_X (N)",
        "×VRP-PI",
        "max |Δτ_X| (N)",
        "jumps τ_X (%)",
        "RMS Δτ_N (N·m)",
        "τ_X sat (%)",
        "τ_X sat after transient (%)",
    ];
    let mut rows = Vec::new();
    for kind in CurrentKind::ALL {
        let pi_m = pi.and_then(|p| scenario_metrics(study, results, kind, p));
        for ci in 0..study.controllers.len() {
            let Some(m) = scenario_metrics(study, results, kind, ci) else {
                continue;
            };
            rows.push(vec![
                kind.key().to_string(),
                study.controllers[ci].label.clone(),
                format!("{:.4}", m.chatter_rms_du_ref),
                format!("{:.3}", m.chatter_max_du_ref),
                format!("{:.2}", 100.0 * m.chatter_jumps_u_ref),
                format!("{:.4}", m.chatter_rms_dr_ref),
                format!("{:.3}", m.chatter_rms_dtau_x),
                pi_m.map_or("–".into(), |p| {
                    format!("{:.2}", m.chatter_rms_dtau_x / p.chatter_rms_dtau_x)
                }),
                format!("{:.2}", m.chatter_max_dtau_x),
                format!("{:.2}", 100.0 * m.chatter_jumps_tau_x),
                format!("{:.3}", m.chatter_rms_dtau_n),
                format!("{:.2}", 100.0 * m.sat_fraction_surge),
                format!("{:.2}", 100.0 * m.sat_fraction_surge_after_transient),
            ]);
        }
    }
    b.push(Table(head.iter().map(|s| s.to_string()).collect(), rows));

    b.push(H(2, "Robustness sweep (IAE of x_e + y_e, s)".into()));
    let compared: Vec<usize> = (0..study.controllers.len())
        .filter(|&i| study.controllers[i].role.in_sweeps())
        .collect();
    b.extend(sweep_tables(study, results, &compared, |m| {
        format!("{:.3} ({:.3} + {:.3})", m.iae(), m.iae_x, m.iae_y)
    }));
    b.push(H(
        2,
        "Robustness sweep: command smoothness (RMS Δτ_X in N; max |Δu_ref| in m/s; τ_X saturated after the transient in %)".into(),
    ));
    b.extend(sweep_tables(study, results, &compared, |m| {
        format!(
            "{:.3} ({:.3}; {:.1} %)",
            m.chatter_rms_dtau_x,
            m.chatter_max_du_ref,
            100.0 * m.sat_fraction_surge_after_transient
        )
    }));

    if st.mc_count > 0 {
        b.push(H(2, "Model-uncertainty Monte Carlo".into()));
        b.push(P(format!(
            "Mean ± sample standard deviation (min – max) over {} draws; plant inertia and damping perturbed by up to ±{:.0} % / ±{:.0} %, V_c = 0.3 m/s.",
            st.mc_count, st.mc_mass_spread * 100.0, st.mc_damping_spread * 100.0
        )));
        type F = fn(&RunMetrics) -> f64;
        let idx: [(&str, F); 6] = [
            ("IAE x_e", |m| m.iae_x),
            ("IAE y_e", |m| m.iae_y),
            ("ISE x_e + y_e", |m| m.ise_x + m.ise_y),
            ("ITAE x_e + y_e", |m| m.itae_x + m.itae_y),
            ("RMS y_e (m)", |m| m.rms_y_e),
            ("ss max |y_e| (m)", |m| m.ss_max_abs_y_e),
        ];
        let mut head = vec!["current".to_string(), "controller".to_string()];
        head.extend(idx.iter().map(|x| x.0.to_string()));
        let mut rows = Vec::new();
        for kind in CurrentKind::ALL {
            for &ci in compared
                .iter()
                .filter(|&&ci| study.controllers[ci].role.in_monte_carlo())
            {
                let ms: Vec<&RunMetrics> = metrics_of(study, results, Group::MonteCarlo, kind, ci)
                    .iter()
                    .map(|x| &x.0.metrics)
                    .collect();
                let mut r = vec![kind.key().to_string(), study.controllers[ci].label.clone()];
                for (_, f) in idx {
                    let vals: Vec<f64> = ms.iter().map(|m| f(m)).collect();
                    let (m, s) = mean_std(&vals);
                    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    r.push(format!("{m:.3} ± {s:.3} ({lo:.3} – {hi:.3})"));
                }
                rows.push(r);
            }
        }
        b.push(Table(head, rows));
    }

    let replays: Vec<(String, String)> = CurrentKind::ALL
        .iter()
        .filter(|&&k| {
            study
                .jobs
                .iter()
                .any(|j| j.group == Group::Scenario && j.current == k)
        })
        .map(|k| {
            (
                format!(
                    "animated replay, {} (the scenario runs of every controller overlaid)",
                    k.words()
                ),
                format!("replay_{}.html", k.key()),
            )
        })
        .collect();
    if !replays.is_empty() {
        b.push(H(2, "Replays".into()));
        b.push(P("Each replay is one self-contained HTML file (open it in a browser; nothing is fetched): the top-down view with hull, pivot point, VRP, P_d(ζ), current, β and β̂ and the LNMPC's predicted trajectory, linked time series, play / pause / speed / time slider. `vrpg view` writes the same page for any run folder.".into()));
        b.push(Links(replays));
    }
    b.push(H(2, "Figures".into()));
    for f in figs {
        b.push(Figure(f.name.clone(), f.caption.clone()));
    }
    b.push(H(2, "Files".into()));
    b.push(List(vec![
        "`metrics.csv`, `metrics.json`: every run's indices (deterministic for a given seed)".into(),
        "`timing.csv`: wall time per run, guidance solve-time percentiles, and the whole study's wall time (rows `study:…`): wall clock, the only file that varies between runs of the same seed".into(),
        "`study.json`: settings, controllers, every job's parameters".into(),
        "`figures/`: PNG and SVG of every figure; `figures.json`: each figure's series and point counts".into(),
        format!(
            "`runs/<group>/<id>.csv`: time series of every run (scenario runs every guidance step, sweep and Monte Carlo runs every {}th)",
            st.sweep_csv_every
        ),
    ]));
    b
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn to_md(blocks: &[Block]) -> String {
    let mut o = String::new();
    for b in blocks {
        match b {
            Block::H(n, t) => {
                let _ = writeln!(o, "{} {t}\n", "#".repeat(*n as usize));
            }
            Block::P(t) => {
                let _ = writeln!(o, "{t}\n");
            }
            Block::List(items) => {
                for i in items {
                    let _ = writeln!(o, "- {i}");
                }
                o.push('\n');
            }
            Block::Table(head, rows) => {
                let _ = writeln!(
                    o,
                    "| {} |",
                    head.iter()
                        .map(|h| md_cell(h))
                        .collect::<Vec<_>>()
                        .join(" | ")
                );
                let _ = writeln!(o, "|{}|", vec!["---"; head.len()].join("|"));
                for r in rows {
                    let _ = writeln!(
                        o,
                        "| {} |",
                        r.iter().map(|c| md_cell(c)).collect::<Vec<_>>().join(" | ")
                    );
                }
                o.push('\n');
            }
            Block::Links(items) => {
                for (text, href) in items {
                    let _ = writeln!(o, "- [{text}]({href})");
                }
                o.push('\n');
            }
            Block::Figure(name, cap) => {
                let _ = writeln!(
                    o,
                    "![{cap}](figures/{name}.png)\n\n*{cap}* ([SVG](figures/{name}.svg))\n"
                );
            }
        }
    }
    o
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Inline Markdown used in the report: `**bold**` and `` `code` `` only.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let e = esc(s);
    let mut bold = false;
    let mut code = false;
    let mut rest = e.as_str();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("**") {
            out.push_str(if bold { "</strong>" } else { "<strong>" });
            bold = !bold;
            rest = r;
        } else if let Some(r) = rest.strip_prefix('`') {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
            rest = r;
        } else {
            let c = rest.chars().next().unwrap_or(' ');
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

fn to_html(blocks: &[Block], fig_dir: &Path) -> Result<String> {
    let mut o = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>vrp-guidance study report</title>\n<style>\
body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:3px 6px;text-align:left}\
th{background:#eee}figure{margin:1.5em 0}img{max-width:100%;border:1px solid #ddd}figcaption{font-style:italic}\
code{background:#f4f4f4;padding:0 3px}</style></head><body>\n",
    );
    for b in blocks {
        match b {
            Block::H(n, t) => {
                let _ = writeln!(o, "<h{n}>{}</h{n}>", inline(t));
            }
            Block::P(t) => {
                let _ = writeln!(o, "<p>{}</p>", inline(t));
            }
            Block::List(items) => {
                o.push_str("<ul>\n");
                for i in items {
                    let _ = writeln!(o, "<li>{}</li>", inline(i));
                }
                o.push_str("</ul>\n");
            }
            Block::Table(head, rows) => {
                o.push_str("<table><tr>");
                for h in head {
                    let _ = write!(o, "<th>{}</th>", inline(h));
                }
                o.push_str("</tr>\n");
                for r in rows {
                    o.push_str("<tr>");
                    for c in r {
                        let _ = write!(o, "<td>{}</td>", inline(c));
                    }
                    o.push_str("</tr>\n");
                }
                o.push_str("</table>\n");
            }
            Block::Links(items) => {
                o.push_str("<ul>\n");
                for (text, href) in items {
                    let _ = writeln!(o, "<li><a href=\"{}\">{}</a></li>", esc(href), esc(text));
                }
                o.push_str("</ul>\n");
            }
            Block::Figure(name, cap) => {
                let png = std::fs::read(fig_dir.join(format!("{name}.png")))?;
                let b64 = base64::engine::general_purpose::STANDARD.encode(png);
                let _ = writeln!(
                    o,
                    "<figure><img alt=\"{}\" src=\"data:image/png;base64,{b64}\"><figcaption>{} (<a href=\"figures/{name}.svg\">SVG</a>)</figcaption></figure>",
                    esc(cap),
                    esc(cap)
                );
            }
        }
    }
    o.push_str("</body></html>\n");
    Ok(o)
}

/// The section of the noisy-sensor comparison (`--with-noise`).
fn noise_blocks(n: &NoiseComparison) -> Vec<Block> {
    use Block::*;
    let o = |v: Option<f64>| {
        v.map(|x| format!("{:.2}", x.to_degrees()))
            .unwrap_or_else(|| "—".into())
    };
    let rows = n
        .rows
        .iter()
        .map(|r| {
            vec![
                r.label.clone(),
                r.sensors.clone(),
                format!("{:.2}", r.iae_x),
                format!("{:.2}", r.iae_y),
                format!("{:.2e}", r.rms_d_r_ref),
                format!("{:.3}", r.rms_d_tau_n),
                format!("{:.4}", r.rms_d_u_ref),
                o(r.rms_beta_error),
                format!("{:.1}", 100.0 * r.held_fraction),
            ]
        })
        .collect();
    vec![
        H(2, "Noisy sensors: does the AEKF's filtering matter?".into()),
        P(format!(
            "The paper (Sect. 4) motivates the AEKF by its filtering, which \"avoids high-frequency oscillations that may \
             arise from directly feeding back β = atan(v/u)\". Scenario (ii) with the documented realistic sensors \
             (preset `paper-varying-current-noisy`: 1 Hz position σ = 0.7 m, 10 Hz heading, DVL and rate gyro; \
             `docs/sensors.md`); the same with only the DVL and rate gyro noisy (`velocity-noise`: position and heading \
             perfect at 10 Hz, which isolates the signal the claim is about); the realistic sensors again with the \
             pose handed on by the navigation filters (`noisy-kalman`: `[sensors] navigation = \"kalman\"`, dead \
             reckoning on the DVL between fixes and a gyro-aided heading, `docs/sensors.md`); and with ideal sensors. Sensor seed {}, {} s. `LNMPC + measured β` \
             feeds back β̂ = atan2(v, u) of the measured ground velocity with no filter (`--observer measured`); both it \
             and `LNMPC + AEKF` hold β̂ as an angle (`sideslip_prediction = \"angle\"`, the paper's model), while \
             `LNMPC (drift, default)` uses the measured ground sway and no β̂ (docs/solver.md, \"Sideslip as a drift\"). \
             IAE of the true errors (Sect. 6.2); chatter: RMS of the step-to-step change after t = {} s; \
             β error: RMS of ssa(β̂ − β) after the same instant (AO-LOS: its own estimate).",
            n.seed,
            n.duration,
            vrp_study::noise::CHATTER_FROM
        )),
        Table(
            vec![
                "controller".into(),
                "sensors".into(),
                "IAE x_e (m·s)".into(),
                "IAE y_e (m·s)".into(),
                "RMS Δr_ref (rad/s)".into(),
                "RMS Δτ_N (N·m)".into(),
                "RMS Δu_ref (m/s)".into(),
                "RMS β̂ − β (deg)".into(),
                "held (%)".into(),
            ],
            rows,
        ),
        P(format!("The paper's claim about the observer's filtering, by condition: {}", n.verdict)),
    ]
}

/// The ablation's blocks: what was varied, then per finding a table (rows = choices, columns = verdict
/// and the deciding numbers of the rule) and the computed "holds when …, fails when …" paragraph.
fn ablation_blocks(ab: &Ablation) -> Vec<Block> {
    use vrp_study::verdict::DECIDING_NUMBERS;
    let mut b = vec![
        Block::H(1, "Ablation: what the paper's findings depend on".into()),
        Block::P(format!(
            "Each finding's verdict re-evaluated by the main report's rules (unchanged) over the choices the paper \
             does not publish, one factor at a time around the defaults, plus two pairs (grid and reasons: \
             `docs/ablation.md`). Runs: the paper's three controllers, {:.0} s each, only the runs the rules read \
             (sweep points V_c = 0, 0.05, 0.1, 0.5 m/s); {} distinct simulations, {:.0} s simulated. \
             Every number is in `ablation.csv`.",
            ab.settings.duration, ab.simulations, ab.simulated_seconds
        )),
    ];
    let findings: Vec<String> = ab
        .rows
        .first()
        .map(|r| r.verdicts.iter().map(|v| v.finding.clone()).collect())
        .unwrap_or_default();
    for (i, finding) in findings.iter().enumerate() {
        b.push(Block::H(2, format!("Finding {}: {finding}", i + 1)));
        let names: Vec<(&str, &str)> = DECIDING_NUMBERS
            .iter()
            .filter(|(f, _, _)| *f == i + 1)
            .map(|(_, n, m)| (*n, *m))
            .collect();
        let mut head = vec!["factor".to_string(), "setting".into(), "verdict".into()];
        head.extend(names.iter().map(|(n, _)| format!("`{n}`")));
        let rows = ab
            .rows
            .iter()
            .map(|r| {
                let v = &r.verdicts[i];
                let mut row = vec![
                    r.choice.factor.clone(),
                    r.choice.label.clone(),
                    v.word().into(),
                ];
                row.extend(names.iter().map(|(n, _)| {
                    v.numbers
                        .iter()
                        .find(|(k, _)| k == n)
                        .map(|(_, x)| f3(*x))
                        .unwrap_or_else(|| "–".into())
                }));
                row
            })
            .collect();
        b.push(Block::Table(head, rows));
        b.push(Block::List(
            names.iter().map(|(n, m)| format!("`{n}`: {m}")).collect(),
        ));
        b.push(Block::P(vrp_study::ablation::summary(ab, i)));
    }
    b
}

/// Write `ablation.md`, `ablation.html` and `ablation.csv` into `dir`.
pub fn write_ablation(ab: &Ablation, dir: &Path) -> Result<()> {
    let blocks = ablation_blocks(ab);
    use crate::outdir::write_new_file;
    write_new_file(&dir.join("ablation.md"), to_md(&blocks).as_bytes())?;
    write_new_file(
        &dir.join("ablation.html"),
        to_html(&blocks, &dir.join("figures"))?.as_bytes(),
    )?;
    write_new_file(
        &dir.join("ablation.csv"),
        vrp_study::ablation::csv(ab).as_bytes(),
    )
}

/// The report's short ablation section: the computed paragraph per finding and where the tables are.
fn ablation_summary(ab: &Ablation) -> Vec<Block> {
    let mut b = vec![
        Block::H(2, "Ablation".into()),
        Block::P(format!(
            "Which of the paper's unpublished choices each verdict depends on ({} grid rows; tables in \
             `ablation.md` / `ablation.html`, numbers in `ablation.csv`, grid in `docs/ablation.md`):",
            ab.rows.len()
        )),
    ];
    let findings: Vec<String> = ab
        .rows
        .first()
        .map(|r| r.verdicts.iter().map(|v| v.finding.clone()).collect())
        .unwrap_or_default();
    b.push(Block::List(
        findings
            .iter()
            .enumerate()
            .map(|(i, f)| {
                format!(
                    "**{}. {f}** — {}",
                    i + 1,
                    vrp_study::ablation::summary(ab, i)
                )
            })
            .collect(),
    ));
    b
}

/// Write `report.md` and `report.html` into `dir` (which holds `figures/`); with `noise`, the
/// noisy-sensor section is added before the list of files, with `ablation` its summary before the
/// figures.
pub fn write(
    study: &Study,
    results: &[RunResult],
    figs: &[FigureRecord],
    info: &RunInfo,
    noise: Option<&NoiseComparison>,
    ablation: Option<&Ablation>,
    dir: &Path,
) -> Result<()> {
    let mut blocks = build(study, results, figs, info);
    if let Some(ab) = ablation {
        // Before the "Figures" heading, after the tables.
        let at = blocks
            .iter()
            .position(|b| matches!(b, Block::H(2, t) if t == "Figures"))
            .unwrap_or(blocks.len());
        blocks.splice(at..at, ablation_summary(ab));
    }
    if let Some(n) = noise {
        let at = blocks
            .iter()
            .rposition(|b| matches!(b, Block::H(2, t) if t == "Files"))
            .unwrap_or(blocks.len());
        let extra = noise_blocks(n);
        blocks.splice(at..at, extra);
    }
    crate::outdir::write_new_file(&dir.join("report.md"), to_md(&blocks).as_bytes())?;
    crate::outdir::write_new_file(
        &dir.join("report.html"),
        to_html(&blocks, &dir.join("figures"))?.as_bytes(),
    )?;
    Ok(())
}
