//! The one table the bench prints: a row per figure, its baseline, and their ratio.

use super::stats::Summary;

/// A measured value: a distribution (p50/p99/max) or a single number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Dist(Summary),
    Scalar(f64),
    /// Could not be measured (the note says why).
    Missing,
}

impl Value {
    /// The distribution of `samples`, or [`Value::Missing`] when there are none.
    pub fn dist(samples: &[f64]) -> Value {
        super::stats::summarize(samples).map_or(Value::Missing, Value::Dist)
    }

    fn p50(&self) -> Option<f64> {
        match self {
            Value::Dist(s) => Some(s.p50),
            Value::Scalar(v) => Some(*v),
            Value::Missing => None,
        }
    }
    fn p99(&self) -> Option<f64> {
        match self {
            Value::Dist(s) => Some(s.p99),
            _ => None,
        }
    }
    fn render(&self, unit: &str) -> String {
        match self {
            Value::Dist(s) => format!(
                "{} / {} / {} {unit} (n={})",
                num(s.p50),
                num(s.p99),
                num(s.max),
                s.n
            ),
            Value::Scalar(v) => format!("{} {unit}", num(*v)),
            Value::Missing => "n/a".into(),
        }
    }
}

/// One row: `figure` measured as `value`, against `baseline_name` measured as `baseline`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub figure: String,
    pub value: Value,
    pub baseline_name: String,
    pub baseline: Value,
    pub unit: &'static str,
    pub note: String,
}

fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 0.1 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 => Some(a / b),
        _ => None,
    }
}

/// Ratio column: p50 ratio, and p99 ratio for distributions.
pub fn ratio_text(row: &Row) -> String {
    let r50 = ratio(row.value.p50(), row.baseline.p50());
    let r99 = ratio(row.value.p99(), row.baseline.p99());
    match (r50, r99) {
        (Some(a), Some(b)) => format!("{} / {}", num(a), num(b)),
        (Some(a), None) => num(a),
        _ => "n/a".into(),
    }
}

/// Markdown table of `rows`.
pub fn render(rows: &[Row]) -> String {
    let mut out = String::from(
        "| # | figure | value (p50 / p99 / max) | baseline | baseline value | ratio (p50 / p99) | note |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (i, r) in rows.iter().enumerate() {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            i + 1,
            r.figure,
            r.value.render(r.unit),
            r.baseline_name,
            r.baseline.render(r.unit),
            ratio_text(r),
            r.note
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_render_with_ratios() {
        let d = |p50, p99| {
            Value::Dist(Summary {
                n: 10,
                p50,
                p99,
                max: p99 * 2.0,
            })
        };
        let rows = vec![
            Row {
                figure: "a".into(),
                value: d(20.0, 40.0),
                baseline_name: "b".into(),
                baseline: d(10.0, 10.0),
                unit: "us",
                note: String::new(),
            },
            Row {
                figure: "c".into(),
                value: Value::Scalar(3.0),
                baseline_name: "d".into(),
                baseline: Value::Missing,
                unit: "x",
                note: "why".into(),
            },
        ];
        let t = render(&rows);
        assert!(
            t.contains("| 1 | a | 20.0 / 40.0 / 80.0 us (n=10) | b |"),
            "{t}"
        );
        assert!(t.contains("| 2.00 / 4.00 |"), "{t}");
        assert!(
            t.contains("| 2 | c | 3.00 x | d | n/a | n/a | why |"),
            "{t}"
        );
    }
}
