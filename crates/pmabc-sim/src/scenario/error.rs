//! Errors of scenario parsing and validation, and locating them in the source text.
//!
//! Every error names the TOML key path it concerns (`vehicle.m_o`,
//! `events.payload[1].mass`, `controller.switches.di.sigma`). When the source text is known,
//! the key path is looked up in it to give a line and column; for parse errors the TOML
//! parser's own span gives the location and the key path is recovered from the span.

use std::fmt;
use std::ops::Range;

/// One problem with a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError {
    /// TOML key path of the offending value (empty when the problem is not tied to a key,
    /// for example a syntax error).
    pub key: String,
    /// What is wrong and what is allowed, as a full sentence that names the key, e.g.
    /// `vehicle.m_o = -1 is not allowed (must be finite and > 0)`.
    pub message: String,
    /// Byte range in the source text, when known.
    pub span: Option<Range<usize>>,
    /// 1-based (line, column) of the span start, when known.
    pub line_col: Option<(usize, usize)>,
}

impl ScenarioError {
    /// An error about a key, without location.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
            span: None,
            line_col: None,
        }
    }

    /// The standard "`key = value` is not allowed (must be …)" error.
    pub fn value(
        key: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl fmt::Display,
    ) -> Self {
        let key = key.into();
        let message = format!("{key} = {value} is not allowed (must be {allowed})");
        Self::new(key, message)
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some((l, c)) = self.line_col {
            write!(f, "line {l}, column {c}: ")?;
        }
        f.write_str(&self.message)
    }
}

/// All problems found in one scenario (at least one).
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioErrors {
    /// Where the scenario came from (a file path or `builtin S1`), when known.
    pub origin: Option<String>,
    /// The problems, in file order where known.
    pub errors: Vec<ScenarioError>,
}

impl ScenarioErrors {
    /// Wrap a list of errors.
    pub fn new(errors: Vec<ScenarioError>) -> Self {
        Self {
            origin: None,
            errors,
        }
    }

    /// Set the origin shown in front of every message.
    pub fn with_origin(mut self, origin: impl Into<String>) -> Self {
        self.origin = Some(origin.into());
        self
    }

    /// Fill in spans and line/column numbers from the source text the scenario was parsed
    /// from, by looking up each error's key path. Keys listed in `skip` (values that were
    /// replaced after parsing, e.g. from the command line) are not located.
    pub fn locate(mut self, source: &str, skip: &[&str]) -> Self {
        let doc = toml_edit::ImDocument::parse(source).ok();
        for e in &mut self.errors {
            if e.span.is_none() && !e.key.is_empty() && !skip.contains(&e.key.as_str()) {
                if let Some(doc) = &doc {
                    e.span = span_of_key(doc.as_table(), &e.key);
                }
            }
            if let Some(s) = &e.span {
                e.line_col = Some(line_col(source, s.start));
            }
        }
        self.errors
            .sort_by_key(|e| e.span.as_ref().map_or(usize::MAX, |s| s.start));
        self
    }

    /// True when some error concerns `key` (exactly) or a key below it.
    pub fn mentions(&self, key: &str) -> bool {
        self.errors
            .iter()
            .any(|e| e.key == key || e.key.starts_with(&format!("{key}.")))
    }
}

impl fmt::Display for ScenarioErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.errors.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            match (&self.origin, e.line_col) {
                (Some(o), Some((l, c))) => write!(f, "{o}:{l}:{c}: {}", e.message)?,
                (Some(o), None) => write!(f, "{o}: {}", e.message)?,
                (None, _) => write!(f, "{e}")?,
            }
        }
        Ok(())
    }
}

impl std::error::Error for ScenarioErrors {}

