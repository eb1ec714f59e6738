//! `field=value` overrides of a settings struct from the command line (`--set`, `--disc`): the
//! defaults as a TOML table, each override parsed as a TOML value (or, failing that, a string),
//! unknown fields rejected with the list of valid ones.
use anyhow::{bail, Context, Result};
use serde::{de::DeserializeOwned, Serialize};

/// `defaults` with `sets` applied; `flag` names the option in messages, `what` the settings.
pub fn apply<T: Serialize + DeserializeOwned>(
    defaults: &T,
    sets: &[String],
    flag: &str,
    what: &str,
) -> Result<T> {
    let mut table = toml::Value::try_from(defaults)?;
    for s in sets {
        let (k, v) = s
            .split_once('=')
            .with_context(|| format!("{flag} {s}: expected field=value"))?;
        let parsed: toml::Value = toml::from_str(&format!("x = {v}"))
            .or_else(|_| toml::from_str(&format!("x = \"{v}\"")))
            .with_context(|| format!("{flag} {s}"))?;
        let t = table.as_table_mut().expect("a table");
        if !t.contains_key(k.trim()) {
            bail!(
                "{flag} {s}: unknown field '{}'; fields: {}",
                k.trim(),
                t.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        t.insert(k.trim().to_string(), parsed["x"].clone());
    }
    table
        .try_into()
        .with_context(|| format!("invalid {what} settings"))
}
