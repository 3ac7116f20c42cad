//! `--set PATH=VALUE`: a scene edited on the command line, through its JSON tree.

use super::Scene;

impl Scene {
    /// The scene with `overrides` applied, each `PATH=VALUE` (the `--set` of the command line),
    /// and checked again. PATH is a dotted path of field names (`solver.courant`), array
    /// indices (`blocks.0.max`) and, optionally, enum variant names: a field of the variant an
    /// enum holds is found without naming it (`material.rheology.mu_s`). VALUE is JSON (a
    /// number, `true`, `[0.1, 0.2]` for a pair, `null` for none, which RON's `None` also
    /// spells) or else a bare word, read as a string (a unit variant such as `Summation`, a
    /// name). An error names the override.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Scene, String> {
        if overrides.is_empty() {
            return Ok(self.clone());
        }
        let mut tree = serde_json::to_value(self).map_err(|e| format!("cannot edit the scene: {e}"))?;
        // What to suggest if a bare word in RON's `Variant(value)` form is refused.
        let mut hint = String::new();
        for set in overrides {
            let Some((path, value)) = set.split_once('=') else {
                return Err(format!(
                    "--set {set}: expected PATH=VALUE, e.g. solver.courant=0.1"
                ));
            };
            let (path, value) = (path.trim(), value.trim());
            // A scene file writes an absent option `None`; no variant of the scene has that name.
            let value = match value {
                "None" => serde_json::Value::Null,
                _ => serde_json::from_str(value).unwrap_or_else(|_| {
                    if hint.is_empty() {
                        hint = variant_hint(value);
                    }
                    serde_json::Value::String(value.into())
                }),
            };
            *field_at(&mut tree, path).map_err(|e| format!("--set {set}: {e}"))? = value;
        }
        let scene: Scene =
            serde_json::from_value(tree).map_err(|e| format!("--set {}: {e}{hint}", overrides.join(" ")))?;
        scene
            .validate()
            .map_err(|(field, message)| format!("--set {}: {field} {message}", overrides.join(" ")))?;
        Ok(scene)
    }
}

/// For a bare `--set` word in RON's `Variant(value)` form: the JSON that spells it, which
/// `--set` reads (`{"Fixed":20.0}` for `Fixed(20.0)`); empty for any other word.
fn variant_hint(value: &str) -> String {
    let Some((name, inner)) = value.strip_suffix(')').and_then(|v| v.split_once('(')) else {
        return String::new();
    };
    let name = name.trim();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return String::new();
    }
    match serde_json::from_str::<serde_json::Value>(inner) {
        Ok(inner) => format!(
            " (VALUE is JSON: write {}, not {value})",
            serde_json::json!({ name: inner })
        ),
        Err(_) => format!(
            " (VALUE is JSON, not RON: a struct is {{\"field\": value, ..}}, a variant holding values {{\"{name}\": ..}})"
        ),
    }
}

/// The node at dotted `path` in a scene's JSON tree (see [`Scene::with_overrides`]).
fn field_at<'a>(tree: &'a mut serde_json::Value, path: &str) -> Result<&'a mut serde_json::Value, String> {
    use serde_json::Value;
    let mut node = tree;
    for key in path.split('.') {
        // An enum holding a struct variant is {"Variant": {...}}: look inside for a field.
        let variant = matches!(&*node, Value::Object(map) if !map.contains_key(key)
            && map.len() == 1
            && map.keys().all(|k| k.starts_with(|c: char| c.is_ascii_uppercase())));
        if variant && let Value::Object(map) = node {
            node = map.values_mut().next().expect("one entry");
        }
        node = match node {
            Value::Object(map) => {
                let names = map.keys().cloned().collect::<Vec<_>>().join(", ");
                map.get_mut(key)
                    .ok_or_else(|| format!("no field `{key}` here; the fields are {names}"))?
            }
            Value::Array(items) => {
                let count = items.len();
                key.parse::<usize>()
                    .ok()
                    .and_then(|k| items.get_mut(k))
                    .ok_or_else(|| format!("`{key}` is not an index below {count}"))?
            }
            _ => return Err(format!("`{key}`: the value before it has no fields")),
        };
    }
    Ok(node)
}
