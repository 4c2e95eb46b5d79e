//! Experiment logs: reading and validating the CSV files a user records on the arm.
//!
//! A log has a header row and one row per sample: `time` (s), `q1`, `q2` (rad), `tau1`,
//! `tau2` (N·m), optionally `dq1`, `dq2` (rad/s) and the reference `qd1`, `qd2` (rad).
//! Angles may be in degrees; columns may carry other names; motor currents `i1`, `i2` may
//! stand in for the torques. Every problem found is an [`IdentifyError::Data`] naming the
//! file, the line and the column, on one line.

use scara_models::one_line;
use std::io::Read;
use std::path::Path;

use crate::error::IdentifyError;

/// Names, as written in the file's header, of the columns a log is read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnMap {
    /// Time (s).
    pub time: String,
    /// Joint angles.
    pub q: [String; 2],
    /// Joint torques.
    pub tau: [String; 2],
    /// Joint velocities, used where present.
    pub dq: [String; 2],
    /// Motor currents, read instead of torques when [`LogOptions::currents`] is set.
    pub current: [String; 2],
    /// Reference angles, kept where present (for replay and output-error refinement).
    pub reference: [String; 2],
}

impl Default for ColumnMap {
    fn default() -> Self {
        let pair = |a: &str, b: &str| [a.to_owned(), b.to_owned()];
        Self {
            time: "time".to_owned(),
            q: pair("q1", "q2"),
            tau: pair("tau1", "tau2"),
            dq: pair("dq1", "dq2"),
            current: pair("i1", "i2"),
            reference: pair("qd1", "qd2"),
        }
    }
}

impl ColumnMap {
    /// The default names with the renamings of `spec` applied: a comma-separated list of
    /// `canonical=name`, for example `q1=theta1,q2=theta2,tau1=T1`.
    ///
    /// ```
    /// use scara_identify::ColumnMap;
    /// let m = ColumnMap::parse("q1=theta1, tau2=T2")?;
    /// assert_eq!((m.q[0].as_str(), m.q[1].as_str(), m.tau[1].as_str()), ("theta1", "q2", "T2"));
    /// # Ok::<(), scara_identify::IdentifyError>(())
    /// ```
    pub fn parse(spec: &str) -> Result<Self, IdentifyError> {
        let mut map = Self::default();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (key, name) = item.split_once('=').ok_or_else(|| {
                IdentifyError::setting("columns", format!("{item:?} is not canonical=name"))
            })?;
            map.set(key.trim(), name.trim())?;
        }
        Ok(map)
    }

    /// Read column `canonical` (`time`, `q1`, `tau2`, `dq1`, `i2`, `qd1`, ...) from the
    /// column called `name` in the file.
    pub fn set(&mut self, canonical: &str, name: &str) -> Result<(), IdentifyError> {
        if name.is_empty() {
            return Err(IdentifyError::setting(
                "columns",
                format!("empty name for {canonical}"),
            ));
        }
        let slot = match canonical {
            "time" => &mut self.time,
            "q1" => &mut self.q[0],
            "q2" => &mut self.q[1],
            "tau1" => &mut self.tau[0],
            "tau2" => &mut self.tau[1],
            "dq1" => &mut self.dq[0],
            "dq2" => &mut self.dq[1],
            "i1" => &mut self.current[0],
            "i2" => &mut self.current[1],
            "qd1" => &mut self.reference[0],
            "qd2" => &mut self.reference[1],
            other => {
                return Err(IdentifyError::setting(
                    "columns",
                    format!("unknown column {other:?} (time, q1, q2, tau1, tau2, dq1, dq2, i1, i2, qd1, qd2)"),
                ))
            }
        };
        *slot = name.to_owned();
        Ok(())
    }
}

/// Motor currents instead of joint torques: `τ_i = n_i · k_t,i · i_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentScaling {
    /// Motor torque constants `k_t` (N·m/A, at the motor shaft).
    pub torque_constant: [f64; 2],
    /// Gear ratios `n` (motor turns per joint turn).
    pub gear_ratio: [f64; 2],
}

