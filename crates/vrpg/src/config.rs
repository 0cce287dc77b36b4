//! Scenario loading: a preset name or a TOML file, with one-line errors that name the problem.

use anyhow::{bail, Context, Result};
use std::path::Path;
use vrp_guidance::scenario::Scenario;

/// Parse a scenario from TOML text and validate it. `origin` names the source in errors.
pub fn parse_scenario(text: &str, origin: &str) -> Result<Scenario> {
    let scn: Scenario = toml::from_str(text).map_err(|e| {
        // toml's messages are multi-line with a source excerpt; keep the first line and the location.
        let msg = e.message().trim().to_string();
        match e.span() {
            Some(span) => {
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                anyhow::anyhow!("{origin}: line {line}: {msg}")
            }
            None => anyhow::anyhow!("{origin}: {msg}"),
        }
    })?;
    scn.validate()
        .map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
    Ok(scn)
}

/// A preset by name, or a TOML file by path.
pub fn load_scenario(spec: &str) -> Result<Scenario> {
    if let Ok(s) = Scenario::preset(spec) {
        return Ok(s);
    }
    let path = Path::new(spec);
    if !path.exists() {
        let names: Vec<&str> = vrp_guidance::scenario::PRESETS
            .iter()
            .map(|(n, _)| *n)
            .collect();
        bail!(
            "'{spec}' is neither a preset ({}) nor an existing file",
            names.join(", ")
        );
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {spec}"))?;
    parse_scenario(&text, spec)
}
