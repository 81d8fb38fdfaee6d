//! Input time series for the master: a table of signals over time, read from CSV.
//!
//! The CSV has a header row; the first column is time (non-decreasing), every other column one
//! signal named like the input it feeds (`name`, or `instance.name` to pick one instance).
//! Real inputs are interpolated linearly between rows, Integer and Boolean inputs hold the value
//! of the last row at or before the time; before the first row and after the last the end values
//! hold. Two rows with the same time make a jump; at that time the later row applies.

use std::path::Path;

use super::error::{CosimError, Result};

/// Signals sampled at common times (serde: the FMU state of the maneuver FMU carries one).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct InputTable {
    names: Vec<String>,
    times: Vec<f64>,
    /// One vector per signal, as long as `times`.
    columns: Vec<Vec<f64>>,
}

impl InputTable {
    /// A table from named columns over `times`; checks lengths, finiteness and that time does
    /// not decrease.
    pub fn new(names: Vec<String>, times: Vec<f64>, columns: Vec<Vec<f64>>) -> Result<InputTable> {
        if names.len() != columns.len() {
            return Err(CosimError::Config(format!(
                "input table: {} names for {} columns",
                names.len(),
                columns.len()
            )));
        }
        if times.is_empty() {
            return Err(CosimError::Config("input table: no rows".into()));
        }
        for (name, column) in names.iter().zip(&columns) {
            if column.len() != times.len() {
                return Err(CosimError::Config(format!(
                    "input table: column '{name}' has {} values for {} times",
                    column.len(),
                    times.len()
                )));
            }
            if let Some(i) = column.iter().position(|v| !v.is_finite()) {
                return Err(CosimError::Config(format!(
                    "input table: column '{name}' row {} is not a finite number",
                    i + 1
                )));
            }
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(CosimError::Config(format!(
                "input table: time in row {} is not finite",
                i + 1
            )));
        }
        if let Some(i) = times.windows(2).position(|w| w[1] < w[0]) {
            return Err(CosimError::Config(format!(
                "input table: time decreases from {} to {} (rows {} and {})",
                times[i],
                times[i + 1],
                i + 1,
                i + 2
            )));
        }
        Ok(InputTable {
            names,
            times,
            columns,
        })
    }

    /// Reads a CSV file (header row, time first).
    pub fn from_csv(path: impl AsRef<Path>) -> Result<InputTable> {
        let path = path.as_ref();
        let err = |message: String| CosimError::Csv {
            path: path.to_path_buf(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| err(e.to_string()))?;
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| err(e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        if header.len() < 2 {
            return Err(err(
                "needs a header with time first and at least one signal column".into(),
            ));
        }
        let names = header[1..].to_vec();
        let mut times = Vec::new();
        let mut columns = vec![Vec::new(); names.len()];
        for (row, record) in reader.records().enumerate() {
            let record = record.map_err(|e| err(e.to_string()))?;
            let line = row + 2;
            let number = |col: usize| -> Result<f64> {
                let text = record.get(col).unwrap_or("");
                text.parse::<f64>().map_err(|_| {
                    err(format!(
                        "line {line}, column '{}': '{text}' is not a number",
                        header[col]
                    ))
                })
            };
            times.push(number(0)?);
            for (c, column) in columns.iter_mut().enumerate() {
                column.push(number(c + 1)?);
            }
        }
        InputTable::new(names, times, columns).map_err(|e| match e {
            CosimError::Config(message) => err(message),
            other => other,
        })
    }

    /// The breakpoint times, non-decreasing (a time given twice is a jump).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The signal names (header without the time column).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The index of the row that applies at `t` (the last row with time ≤ t), `None` before the
    /// first row.
    fn row_at(&self, t: f64) -> Option<usize> {
        self.times.partition_point(|&x| x <= t).checked_sub(1)
    }

    /// The row that applies at `t`, for [`InputTable::interpolate_row`] and
    /// [`InputTable::hold_row`]: the master looks it up once per step for all columns instead of
    /// once per column and call (issue 11).
    pub fn row(&self, t: f64) -> Row {
        Row(self.row_at(t))
    }

    /// Signal `column` at `t`, interpolated linearly (held beyond the ends). `column` indexes
    /// [`InputTable::names`]; an index out of range panics.
    pub fn interpolate(&self, column: usize, t: f64) -> f64 {
        self.interpolate_row(column, self.row(t), t)
    }

    /// [`InputTable::interpolate`] with `row` = [`InputTable::row`] of `t`.
    #[inline]
    pub fn interpolate_row(&self, column: usize, row: Row, t: f64) -> f64 {
        let values = &self.columns[column];
        match row.0 {
            None => values[0],
            Some(i) if i + 1 >= self.times.len() => values[i],
            Some(i) => {
                let (t0, t1) = (self.times[i], self.times[i + 1]);
                // t1 > t ≥ t0 here, so the division is safe.
                values[i] + (values[i + 1] - values[i]) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// Signal `column` at `t`, held from the last row at or before `t` (zero-order hold).
    /// `column` indexes [`InputTable::names`]; an index out of range panics.
    pub fn hold(&self, column: usize, t: f64) -> f64 {
        self.hold_row(column, self.row(t))
    }

    /// [`InputTable::hold`] with `row` = [`InputTable::row`] of `t`.
    #[inline]
    pub fn hold_row(&self, column: usize, row: Row) -> f64 {
        self.columns[column][row.0.unwrap_or(0)]
    }
}

/// The row of an [`InputTable`] that applies at some time ([`InputTable::row`]): the last one at or
/// before it, `None` before the first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Row(Option<usize>);

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> InputTable {
        InputTable::new(
            vec!["u".into()],
            vec![0.0, 1.0, 1.0, 2.0],
            vec![vec![0.0, 1.0, 3.0, 5.0]],
        )
        .unwrap()
    }

    #[test]
    fn interpolates_linearly_with_jumps_and_held_ends() {
        let t = table();
        assert_eq!(t.interpolate(0, -1.0), 0.0);
        assert_eq!(t.interpolate(0, 0.25), 0.25);
        assert_eq!(t.interpolate(0, 0.999), 0.999);
        assert_eq!(t.interpolate(0, 1.0), 3.0);
        assert_eq!(t.interpolate(0, 1.5), 4.0);
        assert_eq!(t.interpolate(0, 9.0), 5.0);
        assert_eq!(t.hold(0, 0.5), 0.0);
        assert_eq!(t.hold(0, 1.5), 3.0);
    }

    #[test]
    fn rejects_decreasing_time() {
        let e =
            InputTable::new(vec!["u".into()], vec![0.0, 2.0, 1.0], vec![vec![0.0; 3]]).unwrap_err();
        assert!(e.to_string().contains("decreases"), "{e}");
    }

    #[test]
    fn reads_csv_and_reports_bad_cells() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("in.csv");
        std::fs::write(&good, "\"time\",\"u\"\n0,0\n1,2\n").unwrap();
        let t = InputTable::from_csv(&good).unwrap();
        assert_eq!(t.names(), ["u"]);
        assert_eq!(t.interpolate(0, 0.5), 1.0);
        let bad = dir.path().join("bad.csv");
        std::fs::write(&bad, "time,u\n0,0\n1,x\n").unwrap();
        let e = InputTable::from_csv(&bad).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("'x'"), "{e}");
    }
}
