//! Parameter tables: one entry per configuration key — its name, unit, allowed values and
//! meaning — from which both the validation and the README's configuration reference are
//! derived (as PX4 keeps every parameter in one schema entry), instead of a struct, a
//! hand-typed range and a README row kept in step by hand.
//!
//! A section (`[link]`, `[ngc.*]`, `[plant]`, ...) declares a `&[Param<Section>]`; its
//! `validate` runs [`check`] over it and then only the rules a range cannot say (shapes of
//! maps, one value covering another), which its entries describe in words ([`Allowed::Rule`]).
//! [`markdown_rows`] renders the same entries as the README's table rows.

use std::fmt::Write as _;

/// A bound of a range: a number, or the value of another key of the same table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    Num(f64),
    /// The value of this key of the same table (resolved at validation).
    Key(&'static str),
    /// 1 / the value of this key (a rate bounded by a period).
    InverseOf(&'static str),
}

/// One condition on a value. An entry's conditions must all hold, checked in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Allowed {
    /// A finite number with `lo <= v <= hi`.
    Closed(Bound, Bound),
    /// A finite number with `lo < v <= hi`.
    AboveUpTo(Bound, Bound),
    /// A whole number with `lo <= v <= hi` (written `lo..=hi`).
    Int(Bound, Bound),
    /// A number strictly below the bound.
    Below(Bound),
    /// One of these numbers.
    OneOf(&'static [f64]),
    /// At least two finite, strictly increasing values, each in `[lo, hi]` (each row of a
    /// table of rows).
    Increasing(Bound, Bound),
    /// A rule said in words: enforced by serde (a word from a list, a type) or by the
    /// section's own check after the table.
    Rule(&'static str),
}

/// How to read an entry's value out of its section.
pub enum Get<C> {
    Num(fn(&C) -> f64),
    /// An optional number; absent passes.
    OptNum(fn(&C) -> Option<f64>),
    /// A list of numbers, each checked.
    List(fn(&C) -> &[f64]),
    /// Rows of numbers, each row checked as a list (`key[i]`, `key[i][j]` in errors).
    Rows(fn(&C) -> &[Vec<f64>]),
    /// Not a number (text, path, word, flag): only [`Allowed::Rule`]s apply.
    Other,
}

// Not derived: a derive would ask `C: Copy`, and a getter is a plain fn pointer whatever `C`.
impl<C> Clone for Get<C> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<C> Copy for Get<C> {}

/// One configuration key.
pub struct Param<C> {
    /// Key within its section, e.g. `serial_timeout_ms` or `rates.control_hz`.
    pub key: &'static str,
    /// Unit of the value (`""` for none).
    pub unit: &'static str,
    pub allowed: &'static [Allowed],
    /// What it does, for the reference.
    pub meaning: &'static str,
    pub get: Get<C>,
}

/// A value a table refuses.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The entry's key.
    pub param: &'static str,
    /// The key of the value refused (the entry's, with `[i]` for an element).
    pub key: String,
    pub value: String,
    /// The condition that failed, its bounds resolved (`below serial_timeout_ms = 500`).
    pub allowed: String,
    pub unit: &'static str,
}

impl Violation {
    /// `<prefix><key> = <value> is out of range: allowed <allowed> <unit>`.
    pub fn message(&self, prefix: &str) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!(
            "{prefix}{} = {} is out of range: allowed {}{unit}",
            self.key, self.value, self.allowed
        )
    }
}

/// Checks every numeric entry of `params` against `section`, in table order; the first value
/// refused is returned.
pub fn check<C>(params: &[Param<C>], section: &C) -> Result<(), Violation> {
    for p in params {
        let refuse = |key: String, value: String, allowed: String| Violation {
            param: p.key,
            key,
            value,
            allowed,
            unit: p.unit,
        };
        let scalar = |v: f64, key: String| -> Result<(), Violation> {
            for a in p.allowed {
                if !holds(params, section, a, v) {
                    return Err(refuse(
                        key,
                        v.to_string(),
                        describe(params, Some(section), "", a),
                    ));
                }
            }
            Ok(())
        };
        let list = |xs: &[f64], key: &str| -> Result<(), Violation> {
            for a in p.allowed {
                let Allowed::Increasing(lo, hi) = *a else {
                    for (i, x) in xs.iter().enumerate() {
                        if !holds(params, section, a, *x) {
                            return Err(refuse(
                                format!("{key}[{i}]"),
                                x.to_string(),
                                describe(params, Some(section), "", a),
                            ));
                        }
                    }
                    continue;
                };
                if xs.len() < 2 {
                    return Err(refuse(
                        key.to_string(),
                        format!("{xs:?}"),
                        describe(params, Some(section), "", a),
                    ));
                }
                let (lo, hi) = (resolve(params, section, lo), resolve(params, section, hi));
                for (i, x) in xs.iter().enumerate() {
                    if !(x.is_finite() && *x >= lo && *x <= hi) {
                        return Err(refuse(
                            format!("{key}[{i}]"),
                            x.to_string(),
                            format!("[{lo}, {hi}]"),
                        ));
                    }
                    if i > 0 && *x <= xs[i - 1] {
                        return Err(refuse(
                            format!("{key}[{i}]"),
                            x.to_string(),
                            format!("> {} (strictly increasing)", xs[i - 1]),
                        ));
                    }
                }
            }
            Ok(())
        };
        match p.get {
            Get::Num(get) => scalar(get(section), p.key.to_string())?,
            Get::OptNum(get) => {
                if let Some(v) = get(section) {
                    scalar(v, p.key.to_string())?;
                }
            }
            Get::List(get) => list(get(section), p.key)?,
            Get::Rows(get) => {
                for (i, row) in get(section).iter().enumerate() {
                    list(row, &format!("{}[{i}]", p.key))?;
                }
            }
            Get::Other => {}
        }
    }
    Ok(())
}

