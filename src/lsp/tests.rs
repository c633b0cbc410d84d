//! Unit tests of the pieces the client test (tests/lsp.rs) does not reach one by one:
//! UTF-16 positions, the symbol index and the completion context.

use super::complete::{context, Context};
use super::document::{file_path, Document, LineIndex};
use super::symbols::DefKind;
use lsp_types::Position;

#[test]
fn positions_count_utf16_code_units() {
    // `µ` is 2 bytes and 1 UTF-16 unit; `𝜔` (U+1D714) is 4 bytes and 2 units (a
    // surrogate pair); `\r\n` and a lone `\r` end lines as `\n` does.
    let text = "// µ 𝜔 x\r\nparam a = 1\rparam b = 2\n";
    let idx = LineIndex::new(text);
    let x = text.find('x').unwrap_or(0);
    // `/`, `/`, ` `, `µ`, ` `, `𝜔` (2), ` `: 8 units before `x`.
    assert_eq!(idx.position(text, x), Position::new(0, 8));
    assert_eq!(idx.offset(text, Position::new(0, 8)), x);
    // Inside the surrogate pair: the start of the character.
    let omega = text.find('𝜔').unwrap_or(0);
    assert_eq!(idx.offset(text, Position::new(0, 6)), omega);
    let b = text.find("param b").unwrap_or(0);
    assert_eq!(idx.position(text, b), Position::new(2, 0));
    assert_eq!(
        idx.offset(text, Position::new(1, 99)),
        text.find("\rparam b").unwrap_or(0)
    );
    assert_eq!(idx.offset(text, Position::new(9, 0)), text.len());
    // Every character start round-trips, but the `\n` of `\r\n`: LSP cannot point
    // between the two, and the line's end is the `\r`.
    for (i, _) in text
        .char_indices()
        .filter(|(i, c)| !(*c == '\n' && text[..*i].ends_with('\r')))
    {
        assert_eq!(
            idx.offset(text, idx.position(text, i)),
            i,
            "round trip at byte {i}"
        );
    }
}

#[test]
fn file_uris_decode_to_paths() {
    let p = file_path("file:///tmp/my%20models/pair.gear");
    assert_eq!(
        p.as_deref(),
        Some(std::path::Path::new("/tmp/my models/pair.gear"))
    );
    assert_eq!(file_path("untitled:Untitled-1"), None);
}

const PAIR: &str = "param w = 20 mm
node a { }
node b { }
shaft s { axis = z  stations = [left = 0 mm, right = 100 mm]  od = 30 mm  material = steel }
material steel { E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }
gear p { at = a  teeth = 20  module = 2 mm  face_width = w  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
gear g { at = b  teeth = 40  module = 2 mm  face_width = w  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
mesh m { pinion = p  gear = g  stiffness = 3e8 N/m }
model pair { dofs = torsional  reference = p  speed = 1000 rpm }
";

#[test]
fn the_index_finds_every_occurrence() {
    let doc = Document::new(PAIR.to_string(), None, None);
    let w: Vec<_> = doc.symbols.occurrences_of("w").map(|o| o.span).collect();
    assert_eq!(w.len(), 3, "the declaration and two uses");
    assert!(w.iter().all(|s| &PAIR[s.start..s.end] == "w"));
    let p: Vec<_> = doc.symbols.occurrences_of("p").collect();
    assert_eq!(p.len(), 3, "gear p, pinion = p, reference = p");
    assert_eq!(
        doc.symbols.def("left").map(|d| d.kind.clone()),
        Some(DefKind::Station("s".into()))
    );
    assert_eq!(
        doc.symbols.def("steel").map(|d| d.kind.clone()),
        Some(DefKind::Item("material".into()))
    );
    // `axis = z` and `dofs = torsional` are words, not names.
    assert!(doc.symbols.occurrences_of("z").next().is_none());
}

#[test]
fn completion_context_from_the_text_before_the_cursor() {
    let ctx = |text: &str| context(text, text.len());
    assert_eq!(ctx("node a { }\n"), Context::TopLevel);
    assert_eq!(ctx("gear p {\n  te"), Context::Key("gear".into()));
    assert_eq!(
        ctx("gear p {\n  face_width = 20 "),
        Context::Unit {
            kind: Some("gear".into()),
            prop: Some("face_width".into())
        }
    );
    assert_eq!(
        ctx("gear p {\n  face_width = 20m"),
        Context::Unit {
            kind: Some("gear".into()),
            prop: Some("face_width".into())
        }
    );
    assert_eq!(
        ctx("mesh m {\n  pinion = "),
        Context::Value {
            kind: Some("mesh".into()),
            prop: Some("pinion".into())
        }
    );
    assert_eq!(
        ctx("mesh m {\n  damping = ratio("),
        Context::Argument {
            kind: "mesh".into(),
            prop: "damping".into(),
            ctor: "ratio".into()
        }
    );
    // A `{p}` name in a template does not open a block.
    assert_eq!(
        ctx("template t(p) {\n  gear {p}_x {\n  at = {p}_n\n  "),
        Context::Key("gear".into())
    );
    assert_eq!(ctx("template t(p) {\n  "), Context::TopLevel);
}
