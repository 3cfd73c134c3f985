//! Replace the value of `key` in `[table]` of a TOML text, keeping everything else (comments,
//! layout) as it is: how `scomber-plant calibrate --write` regenerates the plant-derived maps
//! in a hand-commented config file.

/// Why a key could not be replaced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PatchError {
    #[error("no [{table}] table in the file")]
    NoTable { table: String },
    #[error("no key {key} in [{table}]")]
    NoKey { table: String, key: String },
    #[error("[{table}] {key}: the array value is not closed")]
    Unclosed { table: String, key: String },
}

/// `text` with the value of `key` in `[table]` replaced by `value` (TOML source text). A scalar
/// value keeps its trailing comment; an array value (possibly spanning lines) is replaced to its
/// closing bracket.
pub fn replace_value(
    text: &str,
    table: &str,
    key: &str,
    value: &str,
) -> Result<String, PatchError> {
    let header = format!("[{table}]");
    let mut offset = 0;
    let mut in_table = false;
    let mut seen_table = false;
    // Bracket depth of a multi-line array value being skipped (0: at the start of a line).
    let mut depth = 0i32;
    let mut found = None;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("").trim();
        if depth > 0 {
            depth += bracket_balance(code);
        } else if code.starts_with('[') && !code.contains('=') {
            in_table = code == header;
            seen_table |= in_table;
        } else if let Some((name, rest)) = code.split_once('=') {
            if in_table && name.trim() == key {
                found = Some(offset + line.find('=').unwrap_or(0) + 1);
                break;
            }
            depth = bracket_balance(rest).max(0);
        }
        offset += line.len();
    }
    let Some(value_start) = found else {
        return Err(if seen_table {
            PatchError::NoKey {
                table: table.to_owned(),
                key: key.to_owned(),
            }
        } else {
            PatchError::NoTable {
                table: table.to_owned(),
            }
        });
    };
    let rest = &text[value_start..];
    let body = rest.trim_start_matches([' ', '\t']);
    let end = if body.starts_with('[') {
        let mut depth = 0i32;
        let mut in_comment = false;
        let mut close = None;
        for (i, ch) in body.char_indices() {
            match ch {
                '#' => in_comment = true,
                '\n' => in_comment = false,
                '[' if !in_comment => depth += 1,
                ']' if !in_comment => {
                    depth -= 1;
                    if depth == 0 {
                        close = Some(i + 1);
                        break;
                    }
                }
                _ => {}
            }
        }
        close.ok_or(PatchError::Unclosed {
            table: table.to_owned(),
            key: key.to_owned(),
        })?
    } else {
        let line = &body[..body.find('\n').unwrap_or(body.len())];
        line.find('#')
            .map_or(line.trim_end().len(), |c| line[..c].trim_end().len())
    };
    let tail_start = value_start + (rest.len() - body.len()) + end;
    Ok(format!(
        "{} {value}{}",
        &text[..value_start],
        &text[tail_start..]
    ))
}

/// Opening minus closing brackets of a line's code part.
fn bracket_balance(code: &str) -> i32 {
    code.chars()
        .map(|c| match c {
            '[' => 1,
            ']' => -1,
            _ => 0,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str =
        "# head\n[a]\nx = 1.0   # unit\ny = [\n  [1, 2],  # row\n  [3, 4],\n]\n\n[b]\nx = 5\n";

    #[test]
    fn replaces_scalars_keeping_comments_and_arrays_to_their_bracket() {
        let t = replace_value(TEXT, "a", "x", "2.5").expect("patch");
        assert!(t.contains("x = 2.5   # unit\n"), "{t}");
        assert!(t.contains("[b]\nx = 5\n"), "{t}");
        let t = replace_value(&t, "a", "y", "[[9, 9]]").expect("patch");
        assert!(t.contains("y = [[9, 9]]\n\n[b]"), "{t}");
        let t = replace_value(&t, "b", "x", "6").expect("patch");
        assert!(t.ends_with("[b]\nx = 6\n"), "{t}");
        assert!(t.starts_with("# head\n[a]\nx = 2.5"), "{t}");
    }

    #[test]
    fn missing_tables_keys_and_open_arrays_are_errors() {
        assert!(matches!(
            replace_value(TEXT, "c", "x", "1"),
            Err(PatchError::NoTable { .. })
        ));
        assert!(matches!(
            replace_value(TEXT, "a", "z", "1"),
            Err(PatchError::NoKey { .. })
        ));
        assert!(matches!(
            replace_value("[a]\ny = [1,\n", "a", "y", "[]"),
            Err(PatchError::Unclosed { .. })
        ));
    }
}