/// How a log is read and what it must satisfy.
#[derive(Debug, Clone, PartialEq)]
pub struct LogOptions {
    /// Angles (and velocities, references) are in degrees (and degrees per second).
    pub degrees: bool,
    /// Column names in the file.
    pub columns: ColumnMap,
    /// Read currents and convert them to torques, instead of reading torques.
    pub currents: Option<CurrentScaling>,
    /// Largest relative deviation of a time step from the log's median step.
    pub sampling_tolerance: f64,
    /// Fewest samples a log may have.
    pub min_samples: usize,
    /// Speed (rad/s) a joint must exceed on both sides of zero for a velocity reversal to
    /// count; below it, encoder noise at rest would count as reversals.
    pub reversal_speed: f64,
    /// Keep the reference columns `qd1, qd2` where the log has them (they are still
    /// checked). Only the output-error refinement reads them; a caller that will not
    /// refine saves their memory, 16 bytes a sample.
    pub reference: bool,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            degrees: false,
            columns: ColumnMap::default(),
            currents: None,
            sampling_tolerance: 0.02,
            min_samples: 500,
            reversal_speed: 0.01,
            reference: true,
        }
    }
}

impl LogOptions {
    fn validate(&self) -> Result<(), IdentifyError> {
        if !(self.sampling_tolerance.is_finite() && self.sampling_tolerance >= 0.0) {
            return Err(IdentifyError::setting(
                "sampling tolerance",
                "must be zero or positive",
            ));
        }
        if self.min_samples < 10 {
            return Err(IdentifyError::setting("min samples", "must be at least 10"));
        }
        if !(self.reversal_speed.is_finite() && self.reversal_speed > 0.0) {
            return Err(IdentifyError::setting("reversal speed", "must be positive"));
        }
        if let Some(c) = &self.currents {
            for v in c.torque_constant.iter().chain(&c.gear_ratio) {
                if !(v.is_finite() && *v != 0.0) {
                    return Err(IdentifyError::setting(
                        "torque constant, gear ratio",
                        "must be finite and non-zero",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// A validated experiment log in SI units: uniformly sampled, strictly increasing time,
/// with velocity reversals on both joints.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentLog {
    /// Where it came from (for messages).
    pub file: String,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Measured joint angles (rad).
    pub q: [Vec<f64>; 2],
    /// Measured joint velocities (rad/s), where the log has them.
    pub dq: Option<[Vec<f64>; 2]>,
    /// Joint torques (N·m), converted from currents where asked.
    pub tau: [Vec<f64>; 2],
    /// Reference angles (rad), where the log has them.
    pub reference: Option<[Vec<f64>; 2]>,
    /// Velocity reversals counted on each joint.
    pub reversals: [usize; 2],
}

impl ExperimentLog {
    /// Read and validate a log file.
    pub fn read(path: &Path, options: &LogOptions) -> Result<Self, IdentifyError> {
        let file = std::fs::File::open(path).map_err(|e| IdentifyError::io(path, e))?;
        Self::from_reader(file, &path.display().to_string(), options)
    }

    /// Read and validate a log from any reader; `origin` names it in errors.
    pub fn from_reader<R: Read>(
        reader: R,
        origin: &str,
        options: &LogOptions,
    ) -> Result<Self, IdentifyError> {
        options.validate()?;
        let mut csv = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let headers = csv
            .headers()
            .map_err(|e| IdentifyError::data(origin, 1, None, one_line(&e.to_string())))?
            .clone();
        // A repeated name would leave open which column is meant.
        for (k, name) in headers.iter().enumerate() {
            if headers.iter().take(k).any(|h| h == name) {
                return Err(IdentifyError::data(
                    origin,
                    1,
                    Some(name),
                    "the column name appears twice",
                ));
            }
        }
        let find = |name: &str| headers.iter().position(|h| h == name);
        let required = |name: &str| {
            find(name).ok_or_else(|| IdentifyError::data(origin, 1, Some(name), "missing column"))
        };
        let cols = &options.columns;
        let time_col = required(&cols.time)?;
        let q_cols = [required(&cols.q[0])?, required(&cols.q[1])?];
        let effort_names = match options.currents {
            Some(_) => &cols.current,
            None => &cols.tau,
        };
        let effort_cols = [required(&effort_names[0])?, required(&effort_names[1])?];
        let optional_pair = |names: &[String; 2]| match (find(&names[0]), find(&names[1])) {
            (Some(a), Some(b)) => Ok(Some([a, b])),
            (None, None) => Ok(None),
            (Some(_), None) => Err(IdentifyError::data(
                origin,
                1,
                Some(&names[1]),
                "missing column (its pair is present)",
            )),
            (None, Some(_)) => Err(IdentifyError::data(
                origin,
                1,
                Some(&names[0]),
                "missing column (its pair is present)",
            )),
        };
        let dq_cols = optional_pair(&cols.dq)?;
        let ref_cols = optional_pair(&cols.reference)?.filter(|_| options.reference);

        // Every column read, with its name for messages, whether it is an angle, and the
        // range of the signal it holds (the model crate's signal ranges; currents are
        // checked as torques once scaled, below).
        use scara_models::ranges::{Range, ANGLE, TIME, TORQUE, VELOCITY};
        let effort_range = match options.currents {
            Some(_) => Range::new("current", -1e6, 1e6, scara_models::Unit::One),
            None => TORQUE,
        };
        let mut wanted: Vec<(usize, &str, bool, Range)> = vec![
            (time_col, cols.time.as_str(), false, TIME),
            (q_cols[0], cols.q[0].as_str(), true, ANGLE),
            (q_cols[1], cols.q[1].as_str(), true, ANGLE),
            (
                effort_cols[0],
                effort_names[0].as_str(),
                false,
                effort_range,
            ),
            (
                effort_cols[1],
                effort_names[1].as_str(),
                false,
                effort_range,
            ),
        ];
        if let Some(c) = dq_cols {
            wanted.push((c[0], cols.dq[0].as_str(), true, VELOCITY));
            wanted.push((c[1], cols.dq[1].as_str(), true, VELOCITY));
        }
        if let Some(c) = ref_cols {
            wanted.push((c[0], cols.reference[0].as_str(), true, ANGLE));
            wanted.push((c[1], cols.reference[1].as_str(), true, ANGLE));
        }
        let angle_scale = if options.degrees {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        };
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
        let mut lines = Lines::default();
        // Bytes, not strings: only the cells read are checked for UTF-8, each as it is
        // parsed (a tenth of the reading of a long log).
        let mut record = csv::ByteRecord::new();
        loop {
            let more = csv.read_byte_record(&mut record).map_err(|e| {
                let line = e.position().map_or(0, |p| p.line() as usize);
                IdentifyError::data(origin, line, None, one_line(&e.to_string()))
            })?;
            if !more {
                break;
            }
            let line = record
                .position()
                .map_or(lines.rows + 2, |p| p.line() as usize);
            for (k, &(col, name, angle, range)) in wanted.iter().enumerate() {
                let bytes = record.get(col).unwrap_or(b"");
                let cell = String::from_utf8_lossy(bytes);
                let value: f64 = cell.parse().map_err(|_| {
                    IdentifyError::data(origin, line, Some(name), format!("not a number: {cell:?}"))
                })?;
                if !value.is_finite() {
                    return Err(IdentifyError::data(
                        origin,
                        line,
                        Some(name),
                        format!("not a finite number: {cell}"),
                    ));
                }
                let value = if angle { value * angle_scale } else { value };
                if !range.contains(value) {
                    return Err(IdentifyError::data(
                        origin,
                        line,
                        Some(name),
                        format!(
                            "{} is outside the range of a {} [{}, {}]",
                            scara_models::short(value),
                            range.name,
                            scara_models::short(range.min),
                            scara_models::short(range.max)
                        ),
                    ));
                }
                data[k].push(value);
            }
            lines.push(line);
        }

        // Pushed one by one, each column holds up to twice the room it needs.
        data.iter_mut().for_each(Vec::shrink_to_fit);
        let time = std::mem::take(&mut data[0]);
        let n = time.len();
        if n < options.min_samples {
            return Err(IdentifyError::data(
                origin,
                lines.last().unwrap_or(1),
                Some(&cols.time),
                format!("{n} samples, at least {} needed", options.min_samples),
            ));
        }
        for k in 1..n {
            // Cells are finite here, so `<=` is the negation of `>`.
            if time[k] <= time[k - 1] {
                return Err(IdentifyError::data(
                    origin,
                    lines.of(k),
                    Some(&cols.time),
                    format!(
                        "time {} does not increase (previous {})",
                        time[k],
                        time[k - 1]
                    ),
                ));
            }
        }
        let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
        // The median step: the middle order statistic, without sorting every step.
        let middle = steps.len() / 2;
        let dt = *steps.select_nth_unstable_by(middle, f64::total_cmp).1;
        for k in 1..n {
            let step = time[k] - time[k - 1];
            if (step - dt).abs() > options.sampling_tolerance * dt {
                return Err(IdentifyError::data(
                    origin,
                    lines.of(k),
                    Some(&cols.time),
                    format!(
                        "uneven sampling: step {step:.6e} s against the median {dt:.6e} s (tolerance {} %)",
                        100.0 * options.sampling_tolerance
                    ),
                ));
            }
        }

        let mut it = data.into_iter().skip(1);
        let mut next = || it.next().unwrap_or_default();
        let q = [next(), next()];
        let mut tau = [next(), next()];
        if let Some(c) = options.currents {
            for (i, joint) in tau.iter_mut().enumerate() {
                let gain = c.torque_constant[i] * c.gear_ratio[i];
                joint.iter_mut().for_each(|v| *v *= gain);
            }
        }
        let dq = dq_cols.map(|_| [next(), next()]);
        let reference = ref_cols.map(|_| [next(), next()]);

        let mut reversals = [0; 2];
        for i in 0..2 {
            reversals[i] = count_reversals(&q[i], dt, options.reversal_speed);
            if reversals[i] == 0 {
                return Err(IdentifyError::data(
                    origin,
                    lines.of(0),
                    Some(&cols.q[i]),
                    format!(
                        "no velocity reversal of joint {} in lines {}–{} (speed threshold {} rad/s): \
                         the reversal friction term cannot be identified",
                        i + 1,
                        lines.of(0),
                        lines.of(n - 1),
                        options.reversal_speed
                    ),
                ));
            }
        }
        Ok(Self {
            file: origin.to_owned(),
            time,
            q,
            dq,
            tau,
            reference,
            reversals,
        })
    }

    /// The sampling period (s): the mean step, which validation has held near every step.
    pub fn sample_period(&self) -> f64 {
        (self.time[self.time.len() - 1] - self.time[0]) / (self.time.len() - 1) as f64
    }

    /// Samples `range` of the log as a log of their own, named as the log (a fit on part
    /// of a long log). The reversals are not counted again.
    pub(crate) fn segment(&self, range: std::ops::Range<usize>) -> ExperimentLog {
        let cut = |v: &Vec<f64>| v[range.clone()].to_vec();
        ExperimentLog {
            file: self.file.clone(),
            time: cut(&self.time),
            q: self.q.each_ref().map(cut),
            dq: self.dq.as_ref().map(|d| d.each_ref().map(cut)),
            tau: self.tau.each_ref().map(cut),
            reference: self.reference.as_ref().map(|r| r.each_ref().map(cut)),
            reversals: self.reversals,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether the log has no samples (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Samples `range` of the log as a log of their own (`name` for messages), its
    /// reversals counted again with the reversal speed of `options`; the checks fit the
    /// two halves of a log separately.
    pub fn slice(&self, range: std::ops::Range<usize>, name: &str, options: &LogOptions) -> Self {
        let cut = |v: &[f64]| v[range.clone()].to_vec();
        let q = [cut(&self.q[0]), cut(&self.q[1])];
        let dt = self.sample_period();
        Self {
            file: name.to_owned(),
            time: cut(&self.time),
            reversals: [0, 1].map(|i| count_reversals(&q[i], dt, options.reversal_speed)),
            q,
            dq: self.dq.as_ref().map(|d| [cut(&d[0]), cut(&d[1])]),
            tau: [cut(&self.tau[0]), cut(&self.tau[1])],
            reference: self.reference.as_ref().map(|r| [cut(&r[0]), cut(&r[1])]),
        }
    }

    /// Write the log in the input format (SI units, default column names). The reference
    /// columns are written where the log has them; velocities are not written.
    pub fn write_csv<W: std::io::Write>(&self, out: W) -> Result<(), csv::Error> {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time", "q1", "q2", "tau1", "tau2"];
        if self.reference.is_some() {
            header.extend(["qd1", "qd2"]);
        }
        w.write_record(&header)?;
        let mut row = Vec::with_capacity(header.len());
        for k in 0..self.len() {
            row.clear();
            row.push(format!("{:.6}", self.time[k]));
            row.push(format!("{:.12e}", self.q[0][k]));
            row.push(format!("{:.12e}", self.q[1][k]));
            row.push(format!("{:.9e}", self.tau[0][k]));
            row.push(format!("{:.9e}", self.tau[1][k]));
            if let Some(r) = &self.reference {
                row.push(format!("{:.12e}", r[0][k]));
                row.push(format!("{:.12e}", r[1][k]));
            }
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    }
}

/// Velocity reversals of a sampled angle: sign changes of a 20 ms central-difference
/// velocity, with hysteresis at ±`speed` so that noise at rest does not count.
fn count_reversals(q: &[f64], dt: f64, speed: f64) -> usize {
    let half = ((0.01 / dt).round() as usize).max(1);
    let mut last_sign = 0i8;
    let mut count = 0;
    for k in half..q.len().saturating_sub(half) {
        let v = (q[k + half] - q[k - half]) / (2.0 * half as f64 * dt);
        let sign = if v > speed {
            1
        } else if v < -speed {
            -1
        } else {
            0
        };
        if sign != 0 {
            if last_sign != 0 && sign != last_sign {
                count += 1;
            }
            last_sign = sign;
        }
    }
    count
}

/// The file line of each data row, kept as the rows where the line runs ahead of the row
/// count (a quoted cell spanning lines): one entry per such place rather than one per
/// row.
#[derive(Debug, Default)]
struct Lines {
    /// Rows read.
    rows: usize,
    /// `(first row, line of that row − row)` wherever that difference changes.
    offsets: Vec<(usize, usize)>,
}

impl Lines {
    fn push(&mut self, line: usize) {
        let offset = line - self.rows;
        if self.offsets.last().is_none_or(|&(_, o)| o != offset) {
            self.offsets.push((self.rows, offset));
        }
        self.rows += 1;
    }

    /// The line of row `k` (0-based).
    fn of(&self, k: usize) -> usize {
        let i = self.offsets.partition_point(|&(row, _)| row <= k);
        k + self.offsets[i.max(1) - 1].1
    }

    fn last(&self) -> Option<usize> {
        self.rows.checked_sub(1).map(|k| self.of(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A valid log: both joints swing as sines, torques follow.
    fn good_log(n: usize) -> String {
        let mut s = String::from("time,q1,q2,tau1,tau2\n");
        for k in 0..n {
            let t = k as f64 * 1e-3;
            s += &format!(
                "{t},{},{},{},{}\n",
                (3.0 * t).sin(),
                0.5 * (5.0 * t).cos(),
                t,
                -t
            );
        }
        s
    }

    fn read(text: &str) -> Result<ExperimentLog, IdentifyError> {
        ExperimentLog::from_reader(text.as_bytes(), "log.csv", &LogOptions::default())
    }

    fn error_of(text: &str) -> String {
        read(text).unwrap_err().to_string()
    }

    /// Replace line `line` (1-based) of `text`.
    fn with_line(text: &str, line: usize, new: &str) -> String {
        let mut lines: Vec<&str> = text.lines().collect();
        lines[line - 1] = new;
        lines.join("\n") + "\n"
    }

    #[test]
    fn a_good_log_is_read_with_its_reversals() {
        let log = read(&good_log(3000)).unwrap();
        assert_eq!(log.len(), 3000);
        assert!((log.sample_period() - 1e-3).abs() < 1e-12);
        // sin 3t over 3 s reverses at t = π/6, π/2, 5π/6; cos 5t at kπ/5, k = 1..4.
        assert_eq!(log.reversals, [3, 4]);
        assert!(log.dq.is_none() && log.reference.is_none());
    }

    #[test]
    fn missing_column_names_header_line_and_column() {
        let text = good_log(600).replace("tau2", "torque2");
        assert_eq!(
            error_of(&text),
            "log.csv, line 1, column tau2: missing column"
        );
    }

    #[test]
    fn non_numeric_cell_names_line_and_column() {
        let text = with_line(&good_log(600), 11, "0.009,0.1,abc,0.2,0.3");
        assert_eq!(
            error_of(&text),
            "log.csv, line 11, column q2: not a number: \"abc\""
        );
    }

    #[test]
    fn a_repeated_column_and_a_cell_beyond_the_signal_range_are_refused() {
        let text = good_log(600).replace("time,q1,q2,tau1,tau2", "time,q1,q2,tau1,tau1");
        assert_eq!(
            error_of(&text),
            "log.csv, line 1, column tau1: the column name appears twice"
        );
        let text = with_line(&good_log(600), 9, "0.007,0.1,0.2,1e308,0.3");
        let e = error_of(&text);
        assert!(
            e.starts_with("log.csv, line 9, column tau1: 1e308 is outside the range of a torque"),
            "{e}"
        );
        let text = with_line(&good_log(600), 9, "0.007,1e308,0.2,0.1,0.3");
        assert!(error_of(&text).contains("column q1"));
    }

    #[test]
    fn nan_names_line_and_column() {
        let text = with_line(&good_log(600), 7, "0.005,0.1,0.2,NaN,0.3");
        let e = error_of(&text);
        assert!(
            e.starts_with("log.csv, line 7, column tau1: not a finite number"),
            "{e}"
        );
    }

    #[test]
    fn time_going_back_names_its_line() {
        let text = with_line(&good_log(600), 21, "0.0175,0.1,0.2,0.3,0.4");
        let e = error_of(&text);
        assert!(
            e.starts_with("log.csv, line 21, column time: time 0.0175 does not increase"),
            "{e}"
        );
    }

    #[test]
    fn uneven_sampling_names_its_line() {
        let text = with_line(&good_log(600), 31, "0.02915,0.1,0.2,0.3,0.4");
        let e = error_of(&text);
        assert!(
            e.starts_with("log.csv, line 31, column time: uneven sampling"),
            "{e}"
        );
        let lenient = LogOptions {
            sampling_tolerance: 0.9,
            ..LogOptions::default()
        };
        assert!(ExperimentLog::from_reader(text.as_bytes(), "log.csv", &lenient).is_ok());
    }

    #[test]
    fn too_few_samples_is_an_error() {
        let e = error_of(&good_log(100));
        assert_eq!(
            e,
            "log.csv, line 101, column time: 100 samples, at least 500 needed"
        );
    }

    #[test]
    fn a_log_without_reversals_is_rejected() {
        let mut s = String::from("time,q1,q2,tau1,tau2\n");
        for k in 0..2000 {
            let t = k as f64 * 1e-3;
            s += &format!("{t},{},{},0,0\n", 0.2 * t, (4.0 * t).sin());
        }
        let e = error_of(&s);
        assert!(
            e.starts_with("log.csv, line 2, column q1: no velocity reversal of joint 1"),
            "{e}"
        );
    }

    #[test]
    fn short_row_names_its_line() {
        let text = with_line(&good_log(600), 5, "0.003,0.1,0.2");
        let e = error_of(&text);
        assert!(e.starts_with("log.csv, line 5:"), "{e}");
    }

    #[test]
    fn degrees_mapping_and_currents_are_converted() {
        let mut s = String::from("t,a1,a2,i1,i2,qd1,qd2\n");
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            let (a1, a2) = (30.0 * (6.0 * t).sin(), 20.0 * (8.0 * t).cos());
            s += &format!("{t},{a1},{a2},1.5,-2.0,{a1},{a2}\n");
        }
        let options = LogOptions {
            degrees: true,
            columns: ColumnMap::parse("time=t,q1=a1,q2=a2").unwrap(),
            currents: Some(CurrentScaling {
                torque_constant: [0.1, 0.05],
                gear_ratio: [50.0, 30.0],
            }),
            ..LogOptions::default()
        };
        let log = ExperimentLog::from_reader(s.as_bytes(), "deg.csv", &options).unwrap();
        let expected = 30.0 * (6.0_f64 * 0.5).sin() * std::f64::consts::PI / 180.0;
        assert!((log.q[0][500] - expected).abs() < 1e-12);
        assert!((log.tau[0][3] - 7.5).abs() < 1e-12 && (log.tau[1][3] + 3.0).abs() < 1e-12);
        assert!((log.reference.as_ref().unwrap()[1][10] - log.q[1][10]).abs() < 1e-15);
        assert!(ColumnMap::parse("q3=x").is_err());
    }

    #[test]
    fn reference_columns_are_kept_only_when_asked() {
        let mut s = String::from("time,q1,q2,tau1,tau2,qd1,qd2\n");
        for k in 0..1000 {
            let t = k as f64 * 1e-3;
            let (a, b) = ((6.0 * t).sin(), (8.0 * t).cos());
            s += &format!("{t},{a},{b},0.1,0.2,{a},{b}\n");
        }
        assert!(read(&s).unwrap().reference.is_some());
        let lean = LogOptions {
            reference: false,
            ..LogOptions::default()
        };
        let log = ExperimentLog::from_reader(s.as_bytes(), "lean.csv", &lean).unwrap();
        assert!(log.reference.is_none());
        // A broken pair is still an error.
        let broken = s.replace("qd2", "other");
        assert!(ExperimentLog::from_reader(broken.as_bytes(), "b.csv", &lean).is_err());
    }

    #[test]
    fn written_logs_read_back() {
        let log = read(&good_log(800)).unwrap();
        let mut buf = Vec::new();
        log.write_csv(&mut buf).unwrap();
        let back =
            ExperimentLog::from_reader(buf.as_slice(), "back.csv", &LogOptions::default()).unwrap();
        assert!((back.q[1][400] - log.q[1][400]).abs() < 1e-12);
        assert_eq!(back.len(), 800);
    }
}