/// The value of `key` in `section` (NaN if the table has no numeric entry of that name).
fn value_of<C>(params: &[Param<C>], section: &C, key: &str) -> f64 {
    match params.iter().find(|p| p.key == key).map(|p| p.get) {
        Some(Get::Num(get)) => get(section),
        Some(Get::OptNum(get)) => get(section).unwrap_or(f64::NAN),
        _ => f64::NAN,
    }
}

fn resolve<C>(params: &[Param<C>], section: &C, bound: Bound) -> f64 {
    match bound {
        Bound::Num(v) => v,
        Bound::Key(k) => value_of(params, section, k),
        Bound::InverseOf(k) => 1.0 / value_of(params, section, k),
    }
}

fn holds<C>(params: &[Param<C>], section: &C, allowed: &Allowed, v: f64) -> bool {
    let r = |b| resolve(params, section, b);
    match *allowed {
        Allowed::Closed(lo, hi) => v.is_finite() && v >= r(lo) && v <= r(hi),
        Allowed::AboveUpTo(lo, hi) => v.is_finite() && v > r(lo) && v <= r(hi),
        Allowed::Int(lo, hi) => v.fract() == 0.0 && v >= r(lo) && v <= r(hi),
        Allowed::Below(b) => v < r(b),
        Allowed::OneOf(list) => list.contains(&v),
        Allowed::Increasing(lo, hi) => v.is_finite() && v >= r(lo) && v <= r(hi),
        Allowed::Rule(_) => true,
    }
}

