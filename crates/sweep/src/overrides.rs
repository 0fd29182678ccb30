//! Setting a value in a scenario's TOML document by a dotted path with 0-based indices.

/// One step of a path: a table key, optionally indexing an array (of tables) under it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Step {
    /// The key.
    pub key: String,
    /// The index into the array under the key, if any.
    pub index: Option<usize>,
}

/// Parses `surface[1].from_s` into steps.
///
/// # Errors
/// An empty path or step, a bad index, or stray characters.
pub fn parse_path(path: &str) -> Result<Vec<Step>, String> {
    if path.is_empty() {
        return Err("the path is empty".into());
    }
    path.split('.')
        .map(|part| {
            let (key, index) = match part.find('[') {
                None => (part, None),
                Some(open) => {
                    let rest = &part[open + 1..];
                    let Some(idx) = rest.strip_suffix(']') else {
                        return Err(format!("`{part}`: expected `key[index]`"));
                    };
                    let i: usize = idx.parse().map_err(|_| {
                        format!("`{part}`: the index `{idx}` is not a whole number ≥ 0")
                    })?;
                    (&part[..open], Some(i))
                }
            };
            let ok = !key.is_empty()
                && key
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !ok {
                return Err(format!("`{part}`: a key is letters, digits, `_` or `-`"));
            }
            Ok(Step {
                key: key.to_owned(),
                index,
            })
        })
        .collect()
}

/// Sets `value` at `path` in `doc`, creating the tables on the way that the base does not have
/// (the scenario's own validation then says whether the key exists).
///
/// # Errors
/// An index past the end of an array, or a path through a value that is not a table.
pub fn set(doc: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), String> {
    let steps = parse_path(path)?;
    let mut table = doc;
    for (n, step) in steps.iter().enumerate() {
        let last = n + 1 == steps.len();
        match step.index {
            None if last => {
                table.insert(step.key.clone(), value);
                return Ok(());
            }
            None => {
                let entry = table
                    .entry(step.key.clone())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                table = match entry {
                    toml::Value::Table(t) => t,
                    _ => return Err(format!("`{}` is not a table", step.key)),
                };
            }
            Some(i) => {
                let Some(entry) = table.get_mut(&step.key) else {
                    return Err(format!("the scenario has no `{}` to index", step.key));
                };
                let toml::Value::Array(items) = entry else {
                    return Err(format!("`{}` is not an array", step.key));
                };
                let len = items.len();
                let Some(item) = items.get_mut(i) else {
                    return Err(format!(
                        "index {i} is out of range: `{}` has {len} entries (0-based indices)",
                        step.key
                    ));
                };
                if last {
                    *item = value;
                    return Ok(());
                }
                table = match item {
                    toml::Value::Table(t) => t,
                    _ => return Err(format!("`{}[{i}]` is not a table", step.key)),
                };
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_and_set() {
        let mut doc: toml::Table =
            toml::from_str("a = 1\n[[surface]]\nfrom_s = 0.0\n[[surface]]\nfrom_s = 1.0\n")
                .unwrap();
        set(&mut doc, "surface[1].from_s", toml::Value::Float(2.0)).unwrap();
        set(&mut doc, "bench.normal_load_n", toml::Value::Float(3000.0)).unwrap();
        assert_eq!(doc["surface"][1]["from_s"].as_float(), Some(2.0));
        assert_eq!(doc["bench"]["normal_load_n"].as_float(), Some(3000.0));
        let e = set(&mut doc, "surface[2].from_s", toml::Value::Float(2.0)).unwrap_err();
        assert!(e.contains("index 2 is out of range"), "{e}");
        assert!(set(&mut doc, "a.b", toml::Value::Float(2.0)).is_err());
        assert!(parse_path("x[").is_err());
        assert!(parse_path("x[-1]").is_err());
        assert!(parse_path("a..b").is_err());
    }
}
