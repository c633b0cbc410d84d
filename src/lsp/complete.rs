//! Completion from the text before the cursor (a document being typed seldom parses):
//! item kinds and keywords at the top level, the properties of the item kind being
//! edited with their units, names in scope and a property's words after `=`, the
//! arguments of a constructor, and units after a number.

use super::document::Document;
use super::symbols::DefKind;
use crate::schema::{self, Ctor, Prop, Ty};
use lsp_types::{CompletionItem, CompletionItemKind, Documentation, MarkupContent, MarkupKind};

/// Where the cursor is, as far as completion cares.
#[derive(Debug, PartialEq)]
pub(crate) enum Context {
    /// The start of a statement at the top level or in a template body.
    TopLevel,
    /// A property key inside an item of this kind.
    Key(String),
    /// An argument name of constructor `ctor` in a value of `kind.prop`.
    Argument {
        kind: String,
        prop: String,
        ctor: String,
    },
    /// After a number: a unit, of the dimension of `kind.prop` when known.
    Unit {
        kind: Option<String>,
        prop: Option<String>,
    },
    /// A value of `kind.prop`.
    Value {
        kind: Option<String>,
        prop: Option<String>,
    },
}

/// The context at byte `offset` of `text`.
pub(crate) fn context(text: &str, offset: usize) -> Context {
    let before = &text[..floor_boundary(text, offset)];
    let line = before.rsplit(['\n', '\r']).next().unwrap_or("");
    let code = line.split("//").next().unwrap_or("");
    let partial_start = code
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_alphanumeric() || *c == '_' || *c == 'µ' || *c == '°')
        .last()
        .map(|(i, _)| i)
        .unwrap_or(code.len());
    let head = &code[..partial_start];
    let item_kind = enclosing_item_kind(before);
    let trimmed = head.trim_end();
    let key = property_key(code);
    if trimmed.is_empty() {
        return match item_kind {
            Some(k) => Context::Key(k),
            None => Context::TopLevel,
        };
    }
    let last = trimmed.chars().last().unwrap_or(' ');
    // `20 m|` or `20m|`: a unit being written after its number.
    let unit_attached = code[partial_start..].starts_with(|c: char| c.is_ascii_digit());
    if last.is_ascii_digit() || last == '.' || unit_attached {
        return Context::Unit {
            kind: item_kind,
            prop: key,
        };
    }
    if last == '(' || last == ',' {
        if let (Some(kind), Some(prop), Some(ctor)) = (&item_kind, &key, open_call(trimmed)) {
            return Context::Argument {
                kind: kind.clone(),
                prop: prop.clone(),
                ctor,
            };
        }
    }
    Context::Value {
        kind: item_kind,
        prop: key,
    }
}

fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The property key of a line `key = ...`.
fn property_key(code: &str) -> Option<String> {
    let (key, _) = code.split_once('=')?;
    let key = key.trim();
    (!key.is_empty() && key.chars().all(|c| c.is_alphanumeric() || c == '_'))
        .then(|| key.to_string())
}

/// The constructor whose argument list is open at the end of `code`: `ratio(zeta = 1, `.
fn open_call(code: &str) -> Option<String> {
    let mut depth = 0i32;
    for (i, c) in code.char_indices().rev() {
        match c {
            ')' => depth += 1,
            '(' if depth == 0 => {
                let name: String = code[..i]
                    .chars()
                    .rev()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                return (!name.is_empty()).then(|| name.chars().rev().collect());
            }
            '(' => depth -= 1,
            _ => {}
        }
    }
    None
}

/// The kind of the item whose block is open at the end of `before`: the header
/// `kind name {` of the innermost unclosed brace (a template's block is not an item).
fn enclosing_item_kind(before: &str) -> Option<String> {
    let mut open: Vec<usize> = Vec::new();
    for (lineno_start, line) in line_starts(before) {
        let mut in_string = false;
        for (i, c) in line.char_indices() {
            match c {
                '"' => in_string = !in_string,
                '/' if !in_string && line[i..].starts_with("//") => break,
                '{' if !in_string && !is_interpolation(line, i) => open.push(lineno_start + i),
                '}' if !in_string && !closes_interpolation(line, i) => {
                    open.pop();
                }
                _ => {}
            }
        }
    }
    let at = *open.last()?;
    let header = before[..at].rsplit(['\n', '\r']).next().unwrap_or("");
    let words: Vec<&str> = header.split_whitespace().collect();
    match words.as_slice() {
        [.., kind, _name] if *kind != "template" => Some(kind.to_string()),
        _ => None,
    }
}

/// Whether the `{` at byte `i` opens a `{p}` interpolation in a name.
fn is_interpolation(line: &str, i: usize) -> bool {
    let rest = &line[i + 1..];
    let name_len = rest
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .count();
    name_len > 0 && rest[name_len..].starts_with('}')
}

/// Whether the `}` at byte `i` closes a `{p}` interpolation.
fn closes_interpolation(line: &str, i: usize) -> bool {
    let head = &line[..i];
    let name_len = head
        .chars()
        .rev()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .count();
    name_len > 0 && head[..head.len() - name_len].ends_with('{')
}

fn line_starts(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut start = 0;
    text.split_inclusive('\n').map(move |l| {
        let s = start;
        start += l.len();
        (s, l)
    })
}

fn markdown(text: String) -> Option<Documentation> {
    Some(Documentation::MarkupContent(MarkupContent {
        kind: MarkupKind::Markdown,
        value: text,
    }))
}

fn item(label: &str, kind: CompletionItemKind, detail: String) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: Some(detail),
        ..Default::default()
    }
}

