//! Reading a case file: TOML text -> [`Case`], with errors that name the file, the line,
//! the key and what is allowed.

use super::case::Case;
use super::error::InputError;
use crate::build::ParamError;
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A case read from a file.
#[derive(Debug)]
pub struct LoadedCase {
    /// The case, not yet resolved.
    pub case: Case,
    /// The file it came from.
    pub path: PathBuf,
    /// Its text, to locate later errors.
    pub text: String,
}

impl LoadedCase {
    /// The file's name as messages show it.
    pub fn label(&self) -> String {
        self.path.display().to_string()
    }

    /// The folder of the file (relative file names in the case are relative to it).
    pub fn dir(&self) -> &Path {
        self.path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
    }

    /// The file's name without its extension.
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into())
    }

    /// An input error for a parameter error, with the line of its key.
    pub fn locate(&self, e: &ParamError) -> InputError {
        InputError::new(
            self.label(),
            line_of_path(&self.text, &e.key),
            Some(e.key.clone()),
            &e.message,
        )
    }
}

/// Reads and parses a case file.
pub fn load(path: &Path) -> Result<LoadedCase, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        InputError::new(
            path.display().to_string(),
            None,
            None,
            &format!("cannot read the case file: {e}"),
        )
    })?;
    let case = parse(&text, &path.display().to_string())?;
    Ok(LoadedCase {
        case,
        path: path.to_path_buf(),
        text,
    })
}

/// Parses case-file text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<Case, InputError> {
    let blank = text
        .lines()
        .all(|l| l.trim().is_empty() || l.trim_start().starts_with('#'));
    if blank {
        return Err(InputError::new(
            file,
            None,
            None,
            "the case file is empty; a case needs at least [run], [domain] and [particles] \
             (see cases/box_free.toml)",
        ));
    }
    let mut root = DeTable::parse(text).map_err(|e| {
        InputError::new(
            file,
            e.span().map(|s| line_of(text, s.start)),
            None,
            &format!("invalid TOML: {}", e.message().trim()),
        )
    })?;
    type_first(root.get_mut());
    let given = root.get_ref().clone();
    let case = Case::deserialize(toml::de::Deserializer::from(root))
        .map_err(|e| from_serde(text, file, e.message(), e.span()))?;
    // serde reads a fixed-size array ([x, y, z]) from the first elements of a longer one
    // and drops the rest: every array of the file must come back whole
    if let Ok(toml::Value::Table(read)) = toml::Value::try_from(&case)
        && let Some((key, span, given, kept)) = cut_array(&given, &read, "")
    {
        return Err(InputError::new(
            file,
            Some(line_of(text, span.start)),
            Some(key),
            &format!(
                "has {given} elements, but it takes {kept}{}",
                if kept == 3 { " (x, y, z)" } else { "" }
            ),
        ));
    }
    Ok(case)
}

/// The first array of `given` (the file's tables) that `read` (the case as read, written
/// back) holds with fewer elements: its key path, span, and both lengths.
fn cut_array(
    given: &DeTable<'_>,
    read: &toml::Table,
    path: &str,
) -> Option<(String, Range<usize>, usize, usize)> {
    for (k, v) in given.iter() {
        let key = join(path, k.get_ref());
        let Some(r) = read.get(k.get_ref().as_ref()) else {
            continue;
        };
        if let Some(found) = cut_value(v, r, &key) {
            return Some(found);
        }
    }
    None
}

fn cut_value(
    given: &Spanned<DeValue<'_>>,
    read: &toml::Value,
    key: &str,
) -> Option<(String, Range<usize>, usize, usize)> {
    match (given.get_ref(), read) {
        (DeValue::Table(t), toml::Value::Table(r)) => cut_array(t, r, key),
        (DeValue::Array(a), toml::Value::Array(r)) => {
            if r.len() < a.len() {
                return Some((key.to_string(), given.span(), a.len(), r.len()));
            }
            a.iter()
                .zip(r)
                .enumerate()
                .find_map(|(i, (x, y))| cut_value(x, y, &format!("{key}[{i}]")))
        }
        _ => None,
    }
}

