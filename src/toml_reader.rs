//! Strict reading of TOML tables: every value is checked for its type, every error names the file
//! and the key, and keys nobody asked for are an error (never silently ignored).

use std::collections::BTreeSet;
use std::path::Path;

/// One error line: `file: key `k`: problem`.
///
/// Where the problem is a typed error of a lower layer (a reset schedule's, a grid's), [`KeyError::cause`]
/// keeps it for callers that match on it. It is not the [`std::error::Error::source`]: `problem` already
/// holds its message, so an error chain (`anyhow`'s `{:#}`) would print it twice.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{file}: {}{problem}", if key.is_empty() { String::new() } else { format!("key `{key}`: ") })]
pub struct KeyError {
    /// The file, as its path was given.
    pub file: String,
    /// The dotted key at fault (`criteria.delay.values`, `robots[0].model`); empty: the file as a whole.
    pub key: String,
    /// What is wrong, phrased to follow the key (`expected a number, found string`).
    pub problem: String,
    cause: Option<std::sync::Arc<dyn std::error::Error + Send + Sync>>,
}

impl KeyError {
    /// The error at `key` of `file` (`key` empty: the file as a whole).
    pub fn new(file: impl Into<String>, key: impl Into<String>, problem: impl Into<String>) -> Self {
        KeyError { file: file.into(), key: key.into(), problem: problem.into(), cause: None }
    }

    /// The error at `key` of `file` that `cause` describes (its message is the problem).
    pub fn caused_by(
        file: impl Into<String>,
        key: impl Into<String>,
        cause: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        let problem = cause.to_string();
        KeyError { file: file.into(), key: key.into(), problem, cause: Some(std::sync::Arc::new(cause)) }
    }

    /// The typed error behind the problem, if there is one.
    pub fn cause(&self) -> Option<&(dyn std::error::Error + Send + Sync + 'static)> {
        self.cause.as_deref()
    }
}

/// Equal when they say the same (file, key, problem), whatever their causes' types.
impl PartialEq for KeyError {
    fn eq(&self, other: &Self) -> bool {
        (&self.file, &self.key, &self.problem) == (&other.file, &other.key, &other.problem)
    }
}

/// Reads one table of a TOML file, remembering which keys were consumed.
pub struct TableReader<'a> {
    /// The file the table was read from, named in every error.
    pub file: String,
    /// Dotted prefix of this table inside the file (empty at the top level).
    pub prefix: String,
    table: &'a toml::Table,
    used: BTreeSet<String>,
}

/// Parse a TOML file into a table.
pub fn read_table(path: &Path) -> Result<toml::Table, KeyError> {
    let file = path.display().to_string();
    let text = crate::io::read_input_to_string(path)
        .map_err(|e| KeyError::new(file.clone(), "", format!("cannot read: {e}")))?;
    text.parse::<toml::Table>().map_err(|e| KeyError::new(file, "", format!("not valid TOML: {}", e.message())))
}

impl<'a> TableReader<'a> {
    /// A reader of the top-level `table` of `file`, no key read yet.
    pub fn new(file: impl Into<String>, table: &'a toml::Table) -> Self {
        TableReader { file: file.into(), prefix: String::new(), table, used: BTreeSet::new() }
    }

    /// The full dotted key name for messages.
    pub fn key_name(&self, key: &str) -> String {
        if self.prefix.is_empty() || key.is_empty() {
            format!("{}{key}", self.prefix)
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    /// The error `problem` at `key` of this table (named with its full dotted name).
    pub fn error(&self, key: &str, problem: impl Into<String>) -> KeyError {
        KeyError::new(self.file.clone(), self.key_name(key), problem)
    }

    fn get(&mut self, key: &str) -> Option<&'a toml::Value> {
        self.used.insert(key.to_string());
        self.table.get(key)
    }

    /// The raw value at `key`, marking it as read.
    pub fn raw(&mut self, key: &str) -> Option<&'a toml::Value> {
        self.get(key)
    }

    /// Whether `key` is present, without marking it as read.
    pub fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    fn number(&self, key: &str, v: &toml::Value) -> Result<f64, KeyError> {
        match v {
            toml::Value::Float(f) if f.is_finite() => Ok(*f),
            toml::Value::Float(f) => Err(self.error(key, format!("expected a finite number, found {f}"))),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(self.error(key, format!("expected a number, found {}", other.type_str()))),
        }
    }

