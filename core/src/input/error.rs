//! The error for a case file that cannot be used.

use std::fmt;

/// What is wrong with a case file, and where.
///
/// Displayed as ``<message> in <file> line <n> (key `<path>`); <hint>``: what is wrong,
/// where, then what is allowed (the hint, last).
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file.
    pub file: String,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// Dotted key path, if known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
    /// What is allowed, or the nearest name (shown after the location).
    pub hint: Option<String>,
}

impl InputError {
    /// The error for `text`, written as dusty's messages are, ``<what is wrong>; <what is
    /// allowed>``: the part after the first `; ` becomes the hint.
    pub fn new(
        file: impl Into<String>,
        line: Option<usize>,
        key: Option<String>,
        text: &str,
    ) -> Self {
        let (message, hint) = match text.split_once("; ") {
            Some((m, h)) => (m.to_string(), Some(h.to_string())),
            None => (text.to_string(), None),
        };
        Self {
            file: file.into(),
            line,
            key,
            message,
            hint,
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} in {}", self.message, self.file)?;
        if let Some(l) = self.line {
            write!(f, " line {l}")?;
        }
        if let Some(k) = &self.key {
            write!(f, " (key `{k}`)")?;
        }
        if let Some(h) = &self.hint {
            write!(f, "; {h}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hint_is_a_field_and_comes_after_the_location() {
        let e = InputError::new(
            "case.toml",
            Some(7),
            Some("collisions.sampler".into()),
            "unknown sampler `brid`; the nearest is `bird` (known: bird, centers, isotropic)",
        );
        assert_eq!(e.message, "unknown sampler `brid`");
        assert_eq!(
            e.hint.as_deref(),
            Some("the nearest is `bird` (known: bird, centers, isotropic)")
        );
        assert_eq!(
            e.to_string(),
            "unknown sampler `brid` in case.toml line 7 (key `collisions.sampler`); the nearest \
             is `bird` (known: bird, centers, isotropic)"
        );
        let plain = InputError::new("case.toml", None, None, "the case file is empty");
        assert_eq!(plain.hint, None);
        assert_eq!(plain.to_string(), "the case file is empty in case.toml");
    }
}
