//! [`ScenarioError`]: every problem of a scenario file, naming the key (dotted path) and the
//! line (1-based) it is on.

use std::ops::Range;

/// A scenario that cannot be loaded or evaluated: `file:line: key: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {key}: {message}", file, line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ScenarioError {
    /// The file (as given) or the name given for a string (`<string>`).
    pub file: String,
    /// The key at fault, dotted (`sampling.x.count`), or a section name.
    pub key: String,
    /// The 1-based line of the key or value, where known.
    pub line: Option<usize>,
    /// What is wrong, with the value found.
    pub message: String,
}

/// Where a problem is in the text: the key and the byte span of its value.
pub(crate) struct Source<'a> {
    pub(crate) text: &'a str,
    pub(crate) file: &'a str,
}

impl Source<'_> {
    /// The 1-based line of byte offset `at`.
    pub(crate) fn line_of(&self, at: usize) -> usize {
        let at = at.min(self.text.len());
        self.text.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1
    }

    /// An error at `key`, on the line of `span` (none for an empty span at 0: a value the
    /// file did not give).
    pub(crate) fn error(&self, key: impl Into<String>, span: Option<Range<usize>>, message: impl Into<String>) -> ScenarioError {
        let line = span.filter(|s| !(s.start == 0 && s.end == 0)).map(|s| self.line_of(s.start));
        ScenarioError { file: self.file.to_owned(), key: key.into(), line, message: message.into() }
    }

    /// A deserialization error of the `toml` crate: its span gives the line and the key path
    /// ([`key_at`]); "missing field `x`" and "unknown field `x`" name the field.
    pub(crate) fn toml_error(&self, e: &toml::de::Error) -> ScenarioError {
        let span = e.span();
        let message = e.message().trim().to_owned();
        let mut key = span.as_ref().map(|s| key_at(self.text, s.start)).unwrap_or_default();
        if let Some(field) = backticked_after(&message, "missing field ") {
            key = if key.is_empty() { field.to_owned() } else { format!("{key}.{field}") };
        }
        if key.is_empty() {
            key = span.as_ref().and_then(|s| key_on_line(self.text, s.start)).unwrap_or_else(|| "(document)".to_owned());
        }
        self.error(key, span, message)
    }
}

/// For a syntax error (no parsed tree): the key written on the line of byte `at`, after the
/// table header above it (`[task]` then `accel = = 1` gives `task.accel`).
fn key_on_line(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("").trim();
    let bare = |k: &str| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    let header = text[..start].lines().rev().map(str::trim).find(|l| l.starts_with('[')).map(|h| h.trim_matches(['[', ']', ' ']).to_owned());
    if line.starts_with('[') {
        return Some(line.trim_matches(['[', ']', ' ']).to_owned()).filter(|k| bare(k));
    }
    let left = line.split('=').next().unwrap_or("").trim();
    if !bare(left) {
        return header.filter(|h| bare(h));
    }
    Some(match header {
        Some(h) if bare(&h) => format!("{h}.{left}"),
        _ => left.to_owned(),
    })
}

fn backticked_after<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    rest.split('`').next()
}

/// The dotted key path of the innermost key or value whose span holds byte `at`; for a
/// position inside no value (a table header `[sampling]`, a table missing a field) the last key
/// that starts before it at each level.
pub(crate) fn key_at(text: &str, at: usize) -> String {
    let Ok(doc) = toml::de::DeTable::parse(text) else { return String::new() };
    let mut path = Vec::new();
    walk_table(doc.get_ref(), at, &mut path);
    path.join(".")
}

fn walk_table(table: &toml::de::DeTable<'_>, at: usize, path: &mut Vec<String>) {
    let holds = |s: Range<usize>| s.start <= at && at < s.end.max(s.start + 1);
    let mut best: Option<(&toml::Spanned<toml::de::DeString<'_>>, &toml::Spanned<toml::de::DeValue<'_>>)> = None;
    for (k, v) in table.iter() {
        if holds(k.span()) || holds(v.span()) {
            best = Some((k, v));
            break;
        }
        if k.span().start <= at && best.is_none_or(|(b, _)| b.span().start < k.span().start) {
            best = Some((k, v));
        }
    }
    let Some((k, v)) = best else { return };
    path.push(k.get_ref().to_string());
    match v.get_ref() {
        toml::de::DeValue::Table(t) => walk_table(t, at, path),
        toml::de::DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                if holds(item.span()) {
                    if let Some(last) = path.last_mut() {
                        last.push_str(&format!("[{i}]"));
                    }
                    if let toml::de::DeValue::Table(t) = item.get_ref() {
                        walk_table(t, at, path);
                    }
                    break;
                }
            }
        }
        _ => {}
    }
}
