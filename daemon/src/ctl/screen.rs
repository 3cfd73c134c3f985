//! The live monitor's terminal screen: frames redrawn in place at a rate a person reads, each
//! line fitted to an 80-column terminal.
//!
//! Redrawing in place (cursor home, each line overwritten and its tail erased, the rest of the
//! screen erased below) instead of clearing the whole screen per frame avoids the flicker of a
//! blank screen between frames.

use std::time::{Duration, Instant};

/// Columns every monitor line fits in (the classic terminal width).
pub const COLUMNS: usize = 80;
/// Shortest time between two frames (10 Hz: faster is unreadable and only costs CPU).
pub const REFRESH_PERIOD: Duration = Duration::from_millis(100);

/// `line` cut to `columns` characters, the last one `…` when something was cut. Counts `char`s:
/// the monitor's text has no double-width characters.
pub fn fit(line: &str, columns: usize) -> String {
    if line.chars().count() <= columns {
        return line.to_string();
    }
    let mut out: String = line.chars().take(columns.saturating_sub(1)).collect();
    out.push('…');
    out
}

/// `items` joined by `", "` after `head`, wrapped onto lines of at most `columns` characters;
/// continuation lines are indented as far as `head` is long.
pub fn wrap_list(head: &str, items: &[String], columns: usize) -> Vec<String> {
    let indent = " ".repeat(head.chars().count());
    let mut lines = Vec::new();
    let mut line = head.to_string();
    let mut first_on_line = true;
    for (i, item) in items.iter().enumerate() {
        let piece = if i + 1 < items.len() {
            format!("{item},")
        } else {
            item.clone()
        };
        let sep = if first_on_line { "" } else { " " };
        if !first_on_line && line.chars().count() + sep.len() + piece.chars().count() > columns {
            lines.push(line);
            line = format!("{indent}{piece}");
        } else {
            line.push_str(sep);
            line.push_str(&piece);
        }
        first_on_line = false;
    }
    lines.push(line);
    lines.into_iter().map(|l| fit(&l, columns)).collect()
}

/// The bytes that draw `lines` as a whole frame. The first frame clears the screen once; later
/// ones overwrite in place.
pub fn frame(lines: &[String], first: bool) -> String {
    let mut out = String::new();
    out.push_str(if first { "\x1b[2J\x1b[H" } else { "\x1b[H" });
    for line in lines {
        out.push_str(&fit(line, COLUMNS));
        // Erase what a longer line of the previous frame left to the right.
        out.push_str("\x1b[K\n");
    }
    // Erase what a taller previous frame left below.
    out.push_str("\x1b[J");
    out
}

/// Lets a frame through at most once per `period`.
#[derive(Debug, Clone)]
pub struct RefreshGate {
    period: Duration,
    last: Option<Instant>,
}

impl RefreshGate {
    pub fn new(period: Duration) -> Self {
        RefreshGate { period, last: None }
    }

    /// Whether a frame may be drawn at `now`; if so, `now` is taken as its time.
    pub fn due(&mut self, now: Instant) -> bool {
        match self.last {
            Some(last) if now.saturating_duration_since(last) < self.period => false,
            _ => {
                self.last = Some(now);
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_are_cut_with_an_ellipsis_short_ones_kept() {
        assert_eq!(fit("short", 80), "short");
        let long = "x".repeat(100);
        let cut = fit(&long, 80);
        assert_eq!(cut.chars().count(), 80);
        assert!(cut.ends_with('…'));
        // Multi-byte characters count once.
        assert_eq!(fit("°°°°", 4), "°°°°");
        assert_eq!(fit("°°°°°", 4), "°°°…");
    }

    #[test]
    fn lists_wrap_at_commas_within_the_width() {
        let items: Vec<String> = [
            "imu-stale",
            "link-down",
            "fin-encoder-frozen",
            "battery-low",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let lines = wrap_list("faults   ", &items, 30);
        assert!(lines.len() > 1, "{lines:?}");
        assert!(lines.iter().all(|l| l.chars().count() <= 30), "{lines:?}");
        assert_eq!(lines[0], "faults   imu-stale, link-down,");
        assert!(lines[1].starts_with("         fin-encoder-frozen,"));
        let words: Vec<&str> = lines.iter().flat_map(|l| l.split_whitespace()).collect();
        assert_eq!(
            words.join(" "),
            "faults imu-stale, link-down, fin-encoder-frozen, battery-low"
        );
        assert_eq!(wrap_list("faults   ", &[], 30), vec!["faults   "]);
    }

    #[test]
    fn frames_clear_once_then_overwrite_in_place() {
        let lines = vec!["a".to_string(), "b".to_string()];
        let first = frame(&lines, true);
        assert!(first.starts_with("\x1b[2J\x1b[H"));
        let next = frame(&lines, false);
        assert!(!next.contains("\x1b[2J"), "no full clear after the first");
        assert!(next.starts_with("\x1b[H"));
        assert_eq!(next.matches("\x1b[K\n").count(), 2);
        assert!(next.ends_with("\x1b[J"));
        let wide = frame(&["y".repeat(200)], false);
        assert!(wide.lines().all(|l| l.chars().count() <= COLUMNS + 6));
    }

    #[test]
    fn the_gate_lets_one_frame_through_per_period() {
        let t0 = Instant::now();
        let mut gate = RefreshGate::new(REFRESH_PERIOD);
        assert!(gate.due(t0));
        // 50 Hz states for one second: 10 frames.
        let shown = (1..50)
            .filter(|i| gate.due(t0 + Duration::from_millis(20 * i)))
            .count()
            + 1;
        assert_eq!(shown, 10);
    }
}
