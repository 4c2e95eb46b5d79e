//! Small pieces of Markdown shared by the reports: tables and the paper-against-simulation
//! verdict line.

use std::fmt::Write as _;

/// A Markdown table: a header row and rows of as many cells, each cell already formatted.
///
/// ```ignore
/// let mut t = Table::new(["joint", "RMSE (deg)"]);
/// t.row([1.to_string(), format!("{:.5}", 0.01692)]);
/// assert_eq!(t.render(), "| joint | RMSE (deg) |\n|---|---|\n| 1 | 0.01692 |\n");
/// ```
#[derive(Debug, Clone)]
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these column headings and no rows yet.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Add a row; it must have one cell per column.
    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) -> &mut Self {
        let cells: Vec<String> = cells.into_iter().map(Into::into).collect();
        assert_eq!(
            cells.len(),
            self.header.len(),
            "a row of {:?} has {} cells",
            self.header,
            cells.len()
        );
        self.rows.push(cells);
        self
    }

    /// The table as Markdown, one line per row, each ending in a newline.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let line = |out: &mut String, cells: &[String]| {
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        };
        line(&mut out, &self.header);
        let _ = writeln!(out, "|{}", "---|".repeat(self.header.len()));
        for row in &self.rows {
            line(&mut out, row);
        }
        out
    }
}

/// One checked claim as a list item: "- **Agrees.** Paper: … Simulation: …".
pub fn verdict(holds: bool, paper: &str, simulation: &str) -> String {
    let word = if holds { "Agrees" } else { "Does not agree" };
    format!("- **{word}.** Paper: {paper} Simulation: {simulation}")
}

/// `x` for prose: a leading minus as the typographic "−".
pub fn signed(x: f64) -> String {
    let s = x.to_string();
    match s.strip_prefix('-') {
        Some(rest) => format!("−{rest}"),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_renders_header_rule_and_rows() {
        let mut t = Table::new(["a", "b"]);
        t.row(["1", "2"])
            .row([String::from("x"), String::from("y z")]);
        assert_eq!(t.render(), "| a | b |\n|---|---|\n| 1 | 2 |\n| x | y z |\n");
        assert_eq!(Table::new(["only"]).render(), "| only |\n|---|\n");
    }

    #[test]
    #[should_panic(expected = "has 1 cells")]
    fn a_short_row_is_a_bug() {
        Table::new(["a", "b"]).row(["1"]);
    }

    #[test]
    fn verdicts_and_signs_read_as_prose() {
        assert_eq!(
            verdict(true, "it is.", "it is."),
            "- **Agrees.** Paper: it is. Simulation: it is."
        );
        assert!(verdict(false, "a", "b").starts_with("- **Does not agree.**"));
        assert_eq!(signed(-0.002), "−0.002");
        assert_eq!(signed(0.004), "0.004");
    }
}