/// A number as a bound is written: plainly, or with an exponent when tiny (`1e-9`).
fn number(v: f64) -> String {
    if v != 0.0 && v.abs() < 1e-4 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A bound for the reference (`` `<prefix>key` ``), or resolved for an error: its value, or
/// `key = value` where the bound stands alone (`named`).
fn show<C>(
    params: &[Param<C>],
    section: Option<&C>,
    prefix: &str,
    bound: Bound,
    named: bool,
) -> String {
    match (bound, section) {
        (Bound::Num(v), _) => number(v),
        (Bound::Key(k), None) => format!("`{prefix}{k}`"),
        (Bound::InverseOf(k), None) => format!("1 / `{prefix}{k}`"),
        (_, Some(s)) if !named => resolve(params, s, bound).to_string(),
        (Bound::Key(k), Some(s)) => format!("{k} = {}", value_of(params, s, k)),
        (Bound::InverseOf(k), Some(s)) => format!("1 / {k} = {}", 1.0 / value_of(params, s, k)),
    }
}

/// One condition in words: for an error, bounds that name keys resolved against `section`;
/// for the reference (`section` `None`), keys written with `prefix`.
pub fn describe<C>(
    params: &[Param<C>],
    section: Option<&C>,
    prefix: &str,
    allowed: &Allowed,
) -> String {
    let b = |bound| show(params, section, prefix, bound, false);
    match *allowed {
        Allowed::Closed(lo, hi) => format!("[{}, {}]", b(lo), b(hi)),
        Allowed::AboveUpTo(lo, hi) => format!("({}, {}]", b(lo), b(hi)),
        Allowed::Int(lo, hi) => format!("{}..={}", b(lo), b(hi)),
        Allowed::Below(hi) => format!("below {}", show(params, section, prefix, hi, true)),
        Allowed::OneOf(list) => list
            .iter()
            .map(|v| number(*v))
            .collect::<Vec<_>>()
            .join(", "),
        Allowed::Increasing(lo, hi) => {
            format!("≥ 2 strictly increasing values in [{}, {}]", b(lo), b(hi))
        }
        Allowed::Rule(text) => text.to_string(),
    }
}

/// The README reference rows of `params` (`| key | unit | allowed | meaning |`), keys written
/// with `prefix` (`link.`).
pub fn markdown_rows<C>(prefix: &str, params: &[Param<C>]) -> String {
    let mut out = String::new();
    for p in params {
        let allowed = p
            .allowed
            .iter()
            .map(|a| describe(params, None, prefix, a))
            .collect::<Vec<_>>()
            .join("; ");
        let _ = writeln!(
            out,
            "| `{prefix}{}` | {} | {} | {} |",
            p.key, p.unit, allowed, p.meaning
        );
    }
    out
}

/// The header of a reference table.
pub const MARKDOWN_HEADER: &str = "| key | unit | allowed | meaning |\n|---|---|---|---|\n";

#[cfg(test)]
mod tests {
    use super::*;

    struct S {
        a: f64,
        b: u32,
        xs: Vec<f64>,
        rows: Vec<Vec<f64>>,
        opt: Option<f64>,
    }

    const P: &[Param<S>] = &[
        Param {
            key: "a",
            unit: "s",
            allowed: &[Allowed::AboveUpTo(Bound::Num(0.0), Bound::Num(1.0))],
            meaning: "a period",
            get: Get::Num(|s| s.a),
        },
        Param {
            key: "b",
            unit: "Hz",
            allowed: &[
                Allowed::Int(Bound::Num(1.0), Bound::InverseOf("a")),
                Allowed::Below(Bound::Num(8.0)),
            ],
            meaning: "a rate",
            get: Get::Num(|s| f64::from(s.b)),
        },
        Param {
            key: "xs",
            unit: "m",
            allowed: &[Allowed::Increasing(Bound::Num(0.0), Bound::Key("a"))],
            meaning: "a map",
            get: Get::List(|s| s.xs.as_slice()),
        },
        Param {
            key: "rows",
            unit: "",
            allowed: &[Allowed::Closed(Bound::Num(0.0), Bound::Num(1.0))],
            meaning: "a table",
            get: Get::Rows(|s| s.rows.as_slice()),
        },
        Param {
            key: "opt",
            unit: "",
            allowed: &[Allowed::OneOf(&[1.0, 2.0])],
            meaning: "optional",
            get: Get::OptNum(|s| s.opt),
        },
    ];

    fn good() -> S {
        S {
            a: 0.2,
            b: 5,
            xs: vec![0.0, 0.1],
            rows: vec![vec![0.5], vec![1.0, 0.0]],
            opt: None,
        }
    }

    #[test]
    fn a_good_section_passes_and_each_bad_value_is_named_with_its_resolved_range() {
        assert_eq!(check(P, &good()), Ok(()));
        let cases: Vec<(S, &str, &str, &str)> = vec![
            (S { a: 0.0, ..good() }, "a", "0", "(0, 1]"),
            (
                S {
                    a: f64::NAN,
                    ..good()
                },
                "a",
                "NaN",
                "(0, 1]",
            ),
            (S { b: 6, ..good() }, "b", "6", "1..=5"),
            (
                S {
                    a: 0.1,
                    b: 9,
                    ..good()
                },
                "b",
                "9",
                "below 8",
            ),
            (
                S {
                    xs: vec![0.0, 0.0],
                    ..good()
                },
                "xs[1]",
                "0",
                "> 0 (strictly increasing)",
            ),
            (
                S {
                    xs: vec![0.0, 0.3],
                    ..good()
                },
                "xs[1]",
                "0.3",
                "[0, 0.2]",
            ),
            (
                S {
                    xs: vec![0.1],
                    ..good()
                },
                "xs",
                "[0.1]",
                "≥ 2 strictly increasing",
            ),
            (
                S {
                    rows: vec![vec![0.5], vec![0.0, 2.0]],
                    ..good()
                },
                "rows[1][1]",
                "2",
                "[0, 1]",
            ),
            (
                S {
                    opt: Some(3.0),
                    ..good()
                },
                "opt",
                "3",
                "1, 2",
            ),
        ];
        for (s, key, value, allowed) in cases {
            let v = check(P, &s).unwrap_err();
            assert_eq!((v.key.as_str(), v.value.as_str()), (key, value));
            assert!(
                v.allowed.contains(allowed),
                "{v:?} should allow {allowed:?}"
            );
        }
    }

    #[test]
    fn the_reference_shows_every_entry_with_its_bounds_unresolved() {
        let rows = markdown_rows("t.", P);
        assert_eq!(rows.lines().count(), P.len());
        assert!(rows.contains("| `t.a` | s | (0, 1] | a period |"), "{rows}");
        assert!(
            rows.contains("| `t.b` | Hz | 1..=1 / `t.a`; below 8 | a rate |"),
            "{rows}"
        );
        assert!(rows.contains("[0, `t.a`]"), "{rows}");
    }
}