    /// The number at `key` (an integer is taken as a float), `None` when absent; an error when it is
    /// not a number or not finite.
    pub fn opt_f64(&mut self, key: &str) -> Result<Option<f64>, KeyError> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => self.number(key, v).map(Some),
        }
    }

    /// [`TableReader::opt_f64`] for a required key: absent is an error too.
    pub fn f64(&mut self, key: &str) -> Result<f64, KeyError> {
        self.opt_f64(key)?.ok_or_else(|| self.error(key, "missing (expected a number)"))
    }

    /// The non-negative integer at `key`, `None` when absent; a float or a negative integer is an error.
    pub fn opt_u64(&mut self, key: &str) -> Result<Option<u64>, KeyError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Integer(i)) if *i >= 0 => Ok(Some(*i as u64)),
            Some(other) => Err(self.error(key, format!("expected a non-negative integer, found {other}"))),
        }
    }

    /// The string at `key`, `None` when absent; any other type is an error.
    pub fn opt_str(&mut self, key: &str) -> Result<Option<&'a str>, KeyError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s.as_str())),
            Some(other) => Err(self.error(key, format!("expected a string, found {}", other.type_str()))),
        }
    }

    /// [`TableReader::opt_str`] for a required key: absent is an error too.
    pub fn str(&mut self, key: &str) -> Result<&'a str, KeyError> {
        self.opt_str(key)?.ok_or_else(|| self.error(key, "missing (expected a string)"))
    }

    /// The boolean at `key`, `None` when absent; any other type is an error.
    pub fn opt_bool(&mut self, key: &str) -> Result<Option<bool>, KeyError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Boolean(b)) => Ok(Some(*b)),
            Some(other) => Err(self.error(key, format!("expected true or false, found {}", other.type_str()))),
        }
    }

    /// An array of numbers, of length `len` when given.
    pub fn opt_f64_array(&mut self, key: &str, len: Option<usize>) -> Result<Option<Vec<f64>>, KeyError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let toml::Value::Array(items) = v else {
            return Err(self.error(key, format!("expected an array of numbers, found {}", v.type_str())));
        };
        let values = items.iter().map(|item| self.number(key, item)).collect::<Result<Vec<_>, _>>()?;
        if let Some(n) = len {
            if values.len() != n {
                return Err(self.error(key, format!("expected {n} numbers, found {}", values.len())));
            }
        }
        Ok(Some(values))
    }

    /// The array of strings at `key`, `None` when absent; an error when it is not an array or an item
    /// is not a string.
    pub fn opt_str_array(&mut self, key: &str) -> Result<Option<Vec<&'a str>>, KeyError> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let err = || self.error(key, format!("expected an array of strings, found {v}"));
        let toml::Value::Array(items) = v else { return Err(err()) };
        items.iter().map(|i| i.as_str().ok_or_else(err)).collect::<Result<Vec<_>, _>>().map(Some)
    }

    /// A sub-table, read by its own strict reader.
    pub fn opt_table(&mut self, key: &str) -> Result<Option<TableReader<'a>>, KeyError> {
        match self.get(key) {
            None => Ok(None),
            Some(toml::Value::Table(t)) => Ok(Some(TableReader {
                file: self.file.clone(),
                prefix: self.key_name(key),
                table: t,
                used: BTreeSet::new(),
            })),
            Some(other) => Err(self.error(key, format!("expected a table, found {}", other.type_str()))),
        }
    }

    /// The whole table, for callers that iterate over its keys (reading through it marks nothing).
    pub fn table(&self) -> &'a toml::Table {
        self.table
    }

    /// Fail on any key that was not read.
    pub fn finish(self) -> Result<(), KeyError> {
        match self.table.keys().find(|k| !self.used.contains(*k)) {
            Some(k) => Err(self.error(k, "unknown key")),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_reading() {
        let t: toml::Table = "a = 1\nb = \"x\"\nc = [1, 2.5]\n[f]\nalpha = 0.3\n".parse().unwrap();
        let mut r = TableReader::new("c.toml", &t);
        assert_eq!(r.f64("a").unwrap(), 1.0);
        assert_eq!(r.f64("b").unwrap_err().to_string(), "c.toml: key `b`: expected a number, found string");
        assert_eq!(
            r.opt_f64_array("c", Some(3)).unwrap_err().to_string(),
            "c.toml: key `c`: expected 3 numbers, found 2"
        );
        let mut f = r.opt_table("f").unwrap().unwrap();
        assert_eq!(f.f64("beta").unwrap_err().to_string(), "c.toml: key `f.beta`: missing (expected a number)");
        assert_eq!(f.finish().unwrap_err().to_string(), "c.toml: key `f.alpha`: unknown key");
        assert!(r.finish().is_ok());
        let mut r = TableReader::new("c.toml", &t);
        r.f64("a").unwrap();
        assert!(r.finish().unwrap_err().to_string().contains("unknown key"));
    }
}
