//! The gains file (`--gains tuned.toml`), as `scara tune` writes it: NRC's `rho`, `gamma`,
//! `epsilon` and the PD gains `s`, `p`, `d` it keeps, each checked against its range.

use std::path::Path;

use anyhow::{anyhow, bail, Result};
use nalgebra::Vector2;
use scara_models::{ControlLaw, ModelBasedPd, RobustController};
use serde::{Deserialize, Serialize};

/// The keys of a gains file. `rho`, `gamma` and `epsilon` are required; `s`, `p`, `d`
/// (diagonals of `S`, `P`, `D`, one value per joint) default to the paper's. A `[tune]`
/// table records how the values were chosen and is not read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsFile {
    /// ρ (N·m).
    pub rho: f64,
    /// γ (s/(N·m·rad)).
    pub gamma: f64,
    /// ε (N·m·rad/s).
    pub epsilon: f64,
    /// Diagonal of `S` (1/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<[f64; 2]>,
    /// Diagonal of `P` (N·m/rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p: Option<[f64; 2]>,
    /// Diagonal of `D` (N·m·s/rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<[f64; 2]>,
    /// How the values were found (written by `scara tune`, ignored here).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tune: Option<toml::Table>,
}

impl GainsFile {
    /// The gains of `nrc`.
    pub fn from_controller(nrc: &RobustController) -> Self {
        let v = |x: Vector2<f64>| Some([x[0], x[1]]);
        Self {
            rho: nrc.rho,
            gamma: nrc.gamma,
            epsilon: nrc.epsilon,
            s: v(nrc.pd.s),
            p: v(nrc.pd.p),
            d: v(nrc.pd.d),
            tune: None,
        }
    }

    /// Parse and check a gains file; `origin` names it in errors (one line, with the key
    /// or the line).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self> {
        let file: GainsFile = toml::from_str(text).map_err(|e| {
            let message = scara_models::one_line(e.message());
            let Some(span) = e.span() else {
                return anyhow!("{origin}: {message}");
            };
            let start = span.start.min(text.len());
            let line = text[..start].matches('\n').count() + 1;
            // The key of that line, where the message does not name it already.
            let key = text
                .lines()
                .nth(line - 1)
                .and_then(|l| l.split_once('='))
                .map(|(k, _)| k.trim())
                .filter(|k| !k.is_empty() && !k.starts_with('[') && !message.contains(*k));
            match key {
                Some(k) => anyhow!("{origin}, line {line}: {k}: {message}"),
                None => anyhow!("{origin}, line {line}: {message}"),
            }
        })?;
        // The PD ranges and ρ, γ, ε ranges, each error naming its key.
        file.apply(&RobustController::default())
            .map_err(|e| anyhow!("{origin}: {e}"))?;
        Ok(file)
    }

    /// Read and check a gains file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow!("{}: cannot read: {e}", path.display()))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// `base` with these gains in place (its nominal model kept), checked against
    /// [`RobustController::RANGES`] and [`ModelBasedPd::RANGES`].
    pub fn apply(&self, base: &RobustController) -> Result<RobustController> {
        let mut c = *base;
        c.rho = self.rho;
        c.gamma = self.gamma;
        c.epsilon = self.epsilon;
        let pd: &mut ModelBasedPd = &mut c.pd;
        for (slot, value) in [
            (&mut pd.s, self.s),
            (&mut pd.p, self.p),
            (&mut pd.d, self.d),
        ] {
            if let Some(v) = value {
                *slot = Vector2::new(v[0], v[1]);
            }
        }
        let r = RobustController::RANGES;
        let pr = ModelBasedPd::RANGES;
        for (range, v) in [(r.rho, c.rho), (r.gamma, c.gamma), (r.epsilon, c.epsilon)]
            .into_iter()
            .chain((0..2).flat_map(|i| {
                [
                    (pr.s[i], c.pd.s[i]),
                    (pr.p[i], c.pd.p[i]),
                    (pr.d[i], c.pd.d[i]),
                ]
            }))
        {
            // NaN fails every comparison: say so by name too.
            if !v.is_finite() {
                bail!("{} = {v} is not a finite number", key_of(range.name));
            }
            range.check(v)?;
        }
        Ok(c)
    }
}

impl GainsFile {
    /// `law` with these gains: NRC's all, MPD's `S`, `P`, `D`; PID has none to take.
    pub fn apply_to_law(&self, law: &ControlLaw, path: Option<&Path>) -> Result<ControlLaw> {
        let name = path.map(|p| p.display().to_string()).unwrap_or_default();
        Ok(match law {
            ControlLaw::Nrc(c) => ControlLaw::Nrc(self.apply(c)?),
            ControlLaw::Mpd(c) => ControlLaw::Mpd(
                self.apply(&RobustController {
                    pd: *c,
                    ..RobustController::default()
                })?
                .pd,
            ),
            ControlLaw::Pid(_) => {
                bail!("--gains {name}: PID takes no gains file (it sets NRC's and MPD's gains)")
            }
        })
    }
}

/// The file key of a range name (`S1` is `s[0]`, `rho` is `rho`).
fn key_of(range_name: &str) -> String {
    let mut chars = range_name.chars();
    match (chars.next(), chars.as_str().parse::<usize>()) {
        (Some(k), Ok(joint)) => format!("{}[{}]", k.to_ascii_lowercase(), joint - 1),
        _ => range_name.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gains_file_reads_back_and_bad_ones_are_named() {
        let nrc = RobustController {
            rho: 3.5,
            gamma: 0.4,
            epsilon: 0.02,
            ..RobustController::default()
        };
        let text = toml::to_string(&GainsFile::from_controller(&nrc)).unwrap();
        let back = GainsFile::from_toml_str(&text, "tuned.toml").unwrap();
        assert_eq!(back.apply(&RobustController::default()).unwrap(), nrc);

        let bad = |text: &str| {
            GainsFile::from_toml_str(text, "tuned.toml")
                .unwrap_err()
                .to_string()
        };
        let e = bad("rho = 2.0\ngamma = 1.0\n");
        assert!(e.starts_with("tuned.toml") && e.contains("epsilon"), "{e}");
        let e = bad("rho = -2.0\ngamma = 1.0\nepsilon = 1.0\n");
        assert!(e.starts_with("tuned.toml: rho = -2"), "{e}");
        let e = bad("rho = 2.0\ngamma = 1.0\nepsilon = 1.0\np = [260.0, 0.0]\n");
        assert!(e.contains("P2 = 0"), "{e}");
        let e = bad("rho = 2.0\ngamma = 1.0\nepsilon = 1.0\nkappa = 3\n");
        assert!(e.contains("line 4") && e.contains("kappa"), "{e}");
        let e = bad("rho = nan\ngamma = 1.0\nepsilon = 1.0\n");
        assert!(e.contains("rho = NaN is not a finite number"), "{e}");
        assert!(!e.contains('\n'));
    }
}
