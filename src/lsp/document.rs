//! One open document: its text, the line index that converts between byte offsets and
//! LSP positions (UTF-16 code units), and what the checker said about it.

use crate::check::Outcome;
use crate::syntax::ast::{File, Span};
use lsp_types::{Position, Range};
use std::path::PathBuf;

use super::symbols::{DefKind, SymbolIndex};

/// Byte offsets of line starts. A line ends at `\n`, `\r\n` or a lone `\r`, as LSP counts
/// lines.
#[derive(Debug, Clone)]
pub(crate) struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    pub(crate) fn new(text: &str) -> LineIndex {
        let bytes = text.as_bytes();
        let mut starts = vec![0];
        for (i, b) in bytes.iter().enumerate() {
            match b {
                b'\n' => starts.push(i + 1),
                b'\r' if bytes.get(i + 1) != Some(&b'\n') => starts.push(i + 1),
                _ => {}
            }
        }
        LineIndex { starts }
    }

    /// The LSP position of byte `offset` (clamped to the text and to a char boundary).
    pub(crate) fn position(&self, text: &str, offset: usize) -> Position {
        let mut offset = offset.min(text.len());
        while offset > 0 && !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self.starts.partition_point(|&s| s <= offset) - 1;
        let start = self.starts[line];
        let character: usize = text[start..offset].chars().map(char::len_utf16).sum();
        Position::new(to_u32(line), to_u32(character))
    }

    /// The byte offset of an LSP position: a character past the end of its line is the
    /// line's end, a line past the last is the end of the text, and a position inside a
    /// surrogate pair is the start of its character.
    pub(crate) fn offset(&self, text: &str, pos: Position) -> usize {
        let line = pos.line as usize;
        let Some(&start) = self.starts.get(line) else {
            return text.len();
        };
        let end = self.starts.get(line + 1).copied().unwrap_or(text.len());
        let mut units = 0usize;
        for (i, ch) in text[start..end].char_indices() {
            if ch == '\n' || ch == '\r' {
                return start + i;
            }
            let next = units + ch.len_utf16();
            if next > pos.character as usize {
                return start + i;
            }
            units = next;
        }
        end
    }

    pub(crate) fn range(&self, text: &str, span: Span) -> Range {
        Range::new(
            self.position(text, span.start),
            self.position(text, span.end),
        )
    }
}

fn to_u32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// An open `.gear` document and its analysis, recomputed on every change.
pub(crate) struct Document {
    pub text: String,
    pub lines: LineIndex,
    /// The AST when the text parses.
    pub ast: Option<File>,
    /// What `gear check` gives for this text: the same checker, with the table files
    /// read beside the document when it is a file on disk.
    pub outcome: Outcome,
    pub symbols: SymbolIndex,
    /// The names in scope for completion: from this text, or from the last text that
    /// parsed while this one does not.
    pub names: Vec<(String, DefKind)>,
}

impl Document {
    /// The document for `text`; `previous` gives the names in scope while `text` does not
    /// parse.
    pub(crate) fn new(
        text: String,
        path: Option<&PathBuf>,
        previous: Option<&Document>,
    ) -> Document {
        let lines = LineIndex::new(&text);
        let ast = crate::syntax::parse(&text).ok();
        let mut outcome = crate::check::check_source(&text, &crate::check::Options::default());
        if let Some(p) = path {
            crate::check::load_tables_beside(&mut outcome, p);
        }
        let symbols = ast.as_ref().map(SymbolIndex::build).unwrap_or_default();
        let names = match (&ast, previous) {
            (None, Some(p)) => p.names.clone(),
            _ => names_in_scope(&symbols, outcome.model.as_ref()),
        };
        Document {
            text,
            lines,
            ast,
            outcome,
            symbols,
            names,
        }
    }

    pub(crate) fn range(&self, span: Span) -> Range {
        self.lines.range(&self.text, span)
    }

    pub(crate) fn offset(&self, pos: Position) -> usize {
        self.lines.offset(&self.text, pos)
    }
}

/// The local path of a `file:` URI (percent escapes decoded), if it is one.
pub(crate) fn file_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file://")?;
    // `file:///C:/x` on Windows has the drive after the third slash.
    let rest = match rest.as_bytes() {
        [b'/', _, b':', ..] if cfg!(windows) => &rest[1..],
        _ => rest,
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        match (
            bytes[i],
            bytes.get(i + 1).copied().and_then(hex),
            bytes.get(i + 2).copied().and_then(hex),
        ) {
            (b'%', Some(h), Some(l)) => {
                out.push((h * 16 + l) as u8);
                i += 3;
            }
            (b, _, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8(out).ok().map(PathBuf::from)
}

/// Parameters, items and stations written in the file, then the items and nodes that
/// template instances add (`star1_node`), each name once.
fn names_in_scope(
    symbols: &SymbolIndex,
    model: Option<&crate::model::Model>,
) -> Vec<(String, DefKind)> {
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for d in &symbols.defs {
        if matches!(
            d.kind,
            DefKind::Param | DefKind::Item(_) | DefKind::Station(_)
        ) && seen.insert(d.key.clone())
        {
            out.push((d.key.clone(), d.kind.clone()));
        }
    }
    if let Some(m) = model {
        for name in &m.order {
            if let Some(it) = m.items.get(name) {
                if seen.insert(name.clone()) {
                    out.push((name.clone(), DefKind::Item(it.kind.clone())));
                }
            }
        }
        for n in m.nodes.values() {
            if seen.insert(n.name.clone()) {
                out.push((n.name.clone(), DefKind::Station(n.owner.clone())));
            }
        }
    }
    out
}
