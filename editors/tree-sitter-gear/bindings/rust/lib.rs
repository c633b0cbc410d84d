//! The tree-sitter grammar of `.gear` models ([`LANGUAGE`]) and its queries.
//!
//! ```
//! let mut parser = tree_sitter::Parser::new();
//! parser.set_language(&tree_sitter_gear::LANGUAGE.into()).map_err(|e| e.to_string())?;
//! let tree = parser.parse("param b = 20 mm\n", None).ok_or("no tree")?;
//! assert!(!tree.root_node().has_error());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use tree_sitter_language::LanguageFn;

extern "C" {
    fn tree_sitter_gear() -> *const ();
}

/// The grammar, for `tree_sitter::Parser::set_language(&LANGUAGE.into())`.
// SAFETY: `tree_sitter_gear` is the generated parser's constructor, which returns a
// pointer to its static `TSLanguage`.
pub const LANGUAGE: LanguageFn = unsafe { LanguageFn::from_raw(tree_sitter_gear) };

/// Highlighting captures (`@keyword`, `@number`, `@type.builtin` for units, ...).
pub const HIGHLIGHTS_QUERY: &str = include_str!("../../queries/highlights.scm");

/// Folding ranges (`@fold`): item blocks, template bodies, lists, argument lists.
pub const FOLDS_QUERY: &str = include_str!("../../queries/folds.scm");
