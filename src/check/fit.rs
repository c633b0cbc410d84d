//! Rules of a `fit` block the schema cannot say: each bound in its param's dimension,
//! bounds positive and ordered (the fit searches in log(param)), a param freed once,
//! and the param's value inside its bounds.

use super::Checker;
use crate::diagnostics::{codes, Diagnostic};
use crate::model::{Checked, ModelItem, Value};
use crate::render::quantity;
use std::collections::BTreeMap;

/// One `bounds(param = ..., from = ..., to = ...)` entry as the schema checked it.
struct Bound<'a> {
    param: &'a str,
    from: &'a Checked,
    to: &'a Checked,
    span: crate::syntax::ast::Span,
}

fn bounds_of(it: &ModelItem) -> Vec<Bound<'_>> {
    let Some(Value::List(entries)) = it.get("free").map(|c| &c.value) else {
        return Vec::new();
    };
    entries
        .iter()
        .filter_map(|e| {
            let Value::Call { args, .. } = &e.value else {
                return None;
            };
            let Value::Ref(param) = &args.get("param")?.value else {
                return None;
            };
            Some(Bound {
                param,
                from: args.get("from")?,
                to: args.get("to")?,
                span: e.span,
            })
        })
        .collect()
}

impl Checker {
    pub(super) fn fit_rules(&mut self, it: &ModelItem) {
        let mut seen: BTreeMap<&str, crate::syntax::ast::Span> = BTreeMap::new();
        for b in bounds_of(it) {
            if let Some(first) = seen.get(b.param) {
                self.push(
                    Diagnostic::error(
                        codes::FIT_FREED_TWICE,
                        format!("param `{}` is freed twice", b.param),
                    )
                    .primary(b.span, "freed again here")
                    .secondary(*first, "first freed here")
                    .help("give each free param one `bounds(...)`"),
                );
                continue;
            }
            seen.insert(b.param, b.span);
            self.fit_bound(&b);
        }
    }

    fn fit_bound(&mut self, b: &Bound<'_>) {
        let Some(param) = self.model.params.get(b.param) else {
            return;
        };
        let (dim, value, param_span) = (param.value.dim, param.value.si, param.span);
        let mut ok = true;
        for c in [b.from, b.to] {
            let Value::Num(n) = &c.value else { continue };
            if n.dim != dim {
                ok = false;
                self.push(
                    Diagnostic::error(
                        codes::FIT_BOUND_DIMENSION,
                        format!(
                            "this bound of `{}` is {}, but the param is {}",
                            b.param,
                            n.dim.with_article(),
                            dim.with_article()
                        ),
                    )
                    .primary(c.span, format!("expected {}", dim.with_article()))
                    .secondary(param_span, format!("`{}` declared here", b.param))
                    .help(format!("give the bound in units of {dim}")),
                );
            }
        }
        let (Some(lo), Some(hi)) = (b.from.si(), b.to.si()) else {
            return;
        };
        if !ok {
            return;
        }
        if lo <= 0.0 || hi <= lo {
            let why = if lo <= 0.0 {
                "the lower bound is not positive"
            } else {
                "the upper bound is not above the lower one"
            };
            self.push(
                Diagnostic::error(
                    codes::FIT_BOUNDS_ORDER,
                    format!("the bounds of `{}` are not 0 < from < to: {why}", b.param),
                )
                .primary(b.span, why)
                .help(
                    "the fit searches in log(param): give two positive bounds, the smaller first",
                ),
            );
            return;
        }
        if !(lo..=hi).contains(&value) {
            self.push(
                Diagnostic::warning(
                    codes::FIT_START_OUTSIDE,
                    format!(
                        "`{}` = {} lies outside its fit bounds {} .. {}; the fit starts from the nearest bound",
                        b.param,
                        quantity(value, dim),
                        quantity(lo, dim),
                        quantity(hi, dim)
                    ),
                )
                .primary(b.span, "bounds that exclude the param's value")
                .secondary(param_span, format!("`{}` declared here", b.param))
                .help("widen the bounds, or give the param a value inside them"),
            );
        }
    }
}
