//! A TOML table reader that knows where it is in the file, so that every
//! error names the field (`legs[3].rod.mass`) and every key it was not asked
//! for is reported as unknown: a typo is never silently ignored.

use std::path::Path;

use toml::{Table, Value};

use super::error::ModelError;
use crate::math::{Mat3, Vec3};

/// A text file's contents; failing, an error naming the file.
pub(crate) fn read_text(path: &Path) -> Result<String, ModelError> {
    std::fs::read_to_string(path).map_err(|error| ModelError::Read {
        path: path.to_path_buf(),
        error,
    })
}

/// Parses TOML text; a syntax error names the file, line and column.
pub(crate) fn parse_toml(text: &str, path: &Path) -> Result<Table, ModelError> {
    text.parse()
        .map_err(|e: toml::de::Error| ModelError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })
}

/// `N` finite numbers (integers accepted), or `None`.
fn finite_numbers<const N: usize>(value: &Value) -> Option<[f64; N]> {
    let Value::Array(items) = value else {
        return None;
    };
    if items.len() != N {
        return None;
    }
    let mut out = [0.0; N];
    for (slot, item) in out.iter_mut().zip(items) {
        *slot = match item {
            Value::Float(x) if x.is_finite() => *x,
            Value::Integer(i) => *i as f64,
            _ => return None,
        };
    }
    Some(out)
}

/// One TOML table being read, with its dotted path in the file.
pub(crate) struct TableReader<'a> {
    file: &'a Path,
    path: String,
    table: &'a Table,
    asked: Vec<&'a str>,
}

impl<'a> TableReader<'a> {
    pub(crate) fn new(file: &'a Path, path: String, table: &'a Table) -> Self {
        Self {
            file,
            path,
            table,
            asked: Vec::new(),
        }
    }

