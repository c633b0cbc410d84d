//! Text to AST. The only module that knows pest's `Rule`.
//!
//! Architecture invariant: parsing never panics; a syntax error becomes one
//! diagnostic (pest stops at the first), and comments are collected by
//! `comments::collect` for the formatter.

pub mod ast;
mod comments;
mod parser;

pub use parser::{expression_too_deep, parse, parse_expr, MAX_EXPR_DEPTH};

use std::borrow::Cow;

/// The text with every line end as `\n`, byte for byte the same length so that spans
/// stay valid: a lone `\r` (old Mac line end) becomes `\n`, the `\r` of `\r\n` a space.
/// The grammar reads all three line ends itself; this is for the code that counts
/// lines or looks for the end of one (comments, `gear fmt`, codespan rendering).
pub fn unix_line_ends(text: &str) -> Cow<'_, str> {
    if !text.contains('\r') {
        return Cow::Borrowed(text);
    }
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    for (i, ch) in text.char_indices() {
        out.push(match ch {
            '\r' if bytes.get(i + 1) == Some(&b'\n') => ' ',
            '\r' => '\n',
            c => c,
        });
    }
    Cow::Owned(out)
}

/// The UTF-8 byte-order mark, allowed at the start of a file.
pub const BOM: char = '\u{FEFF}';

/// Source bytes as text. Invalid UTF-8 gives the text with the bad bytes replaced (for
/// showing the diagnostic) and an E0002 diagnostic at the first bad byte.
pub fn decode(bytes: Vec<u8>) -> (String, Option<crate::diagnostics::Diagnostic>) {
    use crate::diagnostics::{codes, Diagnostic};
    match String::from_utf8(bytes) {
        Ok(text) => (text, None),
        Err(e) => {
            let error = e.utf8_error();
            let at = error.valid_up_to();
            let bytes = e.into_bytes();
            let bad_len = error.error_len().unwrap_or(bytes.len() - at).max(1);
            let shown: Vec<String> = bytes[at..at + bad_len]
                .iter()
                .map(|b| format!("0x{b:02X}"))
                .collect();
            // The text before the bad byte is unchanged, so the span points at it.
            let text = String::from_utf8_lossy(&bytes).into_owned();
            let d = Diagnostic::error(
                codes::INVALID_UTF8,
                format!("the file is not valid UTF-8: byte {} here", shown.join(" ")),
            )
            .primary(
                ast::Span::new(at, at + '\u{FFFD}'.len_utf8()),
                "not UTF-8",
            )
            .help("save the file as UTF-8 (a Latin-1 `µ` or `°` is one such byte: write `um` and `deg`)");
            (text, Some(d))
        }
    }
}
