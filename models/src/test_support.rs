//! Helpers shared by the unit tests.

use std::collections::HashMap;

/// Rows of a golden CSV in `models/testdata/`, as name → value maps.
pub fn golden_rows(name: &str) -> Vec<HashMap<String, f64>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("testdata")
        .join(name);
    let mut reader = csv::Reader::from_path(&path).expect("golden file");
    let headers = reader.headers().unwrap().clone();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            headers
                .iter()
                .zip(r.iter())
                .map(|(h, v)| (h.to_owned(), v.parse().unwrap()))
                .collect()
        })
        .collect()
}

/// `|a − b| ≤ tol · max(|a|, |b|)`, or both within `tol` of zero.
pub fn rel_close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300) || (a.abs() < tol && b.abs() < tol)
}

/// A small deterministic generator for random test states.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}
