//! Coverage of the unflagged 95 % intervals per parameter, pooled over several runs of the
//! evaluation matrix (one per seed, say), for the classes without mismatch:
//!
//! ```text
//! cargo run --release -p scara-identify --example pooled_coverage -- DIR/matrix.csv ...
//! ```
//!
//! One seed's matrix holds about ten unflagged pairs of a parameter per class, too few to
//! tell a 95 % interval from an 85 % one; pooled over seeds, a parameter whose intervals
//! are too narrow shows. Printed per parameter: covered of unflagged pairs over every
//! class, then per class, with the mean and the spread of `z = (estimate − truth) /
//! standard error` (a mean away from 0 is a bias the intervals do not hold; a spread
//! above 1, intervals too narrow for the noise).

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::Deserialize;

/// The columns of `matrix.csv` read here.
#[derive(Deserialize)]
struct Row {
    class: String,
    parameter: String,
    truth: Option<f64>,
    estimate: f64,
    std_error: f64,
    covers: Option<bool>,
    flagged: bool,
}

/// Covered pairs, unflagged pairs and the z-scores of one parameter (over some classes).
#[derive(Default)]
struct Tally {
    covered: usize,
    z: Vec<f64>,
}

impl Tally {
    fn add(&mut self, row: &Row, truth: f64) {
        self.covered += usize::from(row.covers == Some(true));
        self.z.push((row.estimate - truth) / row.std_error);
    }

    fn cell(&self) -> String {
        let n = self.z.len();
        if n == 0 {
            return "—".to_owned();
        }
        let finite: Vec<f64> = self.z.iter().copied().filter(|z| z.is_finite()).collect();
        let m = finite.len().max(1) as f64;
        let mean = finite.iter().sum::<f64>() / m;
        let sd = (finite.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / m).sqrt();
        format!(
            "{}/{n} = {:.1} % (z {mean:+.2} ± {sd:.2})",
            self.covered,
            100.0 * self.covered as f64 / n as f64
        )
    }
}

fn main() -> Result<(), String> {
    let files: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if files.is_empty() {
        return Err(
            "usage: pooled_coverage DIR/matrix.csv ... (from evaluation_matrix --out DIR)".into(),
        );
    }
    // Parameter (in the matrix's order) → class → tally.
    let mut order: Vec<String> = Vec::new();
    let mut tallies: BTreeMap<String, BTreeMap<String, Tally>> = BTreeMap::new();
    for file in &files {
        let mut reader =
            csv::Reader::from_path(file).map_err(|e| format!("{}: {e}", file.display()))?;
        for (k, row) in reader.deserialize::<Row>().enumerate() {
            let row = row.map_err(|e| format!("{}: row {}: {e}", file.display(), k + 2))?;
            // The mismatch classes are named x-…; a parameter without a true value (LuGre's
            // d, c, l) and a flagged one are not counted.
            let Some(truth) = row
                .truth
                .filter(|_| !row.flagged && !row.class.starts_with("x-"))
            else {
                continue;
            };
            if !order.contains(&row.parameter) {
                order.push(row.parameter.clone());
            }
            tallies
                .entry(row.parameter.clone())
                .or_default()
                .entry(row.class.clone())
                .or_default()
                .add(&row, truth);
        }
    }
    let classes: Vec<String> = {
        let mut c: Vec<String> = tallies
            .values()
            .flat_map(|by_class| by_class.keys().cloned())
            .collect();
        c.sort();
        c.dedup();
        c
    };
    println!(
        "Unflagged 95 % intervals containing the truth, classes without mismatch, pooled over {} \
         matrix files:\n",
        files.len()
    );
    println!("| parameter | every class | {} |", classes.join(" | "));
    println!("|---|---|{}", "---|".repeat(classes.len()));
    for p in &order {
        let by_class = &tallies[p];
        let mut all = Tally::default();
        for t in by_class.values() {
            all.covered += t.covered;
            all.z.extend(&t.z);
        }
        let cells: Vec<String> = classes
            .iter()
            .map(|c| by_class.get(c).map_or("—".to_owned(), Tally::cell))
            .collect();
        println!("| {p} | {} | {} |", all.cell(), cells.join(" | "));
    }
    Ok(())
}