/// Puts the `type` key first in every table, so that plugin tables deserialize straight
/// from the file (typetag reads the tag first) and errors keep their exact position.
fn type_first(t: &mut DeTable<'_>) {
    if t.keys().any(|k| k.get_ref() == "type")
        && t.keys().next().is_some_and(|k| k.get_ref() != "type")
    {
        let old = std::mem::take(t);
        let (ty, rest): (Vec<_>, Vec<_>) =
            old.into_iter().partition(|(k, _)| k.get_ref() == "type");
        t.extend(ty);
        t.extend(rest);
    }
    for (_, v) in t.iter_mut() {
        type_first_value(v.get_mut());
    }
}

fn type_first_value(v: &mut DeValue<'_>) {
    match v {
        DeValue::Table(t) => type_first(t),
        DeValue::Array(a) => {
            for x in a.iter_mut() {
                type_first_value(x.get_mut());
            }
        }
        _ => {}
    }
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Splits the `in `a.b`` lines that toml appends to a message when an error crosses a
/// type-erased boundary (a plugin) from the message itself; returns the message and the
/// key path relative to the plugin's table (innermost keys come first in the text).
pub(crate) fn split_key_lines(message: &str) -> (String, Option<String>) {
    let mut text = Vec::new();
    let mut keys = Vec::new();
    for line in message.lines() {
        let l = line.trim();
        match l.strip_prefix("in `").and_then(|r| r.strip_suffix('`')) {
            Some(k) => keys.push(k.to_string()),
            None if l.is_empty() => {}
            None => text.push(l),
        }
    }
    keys.reverse();
    let rel = (!keys.is_empty()).then(|| keys.join("."));
    (text.join(" "), rel)
}

/// Turns a serde error (message and span) into an input error with the key path.
fn from_serde(text: &str, file: &str, message: &str, span: Option<Range<usize>>) -> InputError {
    let (message, rel) = split_key_lines(message);
    let root = DeTable::parse(text).ok();
    let (mut path, mut line) = match (&root, &span) {
        (Some(root), Some(span)) => {
            // an empty span at the start is the document's own (a top-level key is
            // missing): no table holds it, though a table whose header opens the file
            // would contain it
            let (p, l) = if span.is_empty() && span.start == 0 {
                (String::new(), None)
            } else {
                path_at(root.get_ref(), span, text)
            };
            (
                Some(p),
                Some(l.unwrap_or_else(|| line_of(text, span.start))),
            )
        }
        (_, Some(span)) => (None, Some(line_of(text, span.start))),
        _ => (None, None),
    };
    if let (Some(root), Some(p), Some(r)) = (&root, &path, &rel) {
        let full = join(p, r);
        if let Some(l) = line_of_path_in(root.get_ref(), &full, text) {
            line = Some(l);
        }
        path = Some(full);
    }
    let message = rewrite_serde(&message);
    // Point at the key the message is about, inside the table the span designates.
    let named = backticked(&message);
    if let (Some(root), Some(p), Some(k)) = (&root, &path, named) {
        let about_key =
            message.starts_with("unknown key `") || message.starts_with("missing key `");
        let about_type = crate::registry::Kind::ALL
            .iter()
            .any(|kind| message.starts_with(&format!("unknown {kind} `")));
        let key = if about_type {
            Some("type")
        } else if about_key {
            Some(k)
        } else {
            None
        };
        if let Some(k) = key {
            let full = if p == k || p.ends_with(&format!(".{k}")) {
                p.clone()
            } else {
                join(p, k)
            };
            if let Some(l) = line_of_path_in(root.get_ref(), &full, text) {
                line = Some(l);
            }
            path = Some(full);
        }
    }
    InputError::new(file, line, path.filter(|p| !p.is_empty()), &message)
}

fn join(p: &str, k: &str) -> String {
    if p.is_empty() {
        k.to_string()
    } else {
        format!("{p}.{k}")
    }
}

/// The first `...` quoted name in a message.
fn backticked(m: &str) -> Option<&str> {
    let a = m.find('`')?;
    let b = m[a + 1..].find('`')?;
    Some(&m[a + 1..a + 1 + b])
}

/// serde's generic messages in the words of a case file.
fn rewrite_serde(m: &str) -> String {
    if let Some(rest) = m.strip_prefix("unknown field `") {
        let (key, tail) = rest.split_once('`').unwrap_or((rest, ""));
        return format!(
            "unknown key `{key}`; allowed keys: {}",
            crate::registry::allowed_list(tail)
        );
    }
    if let Some(rest) = m.strip_prefix("missing field `") {
        let key = rest.split('`').next().unwrap_or(rest);
        return format!("missing key `{key}`");
    }
    if let Some(rest) = m.strip_prefix("unknown variant `") {
        let (v, tail) = rest.split_once('`').unwrap_or((rest, ""));
        return format!(
            "unknown value `{v}`; allowed: {}",
            crate::registry::allowed_list(tail)
        );
    }
    if let Some(rest) = m.strip_prefix("invalid value: integer `-") {
        let v = rest.split('`').next().unwrap_or(rest);
        return format!("-{v} is not allowed; this key takes a whole number >= 0");
    }
    m.replace("expected u64", "expected a whole number >= 0")
}

/// The dotted key path of the innermost value whose span contains `span`, and the line of
/// its key.
fn path_at(root: &DeTable<'_>, span: &Range<usize>, text: &str) -> (String, Option<usize>) {
    let mut path = String::new();
    let mut line = None;
    if !walk_table(root, span, text, &mut path, &mut line) {
        path.clear();
        line = None;
    }
    (path, line)
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end.max(outer.start + 1)
}

/// Searches every table (a `[table]` header's span covers only the header, so the
/// search looks inside every table rather than trusting its span).
fn walk_table(
    t: &DeTable<'_>,
    span: &Range<usize>,
    text: &str,
    path: &mut String,
    line: &mut Option<usize>,
) -> bool {
    for (k, v) in t.iter() {
        let len = path.len();
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(k.get_ref());
        if contains(&k.span(), span) {
            *line = Some(line_of(text, k.span().start));
            return true;
        }
        let saved = *line;
        *line = Some(line_of(text, k.span().start));
        if walk_value(v.get_ref(), span, text, path, line) {
            return true;
        }
        if contains(&v.span(), span) {
            return true;
        }
        *line = saved;
        path.truncate(len);
    }
    false
}

fn walk_value(
    v: &DeValue<'_>,
    span: &Range<usize>,
    text: &str,
    path: &mut String,
    line: &mut Option<usize>,
) -> bool {
    match v {
        DeValue::Table(t) => walk_table(t, span, text, path, line),
        DeValue::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                let saved = *line;
                *line = Some(line_of(text, x.span().start));
                if walk_value(x.get_ref(), span, text, path, line) || contains(&x.span(), span) {
                    return true;
                }
                *line = saved;
                path.truncate(len);
            }
            false
        }
        _ => false,
    }
}