    /// Dotted path of `key` in this table.
    pub(crate) fn field(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{}", self.path, key)
        }
    }

    /// An error about `key` of this table.
    pub(crate) fn error(&self, key: &str, problem: impl Into<String>) -> ModelError {
        ModelError::Field {
            path: self.file.to_path_buf(),
            field: self.field(key),
            problem: problem.into(),
        }
    }

    fn get(&mut self, key: &'a str) -> Option<&'a Value> {
        self.asked.push(key);
        self.table.get(key)
    }

    fn required(&mut self, key: &'a str, what: &str) -> Result<&'a Value, ModelError> {
        self.get(key).ok_or_else(|| {
            let hint = self
                .table
                .keys()
                .find(|k| edit_distance(k, key) <= 2)
                .map_or(String::new(), |k| {
                    format!(" (is `{k}` a typo for `{key}`?)")
                });
            self.error(key, format!("missing; expected {what}{hint}"))
        })
    }

    /// A sub-table, required.
    pub(crate) fn table(&mut self, key: &'a str) -> Result<TableReader<'a>, ModelError> {
        let value = self.required(key, "a table")?;
        self.as_table(key, value)
    }

    /// A sub-table, optional.
    pub(crate) fn optional_table(
        &mut self,
        key: &'a str,
    ) -> Result<Option<TableReader<'a>>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(value) => self.as_table(key, value).map(Some),
        }
    }

    fn as_table(&self, key: &str, value: &'a Value) -> Result<TableReader<'a>, ModelError> {
        match value {
            Value::Table(table) => Ok(TableReader::new(self.file, self.field(key), table)),
            other => Err(self.error(key, format!("expected a table, found {}", kind(other)))),
        }
    }

    /// An array of tables (`[[key]]`), required.
    pub(crate) fn tables(&mut self, key: &'a str) -> Result<Vec<TableReader<'a>>, ModelError> {
        let value = self.required(key, "an array of tables ([[legs]] blocks)")?;
        let Value::Array(items) = value else {
            return Err(self.error(
                key,
                format!("expected an array of tables, found {}", kind(value)),
            ));
        };
        items
            .iter()
            .enumerate()
            .map(|(n, item)| match item {
                Value::Table(table) => Ok(TableReader::new(
                    self.file,
                    format!("{}[{}]", self.field(key), n + 1),
                    table,
                )),
                other => Err(self.error(
                    &format!("{key}[{}]", n + 1),
                    format!("expected a table, found {}", kind(other)),
                )),
            })
            .collect()
    }

    /// An array of tables (`[[key]]`), optional.
    pub(crate) fn optional_tables(
        &mut self,
        key: &'a str,
    ) -> Result<Option<Vec<TableReader<'a>>>, ModelError> {
        if self.table.contains_key(key) {
            self.tables(key).map(Some)
        } else {
            self.asked.push(key);
            Ok(None)
        }
    }

    /// A boolean, optional.
    pub(crate) fn optional_bool(&mut self, key: &'a str) -> Result<Option<bool>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(other) => Err(self.error(
                key,
                format!("expected true or false, found {}", kind(other)),
            )),
        }
    }

    /// A positive integer count, required.
    pub(crate) fn count(&mut self, key: &'a str) -> Result<usize, ModelError> {
        match self.required(key, "a positive integer")? {
            Value::Integer(n) if *n >= 1 => {
                usize::try_from(*n).map_err(|_| self.error(key, format!("{n} is too large")))
            }
            Value::Integer(n) => Err(self.error(key, format!("must be at least 1, found {n}"))),
            other => Err(self.error(
                key,
                format!("expected a positive integer, found {}", kind(other)),
            )),
        }
    }

    /// A string, required.
    pub(crate) fn string(&mut self, key: &'a str) -> Result<&'a str, ModelError> {
        match self.required(key, "a string")? {
            Value::String(s) => Ok(s),
            other => Err(self.error(key, format!("expected a string, found {}", kind(other)))),
        }
    }

    /// A string, optional.
    pub(crate) fn optional_string(&mut self, key: &'a str) -> Result<Option<&'a str>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => {
                Err(self.error(key, format!("expected a string, found {}", kind(other))))
            }
        }
    }

    /// An array of strings, optional.
    pub(crate) fn optional_strings(
        &mut self,
        key: &'a str,
    ) -> Result<Option<Vec<&'a str>>, ModelError> {
        let Some(value) = self.get(key) else {
            return Ok(None);
        };
        let Value::Array(items) = value else {
            return Err(self.error(
                key,
                format!("expected an array of strings, found {}", kind(value)),
            ));
        };
        let mut out = Vec::with_capacity(items.len());
        for (n, item) in items.iter().enumerate() {
            match item {
                Value::String(s) => out.push(s.as_str()),
                other => {
                    return Err(self.error(
                        &format!("{key}[{n}]"),
                        format!("expected a string, found {}", kind(other)),
                    ))
                }
            }
        }
        Ok(Some(out))
    }

    /// A finite number (integers are accepted), required.
    pub(crate) fn number(&mut self, key: &'a str) -> Result<f64, ModelError> {
        let value = self.required(key, "a number")?;
        self.as_number(key, value)
    }

    /// A finite number, optional.
    pub(crate) fn optional_number(&mut self, key: &'a str) -> Result<Option<f64>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(value) => self.as_number(key, value).map(Some),
        }
    }

    /// A finite, strictly positive number, required.
    pub(crate) fn positive(&mut self, key: &'a str) -> Result<f64, ModelError> {
        let x = self.number(key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.error(key, format!("must be positive, found {x}")))
        }
    }

    /// A finite, non-negative number, optional (default 0).
    pub(crate) fn non_negative_or_zero(&mut self, key: &'a str) -> Result<f64, ModelError> {
        let x = self.optional_number(key)?.unwrap_or(0.0);
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.error(key, format!("must not be negative, found {x}")))
        }
    }

    fn as_number(&self, key: &str, value: &Value) -> Result<f64, ModelError> {
        let x = match value {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.error(key, format!("expected a number, found {}", kind(other))))
            }
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.error(key, format!("must be finite, found {x}")))
        }
    }

    /// A finite number, or a finite array of `N` numbers, optional.
    pub(crate) fn optional_number_or_array<const N: usize>(
        &mut self,
        key: &'a str,
    ) -> Result<Option<Result<f64, [f64; N]>>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(value @ Value::Array(_)) => self.numbers::<N>(key, value).map(|a| Some(Err(a))),
            Some(value) => self.as_number(key, value).map(|x| Some(Ok(x))),
        }
    }

    /// A finite array of `n <= 6` numbers (one per actuator), padded to
    /// six with `fill`, optional.
    pub(crate) fn optional_padded(
        &mut self,
        key: &'a str,
        n: usize,
        fill: f64,
    ) -> Result<Option<[f64; 6]>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(value) => self.padded(key, value, n, fill).map(Some),
        }
    }

    /// A finite array of `n <= 6` numbers, padded to six with zeros, required.
    pub(crate) fn padded_array(&mut self, key: &'a str, n: usize) -> Result<[f64; 6], ModelError> {
        let value = self.required(key, &format!("an array of {n} numbers"))?;
        self.padded(key, value, n, 0.0)
    }

    fn padded(
        &self,
        key: &str,
        value: &Value,
        n: usize,
        fill: f64,
    ) -> Result<[f64; 6], ModelError> {
        let mut out = [fill; 6];
        self.fill_numbers(key, value, &mut out[..n])?;
        Ok(out)
    }

    /// Fills `out` from an array of exactly `out.len()` finite numbers.
    fn fill_numbers(&self, key: &str, value: &Value, out: &mut [f64]) -> Result<(), ModelError> {
        let n = out.len();
        let items = match value {
            Value::Array(items) if items.len() == n => items,
            Value::Array(items) => {
                return Err(self.error(
                    key,
                    format!("expected {n} numbers, found {} values", items.len()),
                ))
            }
            other => {
                return Err(self.error(
                    key,
                    format!("expected an array of {n} numbers, found {}", kind(other)),
                ))
            }
        };
        for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
            *slot = self.as_number(&format!("{key}[{i}]"), item)?;
        }
        Ok(())
    }

    /// A finite array of `N` numbers, required.
    pub(crate) fn array<const N: usize>(&mut self, key: &'a str) -> Result<[f64; N], ModelError> {
        let value = self.required(key, &format!("an array of {N} numbers"))?;
        self.numbers::<N>(key, value)
    }

    fn numbers<const N: usize>(&self, key: &str, value: &Value) -> Result<[f64; N], ModelError> {
        // The common case without building a field name per element; the
        // path below says what is wrong otherwise.
        if let Some(x) = finite_numbers::<N>(value) {
            return Ok(x);
        }
        let mut out = [0.0; N];
        self.fill_numbers(key, value, &mut out)?;
        Ok(out)
    }

    /// A finite 3-vector `[x, y, z]`, required.
    pub(crate) fn vector(&mut self, key: &'a str) -> Result<Vec3, ModelError> {
        let value = self.required(key, "an array [x, y, z]")?;
        self.numbers::<3>(key, value).map(Vec3::from)
    }

    /// A finite 3-vector, optional.
    pub(crate) fn optional_vector(&mut self, key: &'a str) -> Result<Option<Vec3>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(value) => self.numbers::<3>(key, value).map(|v| Some(Vec3::from(v))),
        }
    }

    /// A finite array of `N` numbers, optional.
    pub(crate) fn optional_numbers<const N: usize>(
        &mut self,
        key: &'a str,
    ) -> Result<Option<[f64; N]>, ModelError> {
        match self.get(key) {
            None => Ok(None),
            Some(value) => self.numbers::<N>(key, value).map(Some),
        }
    }

    /// A finite 3x3 matrix, optional.
    pub(crate) fn optional_matrix(&mut self, key: &'a str) -> Result<Option<Mat3>, ModelError> {
        if self.table.contains_key(key) {
            self.matrix(key).map(Some)
        } else {
            self.asked.push(key);
            Ok(None)
        }
    }

    /// A finite 3x3 matrix given row-major as three rows, required.
    pub(crate) fn matrix(&mut self, key: &'a str) -> Result<Mat3, ModelError> {
        let value = self.required(
            key,
            "a 3x3 matrix [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]]",
        )?;
        let rows = match value {
            Value::Array(rows) if rows.len() == 3 => rows,
            _ => {
                return Err(self.error(
                    key,
                    "expected a 3x3 matrix written as three rows [[xx, xy, xz], [yx, yy, yz], [zx, zy, zz]]",
                ))
            }
        };
        let mut m = Mat3::zeros();
        for (r, row) in rows.iter().enumerate() {
            let row = match finite_numbers::<3>(row) {
                Some(x) => x,
                None => self.numbers::<3>(&format!("{key}[{r}]"), row)?,
            };
            for (c, x) in row.into_iter().enumerate() {
                m[(r, c)] = x;
            }
        }
        Ok(m)
    }

    /// Fails on the first key of this table that was never asked for: an
    /// unknown key, most often a typo.
    pub(crate) fn finish(self) -> Result<(), ModelError> {
        match self
            .table
            .keys()
            .find(|key| !self.asked.contains(&key.as_str()))
        {
            None => Ok(()),
            Some(key) => Err(self.error(
                key,
                format!("unknown key (known here: {})", self.asked.join(", ")),
            )),
        }
    }
}

/// Levenshtein distance, for typo hints.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(prev + usize::from(ca != *cb));
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}
