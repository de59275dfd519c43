//! Dotted-path overrides of a TOML document: `column.friction.coulomb`, `volumes.P.volume`,
//! `spool.tank_slot[0].angle_min` (an index picks an element of an array of tables).
//!
//! An override either sets the value (creating the key, so a tractor key left to its default
//! can be set), adds an offset in the value's own unit, or scales it by a ratio.

use super::quantity_text::QuantityText;

/// What an override does to the value at its path.
#[derive(Debug, Clone, PartialEq)]
pub enum Op {
    /// Replace the value.
    Set(toml::Value),
    /// Add an offset in the same unit.
    Add(QuantityText),
    /// Multiply by a dimensionless factor.
    Scale(QuantityText),
}

/// One segment of a path: a key and an optional array index.
fn segments(path: &str) -> Result<Vec<(String, Option<usize>)>, String> {
    let mut out = Vec::new();
    for seg in path.split('.') {
        let (key, index) = match seg.find('[') {
            Some(i) => {
                let close = seg
                    .strip_suffix(']')
                    .ok_or_else(|| format!("`{path}`: `{seg}` must end with `]`"))?;
                let n: usize = close[i + 1..]
                    .parse()
                    .map_err(|_| format!("`{path}`: `{seg}` needs a whole-number index"))?;
                (seg[..i].to_string(), Some(n))
            }
            None => (seg.to_string(), None),
        };
        if key.is_empty() {
            return Err(format!("`{path}`: empty key segment"));
        }
        out.push((key, index));
    }
    Ok(out)
}

/// Apply `op` at `path` in `doc`; the error says which segment is missing or wrong.
pub fn apply(doc: &mut toml::Table, path: &str, op: &Op) -> Result<(), String> {
    let segs = segments(path)?;
    let (last, parents) = segs.split_last().expect("split gives at least one segment");
    let mut table = doc;
    let mut walked = String::new();
    for (key, index) in parents {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(key);
        let create = matches!(op, Op::Set(_)) && index.is_none();
        if create && !table.contains_key(key) {
            table.insert(key.clone(), toml::Value::Table(toml::Table::new()));
        }
        let v = table
            .get_mut(key)
            .ok_or_else(|| format!("`{path}`: there is no `{walked}` in the file"))?;
        let v = match index {
            Some(i) => {
                let arr = v
                    .as_array_mut()
                    .ok_or_else(|| format!("`{path}`: `{walked}` is not an array"))?;
                let n = arr.len();
                walked.push_str(&format!("[{i}]"));
                arr.get_mut(*i)
                    .ok_or_else(|| format!("`{path}`: `{walked}` is out of range ({n} elements)"))?
            }
            None => v,
        };
        table = v
            .as_table_mut()
            .ok_or_else(|| format!("`{path}`: `{walked}` is not a table"))?;
    }
    let (key, index) = last;
    if index.is_some() {
        return Err(format!(
            "`{path}`: the last segment names a value, not an element"
        ));
    }
    match op {
        Op::Set(v) => {
            if let Some(old) = table.get(key)
                && old.is_table()
            {
                return Err(format!("`{path}` is a table; override one of its values"));
            }
            table.insert(key.clone(), v.clone());
        }
        Op::Add(delta) | Op::Scale(delta) => {
            let old = table.get(key).ok_or_else(|| {
                // a misspelt key reads the same as one left at its default: name what is there
                let present: Vec<&str> = table
                    .iter()
                    .filter(|(_, v)| !v.is_table())
                    .map(|(k, _)| k.as_str())
                    .collect();
                format!(
                    "`{path}` is not in the file: if it is misspelt, its table has {}; if its default applies, use op = \"set\" to give it a value",
                    if present.is_empty() {
                        "no values".to_string()
                    } else {
                        present.join(", ")
                    }
                )
            })?;
            let q = QuantityText::from_value(old)
                .ok_or_else(|| format!("`{path}`: {old} is not a number with a unit"))?;
            let new = match op {
                Op::Add(_) => q.plus(delta),
                _ => q.times(delta),
            }
            .map_err(|m| format!("`{path}`: {m}"))?;
            table.insert(key.clone(), new.to_value());
        }
    }
    Ok(())
}

/// The value at `path`, if there is one.
pub fn get<'a>(doc: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    let segs = segments(path).ok()?;
    let mut v: Option<&toml::Value> = None;
    let mut table = doc;
    for (k, (key, index)) in segs.iter().enumerate() {
        let mut x = table.get(key)?;
        if let Some(i) = index {
            x = x.as_array()?.get(*i)?;
        }
        if k + 1 < segs.len() {
            table = x.as_table()?;
        }
        v = Some(x);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_adds_scales_by_path_and_names_what_is_wrong() {
        let mut doc: toml::Table = toml::from_str(
            r#"
            [column.friction]
            coulomb = "0.08 N·m"
            [volumes]
            P = { volume = "20 cm³", wall_modulus = "0.7 GPa" }
            [spool]
            [[spool.tank_slot]]
            angle_min = "5.093 deg"
            [[spool.tank_slot]]
            angle_min = "-19.593 deg"
            "#,
        )
        .unwrap();
        let q = |s: &str| QuantityText::parse(s).unwrap();
        apply(&mut doc, "column.friction.coulomb", &Op::Scale(q("2"))).unwrap();
        assert_eq!(
            get(&doc, "column.friction.coulomb").unwrap().as_str(),
            Some("0.16 N·m")
        );
        apply(&mut doc, "volumes.P.volume", &Op::Add(q("5 cm³"))).unwrap();
        assert_eq!(
            get(&doc, "volumes.P.volume").unwrap().as_str(),
            Some("25 cm³")
        );
        apply(
            &mut doc,
            "spool.tank_slot[1].angle_min",
            &Op::Add(q("0.5 deg")),
        )
        .unwrap();
        let moved =
            QuantityText::from_value(get(&doc, "spool.tank_slot[1].angle_min").unwrap()).unwrap();
        assert!((moved.number + 19.093).abs() < 1e-12 && moved.unit == "deg");
        apply(
            &mut doc,
            "pump.margin",
            &Op::Set(toml::Value::String("25 bar".into())),
        )
        .unwrap();
        assert_eq!(get(&doc, "pump.margin").unwrap().as_str(), Some("25 bar"));
        let e = apply(
            &mut doc,
            "spool.tank_slot[2].angle_min",
            &Op::Add(q("1 deg")),
        )
        .unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        let e = apply(&mut doc, "column.inertia", &Op::Add(q("1 kg·m²"))).unwrap_err();
        assert!(e.contains("not in the file"), "{e}");
        let e = apply(&mut doc, "column.friction.coulomb", &Op::Add(q("1 bar"))).unwrap_err();
        assert!(e.contains("unit"), "{e}");
        let e = apply(
            &mut doc,
            "column.friction",
            &Op::Set(toml::Value::Float(1.0)),
        )
        .unwrap_err();
        assert!(e.contains("is a table"), "{e}");
    }
}
