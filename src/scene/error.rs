//! Errors in scene files, located at the file, line, column and field (rendered by miette).

use super::Scene;
use std::path::{Path, PathBuf};

impl Scene {
    /// An error in a field of the scene text, located in the text.
    pub fn field_error(file: &Path, text: &str, field: &str, message: String) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            source: text.to_string(),
            span: locate_field(text, field),
            field: Some(field.to_string()),
            message,
        }
    }
}

/// A scene that cannot be used: where and why. Renders with the source line (miette).
#[derive(Debug)]
pub struct SceneError {
    /// The scene file.
    pub file: PathBuf,
    /// Its text (empty when it could not be read).
    pub source: String,
    /// Byte offset and length of the offending text, when known.
    pub span: Option<(usize, usize)>,
    /// Path of the offending field (`solver.courant`, `blocks[1]`), for semantic errors.
    pub field: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl SceneError {
    /// A scene file that cannot be read as text.
    pub fn unreadable(file: &Path, error: &std::io::Error) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            source: String::new(),
            span: None,
            field: None,
            message: format!("cannot read the scene file: {error}"),
        }
    }

    /// 1-based line and column of the error, when known.
    pub fn line_col(&self) -> Option<(usize, usize)> {
        let (offset, _) = self.span?;
        let mut offset = offset.min(self.source.len());
        while !self.source.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.source[..offset];
        let line = before.matches('\n').count() + 1;
        // Columns count characters, as RON's own positions do (see `offset_of`).
        let col = before[before.rfind('\n').map_or(0, |i| i + 1)..].chars().count() + 1;
        Some((line, col))
    }
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.line_col() {
            write!(f, ":{line}:{col}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

impl miette::Diagnostic for SceneError {
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.span.map(|_| &self.source as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let (offset, len) = self.span?;
        let label = self.field.clone().unwrap_or_else(|| "here".into());
        Some(Box::new(std::iter::once(miette::LabeledSpan::new(
            Some(label),
            offset,
            len,
        ))))
    }
}

/// Byte offset of a 1-based (line, column) position, clamped to the text.
pub(super) fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (k, l) in text.split_inclusive('\n').enumerate() {
        if k + 1 == line {
            let col_bytes: usize = l.chars().take(col.saturating_sub(1)).map(char::len_utf8).sum();
            return (offset + col_bytes).min(text.len());
        }
        offset += l.len();
    }
    text.len()
}

/// Finds a field path such as `solver.courant` or `blocks[1]` in RON text: each name is
/// searched as `name:` after the previous one; an index `[k]` then skips to the k-th
/// element of the list. Returns the span of the last name found (or the list element).
fn locate_field(text: &str, path: &str) -> Option<(usize, usize)> {
    // Search the code only: a name in a comment or a string is not a key. The blanked text
    // has the same byte offsets as `text`.
    let code = blank_comments_and_strings(text);
    let text = code.as_str();
    let mut from = 0;
    let mut found = None;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((name, rest)) => (name, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let at = find_key(text, name, from)?;
        found = Some((at, name.len()));
        from = at + name.len();
        if let Some(k) = index {
            let element = nth_list_element(text, from, k)?;
            found = Some((element, 1));
            from = element;
        }
    }
    found
}

/// Offset of `name` used as a key (`name:`, not inside a longer identifier) at or after
/// `from`.
fn find_key(text: &str, name: &str, from: usize) -> Option<usize> {
    let mut start = from;
    while let Some(rel) = text.get(start..)?.find(name) {
        let at = start + rel;
        let before_ok = text[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        let after = text[at + name.len()..].trim_start();
        if before_ok && after.starts_with(':') {
            return Some(at);
        }
        start = at + name.len();
    }
    None
}

/// Offset of the first character of the k-th element of the list that opens after `from`.
fn nth_list_element(text: &str, from: usize, k: usize) -> Option<usize> {
    let open = from + text[from..].find('[')?;
    let (mut depth, mut index, mut in_element) = (0usize, 0usize, false);
    for (rel, c) in text[open..].char_indices() {
        let at = open + rel;
        let starts_element =
            depth == 1 && !in_element && !c.is_whitespace() && !matches!(c, ',' | ']' | ')' | '}');
        if starts_element {
            if index == k {
                return Some(at);
            }
            in_element = true;
        }
        match c {
            '[' | '(' | '{' => depth += 1,
            ']' | ')' | '}' => {
                depth -= 1;
                if depth == 0 {
                    return None;
                }
            }
            ',' if depth == 1 => {
                in_element = false;
                index += 1;
            }
            _ => {}
        }
    }
    None
}

/// `text` with the contents of comments, strings and character literals replaced by spaces
/// (newlines kept), so that byte offsets and lines are unchanged. Block comments nest, as
/// in RON; raw strings (`r"..."`, `r#"..."#`) are recognised.
fn blank_comments_and_strings(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = bytes.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for b in &mut out[from..to] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    };
    let is_ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                let end = bytes[i..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(bytes.len(), |n| i + n);
                blank(&mut out, i, end);
                i = end;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                let (mut j, mut level) = (i + 2, 1);
                while j < bytes.len() && level > 0 {
                    if bytes[j..].starts_with(b"/*") {
                        level += 1;
                        j += 2;
                    } else if bytes[j..].starts_with(b"*/") {
                        level -= 1;
                        j += 2;
                    } else {
                        j += 1;
                    }
                }
                blank(&mut out, i, j);
                i = j;
            }
            b'r' if i == 0
                || !is_ident(bytes[i - 1])
                || (bytes[i - 1] == b'b' && (i < 2 || !is_ident(bytes[i - 2]))) =>
            {
                let hashes = bytes[i + 1..].iter().take_while(|&&b| b == b'#').count();
                if bytes.get(i + 1 + hashes) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let open = i + 2 + hashes;
                let mut close = vec![b'"'];
                close.extend(std::iter::repeat_n(b'#', hashes));
                let end = bytes[open..]
                    .windows(close.len())
                    .position(|w| w == close.as_slice())
                    .map_or(bytes.len(), |n| open + n);
                blank(&mut out, open, end);
                i = (end + close.len()).min(bytes.len());
            }
            quote @ (b'"' | b'\'') => {
                let mut j = i + 1;
                while j < bytes.len() && bytes[j] != quote {
                    j += if bytes[j] == b'\\' { 2 } else { 1 };
                }
                let end = j.min(bytes.len());
                blank(&mut out, i + 1, end);
                i = end + 1;
            }
            _ => i += 1,
        }
    }
    // Only whole multi-byte characters were replaced (comments and strings are bounded by
    // ASCII delimiters), so the result is still UTF-8.
    String::from_utf8(out).expect("blanking keeps UTF-8")
}