impl From<ScenarioError> for ScenarioErrors {
    fn from(e: ScenarioError) -> Self {
        Self::new(vec![e])
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..floor_char_boundary(source, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// One segment of a key path: a key, optionally followed by array indices (`payload[1]`).
fn segments(path: &str) -> Vec<(&str, Vec<usize>)> {
    path.split('.')
        .map(|seg| {
            let (name, rest) = seg.split_once('[').map_or((seg, ""), |(n, r)| (n, r));
            let idx = if rest.is_empty() {
                Vec::new()
            } else {
                format!("[{rest}")
                    .split(['[', ']'])
                    .filter(|s| !s.is_empty())
                    .filter_map(|s| s.parse().ok())
                    .collect()
            };
            (name, idx)
        })
        .collect()
}

#[derive(Clone, Copy)]
enum Node<'a> {
    Item(&'a toml_edit::Item),
    Value(&'a toml_edit::Value),
    Table(&'a toml_edit::Table),
}

impl<'a> Node<'a> {
    fn child(&self, key: &str) -> Option<(Option<Range<usize>>, Node<'a>)> {
        let lookup_table =
            |t: &'a toml_edit::Table| t.get_key_value(key).map(|(k, v)| (k.span(), Node::Item(v)));
        match *self {
            Node::Table(t) => lookup_table(t),
            Node::Item(toml_edit::Item::Table(t)) => lookup_table(t),
            Node::Item(toml_edit::Item::Value(v)) | Node::Value(v) => match v {
                toml_edit::Value::InlineTable(t) => {
                    t.get_key_value(key).map(|(k, v)| (k.span(), Node::Item(v)))
                }
                _ => None,
            },
            _ => None,
        }
    }

    fn index(&self, i: usize) -> Option<Node<'a>> {
        match *self {
            Node::Item(toml_edit::Item::ArrayOfTables(a)) => a.get(i).map(Node::Table),
            Node::Item(toml_edit::Item::Value(toml_edit::Value::Array(a)))
            | Node::Value(toml_edit::Value::Array(a)) => a.get(i).map(Node::Value),
            _ => None,
        }
    }

    fn span(&self) -> Option<Range<usize>> {
        match self {
            Node::Item(i) => i.span(),
            Node::Value(v) => v.span(),
            Node::Table(t) => t.span(),
        }
    }
}

/// Span of the value at a key path, or of the deepest existing prefix (so an error about a
/// value inherited from a preset points at the table that set the preset).
pub fn span_of_key(root: &toml_edit::Table, path: &str) -> Option<Range<usize>> {
    let mut node = Node::Table(root);
    let mut best: Option<Range<usize>> = None;
    for (name, idx) in segments(path) {
        let Some((key_span, child)) = node.child(name) else {
            break;
        };
        node = child;
        best = node.span().or(key_span).or(best);
        let mut ok = true;
        for i in idx {
            match node.index(i) {
                Some(n) => {
                    node = n;
                    best = node.span().or(best);
                }
                None => {
                    ok = false;
                    break;
                }
            }
        }
        if !ok {
            break;
        }
    }
    best
}

/// The key path of the deepest key or value whose span contains `offset` (used to name the
/// key of a parse error, whose span the TOML parser reports).
pub fn key_at(source: &str, offset: usize) -> Option<String> {
    let doc = toml_edit::ImDocument::parse(source).ok()?;
    let mut path = String::new();
    walk_table(doc.as_table(), offset, &mut path)
        .then_some(path)
        .filter(|p| !p.is_empty())
}

/// The key path at `offset` read from the text alone, for sources that do not parse (a
/// duplicate key, say): the bare key starting at `offset` (followed by `=`), under the last
/// table header before it (`[a.b]`, or `[[a.b]]` with its index).
pub fn key_from_text(source: &str, offset: usize) -> Option<String> {
    let offset = floor_char_boundary(source, offset.min(source.len()));
    let rest = &source[offset..];
    let is_key = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    let len = rest.find(|c: char| !is_key(c)).unwrap_or(rest.len());
    if len == 0 || !rest[len..].trim_start_matches([' ', '\t']).starts_with('=') {
        return None;
    }
    let key = &rest[..len];
    let mut header: Option<String> = None;
    let mut arrays: Vec<String> = Vec::new();
    for line in source[..offset].lines() {
        let l = line.trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|x| x.split("]]").next()) {
            let name = name.trim().to_owned();
            let i = arrays.iter().filter(|a| **a == name).count();
            arrays.push(name.clone());
            header = Some(format!("{name}[{i}]"));
        } else if let Some(name) = l.strip_prefix('[').and_then(|x| x.split(']').next()) {
            header = Some(name.trim().to_owned());
        }
    }
    Some(match header {
        Some(h) if !h.is_empty() => format!("{h}.{key}"),
        _ => key.to_owned(),
    })
}

fn contains(span: Option<Range<usize>>, offset: usize) -> bool {
    span.is_some_and(|s| s.start <= offset && offset < s.end.max(s.start + 1))
}

fn push(path: &mut String, key: &str) {
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(key);
}

fn walk_table(t: &toml_edit::Table, offset: usize, path: &mut String) -> bool {
    for (k, item) in t.iter() {
        let key_span = t.key(k).and_then(|key| key.span());
        let base = path.len();
        push(path, k);
        if walk_item(item, offset, path) || contains(key_span, offset) {
            return true;
        }
        path.truncate(base);
    }
    // A table header `[a.b]` whose key holds the offset has no entry in the parent's key
    // spans; report the table itself.
    contains(t.span(), offset)
}

fn walk_item(item: &toml_edit::Item, offset: usize, path: &mut String) -> bool {
    match item {
        toml_edit::Item::Table(t) => walk_table(t, offset, path),
        toml_edit::Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                let base = path.len();
                path.push_str(&format!("[{i}]"));
                if walk_table(t, offset, path) {
                    return true;
                }
                path.truncate(base);
            }
            false
        }
        toml_edit::Item::Value(v) => walk_value(v, offset, path),
        toml_edit::Item::None => false,
    }
}

fn walk_value(v: &toml_edit::Value, offset: usize, path: &mut String) -> bool {
    match v {
        toml_edit::Value::InlineTable(t) => {
            for (k, item) in t.iter() {
                let key_span = t.key(k).and_then(|key| key.span());
                let base = path.len();
                push(path, k);
                if walk_value(item, offset, path) || contains(key_span, offset) {
                    return true;
                }
                path.truncate(base);
            }
            contains(v.span(), offset)
        }
        toml_edit::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let base = path.len();
                path.push_str(&format!("[{i}]"));
                if walk_value(x, offset, path) {
                    return true;
                }
                path.truncate(base);
            }
            contains(v.span(), offset)
        }
        _ => contains(v.span(), offset),
    }
}
