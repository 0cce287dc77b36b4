//! Campaigns: a base scenario, dotted-field overrides (`current.speed = 0.2`, `guidance.law = "ilos"`,
//! `seed = 3`) expanded over a grid into jobs, run in parallel, one row of indices per job.
//!
//! A field is addressed by its path in the scenario file (`[current] speed` is `current.speed`,
//! `[guidance.lnmpc] horizon_steps` is `guidance.lnmpc.horizon_steps`). Each overridden scenario goes
//! through the same parsing and validation as a scenario file, so a bad value is rejected with the
//! same field-level message, prefixed by the override that caused it.

use crate::error::Result;
use crate::runner::{par_map, simulate};
use vrp_guidance::metrics::{MetricsSettings, RunMetrics};
use vrp_guidance::scenario::Scenario;

/// One dotted-field override.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted path, e.g. `current.speed`.
    pub field: String,
    /// The value, as it would be written in the scenario file.
    pub value: toml::Value,
}

/// One job of a campaign: the overrides that define it and the resolved, validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignJob {
    /// The overrides, in grid-axis order.
    pub overrides: Vec<Override>,
    /// `base` with the overrides applied.
    pub scenario: Scenario,
}

/// `value` as TOML text (strings quoted), for messages.
fn shown(value: &toml::Value) -> String {
    value.to_string()
}

/// `scenario` with the field at dotted path `field` set to `value`, parsed and validated as a scenario
/// file would be. Errors name the field and value: `current.speed = -1: current.speed = -1 is out of
/// range …`.
pub fn set_field(scenario: &Scenario, field: &str, value: &toml::Value) -> Result<Scenario> {
    let mut doc = toml::Value::try_from(scenario).map_err(|e| crate::invalid!("{e}"))?;
    let parts: Vec<&str> = field.split('.').collect();
    if field.is_empty() || parts.iter().any(|p| p.is_empty()) {
        crate::bail!("override field {field:?} is not a dotted field path (e.g. current.speed)");
    }
    let (last, sections) = parts.split_last().expect("split gives at least one part");
    let mut table = doc
        .as_table_mut()
        .expect("a scenario serialises to a table");
    for (i, key) in sections.iter().enumerate() {
        let here = parts[..=i].join(".");
        if !table.contains_key(*key) {
            crate::bail!(
                "{field}: the scenario has no section '{here}' (sections: {})",
                table
                    .iter()
                    .filter(|(_, v)| v.is_table())
                    .map(|(k, _)| k.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        table = match table.get_mut(*key) {
            Some(toml::Value::Table(t)) => t,
            _ => crate::bail!("{field}: '{here}' is a value, not a section of the scenario"),
        };
    }
    table.insert(last.to_string(), value.clone());
    crate::config::scenario_from_value(
        doc,
        &format!("{field} = {}", shown(value)),
        std::path::Path::new("."),
    )
}

/// `base` with every override applied in order.
pub fn apply(base: &Scenario, overrides: &[Override]) -> Result<Scenario> {
    let mut s = base.clone();
    for o in overrides {
        s = set_field(&s, &o.field, &o.value)?;
    }
    Ok(s)
}

/// The Cartesian product of `axes` (field, values) over `base`, the last axis varying fastest (the order
/// of Python's `itertools.product`). Every job is resolved and validated here, so a bad value fails the
/// whole grid before anything runs. No axes gives one job, the base scenario.
pub fn grid(base: &Scenario, axes: &[(String, Vec<toml::Value>)]) -> Result<Vec<CampaignJob>> {
    for (field, values) in axes {
        if values.is_empty() {
            crate::bail!("grid axis {field}: the list of values is empty");
        }
    }
    let mut combos: Vec<Vec<Override>> = vec![Vec::new()];
    for (field, values) in axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(Override {
                        field: field.clone(),
                        value: v.clone(),
                    });
                    c
                })
            })
            .collect();
    }
    combos
        .into_iter()
        .map(|overrides| {
            Ok(CampaignJob {
                scenario: apply(base, &overrides)?,
                overrides,
            })
        })
        .collect()
}

/// Run one job: simulate its scenario and compute the indices.
pub fn run_job(job: &CampaignJob, metrics: &MetricsSettings) -> Result<RunMetrics> {
    let id = job
        .overrides
        .iter()
        .map(|o| format!("{} = {}", o.field, shown(&o.value)))
        .collect::<Vec<_>>()
        .join(", ");
    let id = if id.is_empty() {
        job.scenario.name.clone()
    } else {
        id
    };
    Ok(simulate(&job.scenario, metrics, &id)?.metrics)
}

/// Run every job on `threads` threads (the slow ones first); indices in job order, independent of the
/// thread count.
pub fn run(
    jobs: &[CampaignJob],
    threads: usize,
    metrics: &MetricsSettings,
) -> Result<Vec<RunMetrics>> {
    par_map(
        jobs,
        threads,
        |j| crate::runner::cost(&j.scenario),
        |_, j| run_job(j, metrics),
    )
}

/// One row of a campaign's table: the override columns (field → value) then the deterministic indices
/// of [`crate::table::deterministic_metrics`], sorted by name.
pub fn row(job: &CampaignJob, metrics: &RunMetrics) -> Vec<(String, serde_json::Value)> {
    let mut out: Vec<(String, serde_json::Value)> = job
        .overrides
        .iter()
        .map(|o| {
            (
                o.field.clone(),
                serde_json::to_value(&o.value).unwrap_or(serde_json::Value::Null),
            )
        })
        .collect();
    if let serde_json::Value::Object(m) = crate::table::deterministic_metrics(metrics) {
        out.extend(m);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Scenario {
        Scenario::preset("paper-constant-current").unwrap()
    }

    #[test]
    fn grid_order_is_itertools_product() {
        let axes = vec![
            (
                "current.speed".to_string(),
                vec![toml::Value::Float(0.1), toml::Value::Float(0.2)],
            ),
            (
                "seed".to_string(),
                vec![
                    toml::Value::Integer(1),
                    toml::Value::Integer(2),
                    toml::Value::Integer(3),
                ],
            ),
        ];
        let jobs = grid(&base(), &axes).unwrap();
        assert_eq!(jobs.len(), 6);
        let got: Vec<(String, String)> = jobs
            .iter()
            .map(|j| {
                (
                    j.overrides[0].value.to_string(),
                    j.overrides[1].value.to_string(),
                )
            })
            .collect();
        assert_eq!(got[0], ("0.1".into(), "1".into()));
        assert_eq!(got[2], ("0.1".into(), "3".into()));
        assert_eq!(got[3], ("0.2".into(), "1".into()));
        assert_eq!(jobs[4].scenario.seed, 2);
        assert_eq!(jobs[4].scenario.current, base().current.with_speed(0.2));
    }

    #[test]
    fn bad_overrides_name_the_field() {
        let b = base();
        let e = set_field(&b, "current.speed", &toml::Value::Float(-1.0))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("current.speed = -1"), "{e}");
        let e = set_field(&b, "current.spede", &toml::Value::Float(0.1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("spede"), "{e}");
        let e = set_field(&b, "nosuch.x", &toml::Value::Float(0.1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no section 'nosuch'"), "{e}");
        let e = set_field(&b, "guidance.law", &toml::Value::String("nope".into()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("guidance.law") && e.contains("nope"), "{e}");
        assert!(grid(&b, &[("seed".into(), vec![])]).is_err());
    }
}
