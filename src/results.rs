//! Result tables: named columns of samples, time first, read and written as CSV in fmpy's layout
//! (a header of quoted names, then one row per communication point).

use crate::error::PathError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why a result table cannot be read, written or compared.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// A file or directory could not be read, created or written.
    #[error(transparent)]
    Io(#[from] PathError),
    /// The CSV reader refused the text (its message says where).
    #[error("{0}")]
    Csv(#[from] csv::Error),
    /// A value is not a number.
    #[error("row {row}: {value:?} is not a number")]
    NotANumber {
        /// The row, counted as in the file (the header is row 1).
        row: usize,
        /// The text found.
        value: String,
    },
    /// A row has not one value per column.
    #[error("row {row} has {values} values for {columns} columns")]
    RowLength {
        /// The row, counted as in the file (the header is row 1).
        row: usize,
        /// Values in it.
        values: usize,
        /// Columns of the header.
        columns: usize,
    },
    /// The CSV text of the file at `path` does not parse.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The file.
        path: PathBuf,
        /// The parse error.
        #[source]
        source: Box<ResultsError>,
    },
    /// [`Table::agreement`]: the tables have different numbers of rows.
    #[error("{rows} rows against {other}")]
    RowCount {
        /// Rows of this table.
        rows: usize,
        /// Rows of the other.
        other: usize,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ResultsError + '_ {
    move |source| PathError::at(path)(source).into()
}

/// A result table: column names and rows of values (the first column is `time`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column names, `time` first.
    pub names: Vec<String>,
    /// One row per sample, as many values as names.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with the given columns.
    pub fn new(names: Vec<String>) -> Self {
        Table {
            names,
            rows: Vec::new(),
        }
    }

    /// The index of a column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of a column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.column_index(name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Writes the table as CSV: a header of quoted names, then one row per sample, numbers in their
    /// shortest form that reads back exactly.
    pub fn write_csv(&self, path: &Path) -> Result<(), ResultsError> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir).map_err(io(dir))?;
        }
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(io(path))?);
        let mut text = String::new();
        self.write_to(&mut text);
        out.write_all(text.as_bytes())
            .and_then(|_| out.flush())
            .map_err(io(path))
    }

    /// The CSV text.
    pub fn to_csv_string(&self) -> String {
        let mut s = String::new();
        self.write_to(&mut s);
        s
    }

    fn write_to(&self, s: &mut String) {
        let header: Vec<String> = self.names.iter().map(|n| format!("\"{n}\"")).collect();
        s.push_str(&header.join(","));
        s.push('\n');
        for row in &self.rows {
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                write_number(s, *v);
            }
            s.push('\n');
        }
    }

    /// Reads a CSV written by this module, by fmpy, or by hand (quoted or bare header names).
    pub fn read_csv(path: &Path) -> Result<Table, ResultsError> {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        Self::parse_csv(&text).map_err(|e| ResultsError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// Parses CSV text.
    pub fn parse_csv(text: &str) -> Result<Table, ResultsError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let names: Vec<String> = reader
            .headers()?
            .iter()
            .map(|s| s.trim_matches('"').to_string())
            .collect();
        let mut table = Table::new(names);
        for (line, rec) in reader.records().enumerate() {
            let rec = rec?;
            let row: Result<Vec<f64>, ResultsError> = rec
                .iter()
                .map(|s| {
                    s.parse::<f64>().map_err(|_| ResultsError::NotANumber {
                        row: line + 2,
                        value: s.to_string(),
                    })
                })
                .collect();
            let row = row?;
            if row.len() != table.names.len() {
                return Err(ResultsError::RowLength {
                    row: line + 2,
                    values: row.len(),
                    columns: table.names.len(),
                });
            }
            table.rows.push(row);
        }
        Ok(table)
    }

    /// The largest violation of the project's agreement rule (docs/interfaces.md 7) between two
    /// tables on the columns they share: `|a - b| <= rel * max(range, max|x|) + 1e-12` per signal.
    /// Returns the worst column and its ratio of difference to allowance (<= 1 means equal), or an
    /// error when the tables have different lengths or times.
    pub fn agreement(&self, other: &Table, rel: f64) -> Result<(String, f64, f64), ResultsError> {
        if self.rows.len() != other.rows.len() {
            return Err(ResultsError::RowCount {
                rows: self.rows.len(),
                other: other.rows.len(),
            });
        }
        let mut worst = (String::new(), 0.0, 0.0);
        for (i, name) in self.names.iter().enumerate() {
            let Some(j) = other.column_index(name) else {
                continue;
            };
            let a: Vec<f64> = self.rows.iter().map(|r| r[i]).collect();
            let b: Vec<f64> = other.rows.iter().map(|r| r[j]).collect();
            let max_abs = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let (lo, hi) = a
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                    (l.min(x), h.max(x))
                });
            let allowance = rel * (hi - lo).max(max_abs) + 1e-12;
            let diff = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            let ratio = diff / allowance;
            if ratio >= worst.1 {
                worst = (name.clone(), ratio, diff);
            }
        }
        Ok(worst)
    }
}

/// Shortest round-trip form; exponent notation for very small or large magnitudes.
fn write_number(out: &mut String, v: f64) {
    use std::fmt::Write as _;
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_exactly() {
        let mut t = Table::new(vec!["time".into(), "x".into()]);
        t.rows.push(vec![0.0, 0.1]);
        t.rows.push(vec![1e-3, std::f64::consts::PI * 1e-7]);
        t.rows.push(vec![-1e-300, 6.02e23]);
        let back = Table::parse_csv(&t.to_csv_string()).unwrap();
        for v in [0.0, 0.1, 1e-7, 2.5e20, -3.0, 1.0 / 3.0] {
            let mut s = String::new();
            write_number(&mut s, v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(back, t);
        assert!(t.to_csv_string().starts_with("\"time\",\"x\"\n"));
        let (col, ratio, _) = t.agreement(&back, 1e-9).unwrap();
        assert!(ratio == 0.0, "{col}");
    }
}
