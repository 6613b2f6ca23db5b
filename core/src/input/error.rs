//! The error for a case file that cannot be used.

use std::fmt;

/// What is wrong with a case file, and where.
///
/// Displayed as ``<message> in <file> line <n> (key `<path>`); <hint>``: the location goes
/// before the first `; ` of the message, so that the hint (what is allowed, the nearest
/// name) comes last.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file.
    pub file: String,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// Dotted key path, if known.
    pub key: Option<String>,
    /// What is wrong; a hint may follow after `; `.
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (head, tail) = match self.message.split_once("; ") {
            Some((h, t)) => (h, Some(t)),
            None => (self.message.as_str(), None),
        };
        write!(f, "{head} in {}", self.file)?;
        if let Some(l) = self.line {
            write!(f, " line {l}")?;
        }
        if let Some(k) = &self.key {
            write!(f, " (key `{k}`)")?;
        }
        if let Some(t) = tail {
            write!(f, "; {t}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}
