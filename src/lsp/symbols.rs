//! Definitions and references of the names in one file, from its AST: parameters,
//! templates and their parameters, items, and the shaft stations a named list declares.
//! Go to definition, find references, rename and completion all read this index.

use crate::schema::{self, Ty};
use crate::syntax::ast::{Expr, ExprKind, File, Item, Name, NamePart, Span, Statement, UseStmt};

/// What a name stands for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum DefKind {
    Param,
    Template,
    /// A parameter of the template named here; its key is `template::param`.
    TemplateParam(String),
    /// An item of this kind (`gear`, `mesh`, `material`, ...).
    Item(String),
    /// A shaft station declared in a named list of the item named here.
    Station(String),
}

#[derive(Debug, Clone)]
pub(crate) struct Def {
    /// The name, or `template::param` for a template's parameter.
    pub key: String,
    pub kind: DefKind,
    /// The name as written.
    pub span: Span,
    /// The whole declaration (for the outline).
    pub full: Span,
}

/// One written occurrence of a name (the definition's own name included).
#[derive(Debug, Clone)]
pub(crate) struct Occurrence {
    pub key: String,
    pub span: Span,
    pub is_def: bool,
}

#[derive(Debug, Clone, Default)]
pub(crate) struct SymbolIndex {
    pub defs: Vec<Def>,
    pub occurrences: Vec<Occurrence>,
}

fn name_text(n: &Name) -> &str {
    n.as_plain().unwrap_or("")
}

/// Where an expression is: the template whose parameters are in scope and the property
/// it is the value of (`kind`, `prop`), for the words a property takes.
#[derive(Clone, Copy)]
struct Scope<'a> {
    template: Option<(&'a str, &'a [crate::syntax::ast::Ident])>,
    item: Option<&'a str>,
    kind: Option<&'a str>,
    prop: Option<&'a str>,
}

impl SymbolIndex {
    pub(crate) fn build(file: &File) -> SymbolIndex {
        let mut index = SymbolIndex::default();
        for st in &file.statements {
            let top = Scope {
                template: None,
                item: None,
                kind: None,
                prop: None,
            };
            match st {
                Statement::Param(p) => {
                    index.define(&p.name.text, DefKind::Param, p.name.span, p.span);
                    index.expr(&p.value, top);
                }
                Statement::Template(t) => {
                    index.define(&t.name.text, DefKind::Template, t.name.span, t.span);
                    for p in &t.params {
                        let key = format!("{}::{}", t.name.text, p.text);
                        index.define(
                            &key,
                            DefKind::TemplateParam(t.name.text.clone()),
                            p.span,
                            p.span,
                        );
                    }
                    let inner = Scope {
                        template: Some((&t.name.text, &t.params)),
                        ..top
                    };
                    for e in &t.body {
                        match e {
                            crate::syntax::ast::TemplateEntry::Item(i) => index.item(i, inner),
                            crate::syntax::ast::TemplateEntry::Use(u) => index.use_stmt(u, inner),
                        }
                    }
                }
                Statement::Use(u) => index.use_stmt(u, top),
                Statement::Item(i) => index.item(i, top),
            }
        }
        index
            .occurrences
            .sort_by_key(|o| (o.span.start, o.span.end));
        index
    }

    fn define(&mut self, key: &str, kind: DefKind, span: Span, full: Span) {
        self.defs.push(Def {
            key: key.to_string(),
            kind,
            span,
            full,
        });
        self.occurrences.push(Occurrence {
            key: key.to_string(),
            span,
            is_def: true,
        });
    }

    fn refer(&mut self, key: String, span: Span) {
        self.occurrences.push(Occurrence {
            key,
            span,
            is_def: false,
        });
    }

    fn use_stmt(&mut self, u: &UseStmt, scope: Scope<'_>) {
        self.refer(u.template.text.clone(), u.template.span);
        for a in &u.args {
            if let Some(n) = &a.name {
                self.refer(format!("{}::{}", u.template.text, n.text), n.span);
            }
            self.expr(&a.value, scope);
        }
    }