/// The line of the key at a dotted path (`collisions.model.restitution`,
/// `species[1].diameter`); the line of the nearest enclosing key that exists if the key
/// itself does not (a default that was filled in).
pub fn line_of_path(text: &str, path: &str) -> Option<usize> {
    let root = DeTable::parse(text).ok()?;
    line_of_path_in(root.get_ref(), path, text)
}

fn line_of_path_in(root: &DeTable<'_>, path: &str, text: &str) -> Option<usize> {
    let mut line = None;
    let mut cur: Option<&Spanned<DeValue<'_>>> = None;
    let mut table: Option<&DeTable<'_>> = Some(root);
    for seg in path.split('.') {
        let (name, index) = match seg.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (seg, None),
        };
        let t = match (table, cur) {
            (Some(t), _) => t,
            (None, Some(v)) => match v.get_ref() {
                DeValue::Table(t) => t,
                _ => return line,
            },
            _ => return line,
        };
        let Some((k, v)) = t.iter().find(|(k, _)| k.get_ref() == name) else {
            return line;
        };
        line = Some(line_of(text, k.span().start));
        let mut v = v;
        if let Some(i) = index {
            match v.get_ref() {
                DeValue::Array(a) => match a.get(i) {
                    Some(x) => {
                        line = Some(line_of(text, x.span().start));
                        v = x;
                    }
                    None => return line,
                },
                _ => return line,
            }
        }
        cur = Some(v);
        table = None;
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_of_path_finds_nested_keys() {
        let text = "[run]\ndt = 1\n\n[collisions]\ntype = \"x\"\nmodel = { type = \"h\", e = 1 }\n[[species]]\nd = 1\n[[species]]\nd = 2\n";
        assert_eq!(line_of_path(text, "run.dt"), Some(2));
        assert_eq!(line_of_path(text, "collisions.type"), Some(5));
        assert_eq!(line_of_path(text, "collisions.model.e"), Some(6));
        assert_eq!(line_of_path(text, "species[1].d"), Some(10));
        // a missing key: the line of its table
        assert_eq!(line_of_path(text, "collisions.factor"), Some(4));
    }
}