/// The completions at byte `offset` of the document.
pub(crate) fn complete(doc: &Document, offset: usize) -> Vec<CompletionItem> {
    match context(&doc.text, offset) {
        Context::TopLevel => top_level(),
        Context::Key(kind) => schema::kind(&kind)
            .map(|k| k.props.iter().map(|p| property(k.name, p)).collect())
            .unwrap_or_default(),
        Context::Argument { kind, prop, ctor } => ctor_of(&kind, &prop, &ctor)
            .map(|c| c.args.iter().map(|a| property(c.name, a)).collect())
            .unwrap_or_default(),
        Context::Unit { kind, prop } => units(prop_of(kind.as_deref(), prop.as_deref())),
        Context::Value { kind, prop } => values(doc, prop_of(kind.as_deref(), prop.as_deref())),
    }
}

fn top_level() -> Vec<CompletionItem> {
    let mut out: Vec<CompletionItem> = schema::KINDS
        .iter()
        .map(|k| {
            let mut c = item(k.name, CompletionItemKind::CLASS, "item kind".into());
            c.documentation = markdown(k.doc.to_string());
            c
        })
        .collect();
    for (kw, what) in [
        ("param", "param NAME = VALUE"),
        ("template", "template NAME(P, ...) { ITEMS }"),
        ("use", "use TEMPLATE(P = VALUE, ...)"),
    ] {
        out.push(item(kw, CompletionItemKind::KEYWORD, what.into()));
    }
    out
}

fn property(owner: &str, p: &Prop) -> CompletionItem {
    let mut c = item(
        p.name,
        CompletionItemKind::PROPERTY,
        schema::describe(&p.ty),
    );
    c.documentation = markdown(super::hover::prop_text(owner, p));
    c.insert_text = Some(format!("{} = ", p.name));
    c
}

fn prop_of(kind: Option<&str>, prop: Option<&str>) -> Option<&'static Prop> {
    schema::kind(kind?)?.prop(prop?)
}

fn ctors(ty: &'static Ty) -> &'static [Ctor] {
    match ty {
        Ty::Ctor(cs) => cs,
        Ty::Either(tys) => tys
            .iter()
            .find_map(|t| match t {
                Ty::Ctor(cs) => Some(*cs),
                _ => None,
            })
            .unwrap_or(&[]),
        _ => &[],
    }
}

fn ctor_of(kind: &str, prop: &str, ctor: &str) -> Option<&'static Ctor> {
    let p = prop_of(Some(kind), Some(prop))?;
    ctors(&p.ty).iter().find(|c| c.name == ctor)
}

/// The dimension a property's quantity has (a plain quantity, a vector, or a list of them).
fn dim_of(ty: &Ty) -> Option<crate::units::Dim> {
    match ty {
        Ty::Qty(d) | Ty::Vec3(d) => Some(*d),
        Ty::List(t) | Ty::NamedList(t) => dim_of(t),
        Ty::Either(tys) => tys.iter().find_map(dim_of),
        _ => None,
    }
}

fn units(prop: Option<&Prop>) -> Vec<CompletionItem> {
    let dim = prop.and_then(|p| dim_of(&p.ty)).filter(|d| !d.is_none());
    let symbols: Vec<&str> = match dim {
        Some(d) => d
            .example_units()
            .split(", ")
            .filter(|u| !u.is_empty())
            .collect(),
        None => crate::units::known_symbols(),
    };
    symbols
        .into_iter()
        .map(|u| {
            let detail = match crate::units::parse_unit(u) {
                Ok(unit) => format!(
                    "{} = {} {}",
                    u,
                    crate::render::number(unit.factor),
                    unit.dim.si_unit()
                ),
                Err(_) => "unit".into(),
            };
            item(u, CompletionItemKind::UNIT, detail)
        })
        .collect()
}

/// Names in scope (those of the kinds a reference takes), a property's words and its
/// constructors.
fn values(doc: &Document, prop: Option<&'static Prop>) -> Vec<CompletionItem> {
    let mut out = Vec::new();
    let ty = prop.map(|p| &p.ty);
    let refs: Option<&[&str]> = match ty {
        Some(Ty::Ref(kinds)) => Some(kinds),
        _ => None,
    };
    if let Some(Ty::Word(words)) = ty {
        for w in *words {
            out.push(item(w, CompletionItemKind::ENUM_MEMBER, "word".into()));
        }
    }
    if let Some(t) = ty {
        for c in ctors(t) {
            let mut ci = item(
                c.name,
                CompletionItemKind::CONSTRUCTOR,
                format!("{}(...)", c.name),
            );
            ci.documentation = markdown(c.doc.to_string());
            out.push(ci);
        }
    }
    for (name, kind) in &doc.names {
        let (label_kind, detail, item_kind) = match kind {
            DefKind::Param => (CompletionItemKind::CONSTANT, "param".to_string(), None),
            DefKind::Item(k) => (CompletionItemKind::VARIABLE, k.clone(), Some(k.as_str())),
            DefKind::Station(owner) => (
                CompletionItemKind::FIELD,
                format!("station of {owner}"),
                Some("node"),
            ),
            DefKind::Template | DefKind::TemplateParam(_) => continue,
        };
        let fits = match (refs, item_kind) {
            (Some(kinds), Some(k)) => kinds.contains(&k),
            (Some(_), None) => false,
            (None, _) => !matches!(ty, Some(Ty::Word(_))),
        };
        if fits {
            out.push(item(name, label_kind, detail));
        }
    }
    out
}