    fn item(&mut self, it: &Item, scope: Scope<'_>) {
        match it.name.as_plain() {
            Some(n) => self.define(
                n,
                DefKind::Item(it.kind.text.clone()),
                it.name.span,
                it.span,
            ),
            None => self.interpolations(&it.name, scope),
        }
        for p in &it.props {
            let inner = Scope {
                item: Some(name_text(&it.name)),
                kind: Some(&it.kind.text),
                prop: Some(&p.key.text),
                ..scope
            };
            self.expr(&p.value, inner);
        }
    }

    /// The `{p}` parts of a name in a template: references to the template's parameter.
    fn interpolations(&mut self, name: &Name, scope: Scope<'_>) {
        for part in &name.parts {
            if let (NamePart::Interp(i), Some((t, _))) = (part, scope.template) {
                self.refer(format!("{t}::{}", i.text), i.span);
            }
        }
    }

    /// A name used as a value: a template parameter in scope, or a global name.
    fn name_ref(&mut self, name: &Name, scope: Scope<'_>) {
        let Some(text) = name.as_plain() else {
            self.interpolations(name, scope);
            return;
        };
        match scope.template {
            Some((t, params)) if params.iter().any(|p| p.text == text) => {
                self.refer(format!("{t}::{text}"), name.span);
            }
            _ => self.refer(text.to_string(), name.span),
        }
    }

    fn expr(&mut self, e: &Expr, scope: Scope<'_>) {
        let prop = scope
            .kind
            .and_then(schema::kind)
            .zip(scope.prop)
            .and_then(|(k, p)| k.prop(p));
        // A property that takes words (`kind = helical`, `axis = z`) names no symbol.
        let words_only = prop.is_some_and(|p| matches!(p.ty, Ty::Word(_) | Ty::Direction));
        let declares_stations = prop.is_some_and(|p| matches!(p.ty, Ty::NamedList(_)));
        let mut stack = vec![e];
        while let Some(e) = stack.pop() {
            match &e.kind {
                ExprKind::Ref(n) if !words_only => self.name_ref(n, scope),
                ExprKind::Ref(_) | ExprKind::Number { .. } | ExprKind::Str(_) => {}
                ExprKind::Call { args, .. } => stack.extend(args.iter().map(|a| &a.value)),
                ExprKind::List(entries) => {
                    for en in entries {
                        if let Some(n) = &en.name {
                            self.station(n, scope, declares_stations);
                        }
                        stack.push(&en.value);
                    }
                }
                ExprKind::Binary { lhs, rhs, .. } => {
                    stack.push(rhs);
                    stack.push(lhs);
                }
                ExprKind::Neg(x) | ExprKind::Paren(x) => stack.push(x),
            }
        }
    }

    fn station(&mut self, n: &Name, scope: Scope<'_>, declares: bool) {
        match n.as_plain() {
            Some(text) if declares => {
                let owner = scope.item.unwrap_or_default().to_string();
                self.define(text, DefKind::Station(owner), n.span, n.span);
            }
            _ => self.interpolations(n, scope),
        }
    }

    /// The occurrence under byte `offset` (its span contains it or ends at it).
    pub(crate) fn at(&self, offset: usize) -> Option<&Occurrence> {
        self.occurrences
            .iter()
            .find(|o| o.span.start <= offset && offset < o.span.end)
            .or_else(|| self.occurrences.iter().find(|o| o.span.end == offset))
    }

    pub(crate) fn def(&self, key: &str) -> Option<&Def> {
        self.defs.iter().find(|d| d.key == key)
    }

    /// Every occurrence of `key`, in source order.
    pub(crate) fn occurrences_of<'a>(
        &'a self,
        key: &'a str,
    ) -> impl Iterator<Item = &'a Occurrence> + 'a {
        self.occurrences.iter().filter(move |o| o.key == key)
    }
}
