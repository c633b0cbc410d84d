//! Evaluation of expressions to quantities and checking of values against the schema's
//! types. Every failure becomes a diagnostic at the offending span.

use super::Checker;
use crate::diagnostics::{codes, did_you_mean, Diagnostic};
use crate::model::{Checked, Num, Shown, Value};
use crate::schema::{describe, Range, Ty};
use crate::syntax::ast::{Arg, BinOp, Expr, ExprKind, Ident, Name, Span, UnitExpr};
use crate::units::{self, Dim, UnitError};
use std::collections::{BTreeMap, BTreeSet};

/// Math functions usable in expressions.
const FUNCTIONS: &[&str] = &["sqrt", "sin", "cos", "tan", "abs"];

/// Where a value sits, for messages: "`pressure_angle` of mesh `left_upper`".
#[derive(Clone)]
pub struct Place {
    pub text: String,
}

impl Place {
    pub fn new(text: String) -> Place {
        Place { text }
    }
}

impl Checker {
    /// Evaluate a numeric expression. A value that overflows (`1e308 N*m * 10`,
    /// `1e300 GPa`) is an error at the innermost expression that did, so that no
    /// infinity or NaN reaches a model.
    pub fn eval_num(&mut self, e: &Expr) -> Option<Num> {
        let mut n = self.eval_num_node(e)?;
        if !n.si.is_finite() {
            self.push(
                Diagnostic::error(
                    codes::BAD_EXPRESSION,
                    "value is too large: it overflows to infinity",
                )
                .primary(e.span, "this overflows")
                .help("values in SI units must stay below about 1.8e308; check the exponent and the unit"),
            );
            return None;
        }
        if n.shown.as_ref().is_some_and(|s| !s.value.is_finite()) {
            // Only the display in the written unit overflowed: show it in SI instead.
            n.shown = None;
        }
        Some(n)
    }

    fn eval_num_node(&mut self, e: &Expr) -> Option<Num> {
        match &e.kind {
            ExprKind::Number { value, unit, text } => self.eval_number(e, text, value, unit),
            ExprKind::Ref(name) => self.eval_ref(e, name),
            ExprKind::Paren(x) => self.eval_num(x),
            ExprKind::Neg(x) => {
                let mut v = self.eval_num(x)?;
                v.si = -v.si;
                if let Some(s) = &mut v.shown {
                    s.value = -s.value;
                }
                Some(v)
            }
            ExprKind::Binary { op, lhs, rhs } => self.eval_binary(op, lhs, rhs),
            ExprKind::Call { func, args } => self.eval_call(e, func, args),
            ExprKind::List(_) => {
                self.push(
                    Diagnostic::error(codes::WRONG_TYPE, "expected a quantity, found a list")
                        .primary(e.span, "a list is not a number"),
                );
                None
            }
            ExprKind::Str(_) => {
                self.push(
                    Diagnostic::error(codes::WRONG_TYPE, "expected a quantity, found a string")
                        .primary(e.span, "a string is not a number"),
                );
                None
            }
        }
    }

    /// A number with its optional unit, shown as written.
    fn eval_number(
        &mut self,
        e: &Expr,
        text: &str,
        value: &f64,
        unit: &Option<UnitExpr>,
    ) -> Option<Num> {
        if !value.is_finite() {
            self.push(
                Diagnostic::error(
                    codes::BAD_EXPRESSION,
                    format!("`{text}` is not a finite number"),
                )
                .primary(e.span, "too large"),
            );
            return None;
        }
        match unit {
            None => Some(Num {
                si: *value,
                dim: Dim::NONE,
                deps: BTreeSet::new(),
                shown: Some(Shown {
                    value: *value,
                    unit: String::new(),
                }),
            }),
            Some(u) => match units::parse_unit(&u.text) {
                Ok(unit) => Some(Num {
                    si: value * unit.factor,
                    dim: unit.dim,
                    deps: BTreeSet::new(),
                    shown: Some(Shown {
                        value: *value,
                        unit: u.text.clone(),
                    }),
                }),
                Err(UnitError::Unknown { symbol, suggestion }) => {
                    let mut d =
                        Diagnostic::error(codes::UNKNOWN_UNIT, format!("unknown unit `{symbol}`"))
                            .primary(u.span, "not a unit gear knows");
                    d = match suggestion {
                        Some(s) => d.help(format!("did you mean `{s}`?")),
                        None if self.is_param(&u.text) => {
                            d.help(format!("to multiply by the parameter, write `{text} * {}`", u.text))
                        }
                        None => d.help("units are SI symbols with prefixes (mm, um, kN, GPa, N*s/m, kg/m^3) and deg, rad, rpm, rev, Hz, min"),
                    };
                    self.push(d);
                    None
                }
                Err(UnitError::Malformed(t)) => {
                    self.push(
                        Diagnostic::error(codes::UNKNOWN_UNIT, format!("malformed unit `{t}`"))
                            .primary(u.span, "cannot read this unit")
                            .help("write units as `N*s/m`, `kg/m^3`, `N*m/rad`"),
                    );
                    None
                }
            },
        }
    }

    /// A parameter's value, `pi`, or a diagnostic for another kind of name.
    fn eval_ref(&mut self, e: &Expr, name: &Name) -> Option<Num> {
        let text = name.source_text();
        if let Some(v) = self.param_value(&text, e.span) {
            // Only the parameter itself: what it depends on in turn is in its own
            // value's deps (`Model::param_closure`). Copying those in here made a
            // chain of n parameters hold n^2 names.
            let mut v = v;
            v.deps = BTreeSet::from([text]);
            return Some(v);
        }
        if self.params.contains_key(&text) {
            return None; // the parameter's own error was reported
        }
        if text == "pi" {
            return Some(Num::plain(std::f64::consts::PI, Dim::NONE));
        }
        if let Some(sym) = self.symbols.get(&text) {
            let d = Diagnostic::error(
                codes::WRONG_TYPE,
                format!("expected a quantity, found {} `{text}`", article(&sym.kind)),
            )
            .primary(e.span, "not a number")
            .secondary(sym.span, "declared here")
            .help("write a number with its unit, such as `58 mm`, or the name of a `param`");
            self.push(d);
            return None;
        }
        let mut d = Diagnostic::error(codes::UNKNOWN_NAME, format!("unknown parameter `{text}`"))
            .primary(e.span, "not declared");
        let names: Vec<String> = self.params.keys().cloned().collect();
        d = match did_you_mean(&text, names.iter().map(String::as_str)) {
            Some(s) => d.help(format!("did you mean `{s}`?")),
            None => d.help(format!("declare it with `param {text} = ...`")),
        };
        self.push(d);
        None
    }

    /// `lhs op rhs` with dimensions checked and the written unit kept where it can be.
    fn eval_binary(&mut self, op: &BinOp, lhs: &Expr, rhs: &Expr) -> Option<Num> {
        let a = self.eval_num(lhs);
        let b = self.eval_num(rhs);
        let (a, b) = (a?, b?);
        let mut deps = a.deps.clone();
        deps.extend(b.deps.iter().cloned());
        match op {
            BinOp::Add | BinOp::Sub => {
                if a.dim != b.dim {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_DIMENSION,
                            format!(
                                "cannot {} {} and {}",
                                if *op == BinOp::Add { "add" } else { "subtract" },
                                a.dim,
                                b.dim
                            ),
                        )
                        .primary(rhs.span, format!("this is {}", b.dim.with_article()))
                        .secondary(lhs.span, format!("this is {}", a.dim.with_article()))
                        .help("both sides of `+` and `-` must have the same dimension"),
                    );
                    return None;
                }
                let si = if *op == BinOp::Add {
                    a.si + b.si
                } else {
                    a.si - b.si
                };
                let shown = match (&a.shown, &b.shown) {
                    (Some(x), Some(y)) if x.unit == y.unit => Some(Shown {
                        value: if *op == BinOp::Add {
                            x.value + y.value
                        } else {
                            x.value - y.value
                        },
                        unit: x.unit.clone(),
                    }),
                    _ => None,
                };
                Some(Num {
                    si,
                    dim: a.dim,
                    deps,
                    shown,
                })
            }
            BinOp::Mul => Some(Num {
                si: a.si * b.si,
                dim: a.dim * b.dim,
                deps,
                shown: scale_shown(&a, &b, false),
            }),
            BinOp::Div => {
                if b.si == 0.0 {
                    self.push(
                        Diagnostic::error(codes::BAD_EXPRESSION, "division by zero")
                            .primary(rhs.span, "this is zero")
                            .help("check the divisor and the parameters it uses"),
                    );
                    return None;
                }
                Some(Num {
                    si: a.si / b.si,
                    dim: a.dim / b.dim,
                    deps,
                    shown: scale_shown(&a, &b, true),
                })
            }
        }
    }

    /// One of [`FUNCTIONS`] applied to its one argument.
    fn eval_call(&mut self, e: &Expr, func: &Ident, args: &[Arg]) -> Option<Num> {
        if !FUNCTIONS.contains(&func.text.as_str()) {
            let mut d = Diagnostic::error(
                codes::WRONG_TYPE,
                format!("expected a quantity, found a call to `{}(...)`", func.text),
            )
            .primary(e.span, "not a number");
            if let Some(s) = did_you_mean(&func.text, FUNCTIONS.iter().copied()) {
                d = d.help(format!("did you mean `{s}`?"));
            } else {
                d = d.help("the functions usable in values are sqrt, sin, cos, tan and abs");
            }
            self.push(d);
            return None;
        }
        if args.len() != 1 || args[0].name.is_some() {
            self.push(
                Diagnostic::error(
                    codes::BAD_EXPRESSION,
                    format!("`{}` takes one unnamed argument", func.text),
                )
                .primary(e.span, "wrong arguments")
                .help(format!("write `{}(x)`", func.text)),
            );
            return None;
        }
        let x = self.eval_num(&args[0].value)?;
        let deps = x.deps.clone();
        let (si, dim) = match func.text.as_str() {
            "sqrt" => {
                let Some(d) = x.dim.sqrt() else {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_DIMENSION,
                            format!("cannot take the square root of {}", x.dim.with_article()),
                        )
                        .primary(args[0].span, "odd powers of a unit"),
                    );
                    return None;
                };
                if x.si < 0.0 {
                    self.push(
                        Diagnostic::error(codes::BAD_EXPRESSION, "square root of a negative value")
                            .primary(args[0].span, "negative"),
                    );
                    return None;
                }
                (x.si.sqrt(), d)
            }
            "abs" => (x.si.abs(), x.dim),
            trig => {
                if x.dim != Dim::ANGLE && x.dim != Dim::NONE {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_DIMENSION,
                            format!("`{trig}` takes an angle, found {}", x.dim.with_article()),
                        )
                        .primary(args[0].span, "not an angle")
                        .help("write the angle with its unit, such as `sin(25 deg)`"),
                    );
                    return None;
                }
                let v = match trig {
                    "sin" => x.si.sin(),
                    "cos" => x.si.cos(),
                    _ => x.si.tan(),
                };
                (v, Dim::NONE)
            }
        };
        Some(Num {
            si,
            dim,
            deps,
            shown: None,
        })
    }

    /// Check a value against a type; reports and returns None on error.
    pub fn check_value(
        &mut self,
        ty: &Ty,
        range: Range,
        e: &Expr,
        place: &Place,
    ) -> Option<Checked> {
        let value = self.check_value_inner(ty, range, e, place)?;
        Some(Checked {
            value,
            span: e.span,
            defaulted: false,
        })
    }

    fn check_value_inner(
        &mut self,
        ty: &Ty,
        range: Range,
        e: &Expr,
        place: &Place,
    ) -> Option<Value> {
        match ty {
            Ty::Qty(dim) => {
                let n = self.eval_num(e)?;
                self.expect_dim(&n, *dim, e, place)?;
                self.expect_range(n.si, *dim, range, e.span, place)?;
                Some(Value::Num(n))
            }
            Ty::Int => {
                let n = self.eval_num(e)?;
                self.expect_dim(&n, Dim::NONE, e, place)?;
                if n.si.fract() != 0.0 || n.si.abs() > 1e12 {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!(
                                "{} must be a whole number, found {}",
                                place.text,
                                crate::render::number(n.si)
                            ),
                        )
                        .primary(e.span, "not a whole number")
                        .help("write a whole number without a unit, such as `20`"),
                    );
                    return None;
                }
                self.expect_range(n.si, Dim::NONE, range, e.span, place)?;
                Some(Value::Int(n.si as i64))
            }
            Ty::Word(words) => {
                let Some(w) = plain_ref(e) else {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!("{} must be one of {}", place.text, words.join(", ")),
                        )
                        .primary(e.span, "not one of the accepted words")
                        .help(format!("write one of: {}", words.join(", "))),
                    );
                    return None;
                };
                if words.contains(&w.as_str()) {
                    return Some(Value::Word(w));
                }
                let mut d = Diagnostic::error(
                    codes::UNKNOWN_WORD,
                    format!("`{w}` is not a valid value for {}", place.text),
                )
                .primary(e.span, format!("expected one of {}", words.join(", ")));
                d = match did_you_mean(&w, words.iter().copied()) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.help(format!("write one of: {}", words.join(", "))),
                };
                self.push(d);
                None
            }
            Ty::Ref(kinds) => {
                let Some(name) = plain_ref(e) else {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!(
                                "{} must be the name of a {}",
                                place.text,
                                kinds.join(" or ")
                            ),
                        )
                        .primary(e.span, "not a name"),
                    );
                    return None;
                };
                self.resolve_ref(&name, kinds, e.span, place)
                    .map(Value::Ref)
            }
            Ty::Vec3(dim) => {
                let ExprKind::List(entries) = &e.kind else {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!("{} must be a vector [x, y, z]", place.text),
                        )
                        .primary(e.span, "not a list of three values")
                        .help(format!(
                            "write `[0 {u}, 0 {u}, 0 {u}]`",
                            u = if dim.is_none() { "" } else { "mm" }
                        )),
                    );
                    return None;
                };
                if entries.len() != 3 {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!(
                                "{} must have 3 components, found {}",
                                place.text,
                                entries.len()
                            ),
                        )
                        .primary(e.span, "not three values"),
                    );
                    return None;
                }
                let mut v = [0.0; 3];
                let mut ok = true;
                for (i, en) in entries.iter().enumerate() {
                    match self.eval_num(&en.value) {
                        Some(n) if self.expect_dim(&n, *dim, &en.value, place).is_some() => {
                            v[i] = n.si
                        }
                        _ => ok = false,
                    }
                }
                ok.then_some(Value::Vec3(v, *dim))
            }
            Ty::Direction => self.check_direction(e, place),
            Ty::Ctor(ctors) => self.check_ctor(ctors, e, place),
            Ty::List(inner) => {
                let ExprKind::List(entries) = &e.kind else {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!("{} must be {}", place.text, describe(ty)),
                        )
                        .primary(e.span, "not a list")
                        .help("write a list in brackets: `[a, b, c]`"),
                    );
                    return None;
                };
                let mut out = Vec::new();
                let mut ok = true;
                for en in entries {
                    if let Some(n) = &en.name {
                        self.push(
                            Diagnostic::error(
                                codes::WRONG_TYPE,
                                format!("entries of {} are not named", place.text),
                            )
                            .primary(n.span, "remove `name =`"),
                        );
                        ok = false;
                        continue;
                    }
                    match self.check_value(inner, range, &en.value, place) {
                        Some(c) => out.push(c),
                        None => ok = false,
                    }
                }
                ok.then_some(Value::List(out))
            }
            Ty::NamedList(inner) => {
                let ExprKind::List(entries) = &e.kind else {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!("{} must be {}", place.text, describe(ty)),
                        )
                        .primary(e.span, "not a list")
                        .help("write `[a = 0 mm, b = 40 mm]`"),
                    );
                    return None;
                };
                let mut out = Vec::new();
                let mut ok = true;
                for en in entries {
                    let Some(n) = &en.name else {
                        self.push(
                            Diagnostic::error(
                                codes::WRONG_TYPE,
                                format!("every entry of {} needs a name", place.text),
                            )
                            .primary(en.span, "unnamed entry")
                            .help("write `name = value`; the name declares a node"),
                        );
                        ok = false;
                        continue;
                    };
                    match self.check_value(inner, range, &en.value, place) {
                        Some(c) => out.push((n.source_text(), c)),
                        None => ok = false,
                    }
                }
                ok.then_some(Value::Named(out))
            }
            Ty::Str => match &e.kind {
                ExprKind::Str(s) => Some(Value::Str(s.clone())),
                _ => {
                    self.push(
                        Diagnostic::error(
                            codes::WRONG_TYPE,
                            format!("{} must be a string", place.text),
                        )
                        .primary(e.span, "not a string")
                        .help("write it in double quotes: \"...\""),
                    );
                    None
                }
            },
            Ty::Either(alts) => self.check_either(alts, range, e, place),
        }
    }

    fn check_either(
        &mut self,
        alts: &[Ty],
        range: Range,
        e: &Expr,
        place: &Place,
    ) -> Option<Value> {
        // Choose the alternative by the value's form, then check it fully.
        let inner = strip_parens(e);
        match &inner.kind {
            ExprKind::Call { func, .. } if !FUNCTIONS.contains(&func.text.as_str()) => {
                if let Some(t) = alts.iter().find(|t| matches!(t, Ty::Ctor(_))) {
                    return self.check_value_inner(t, range, e, place);
                }
            }
            ExprKind::List(_) => {
                if let Some(t) = alts.iter().find(|t| matches!(t, Ty::List(_))) {
                    return self.check_value_inner(t, range, e, place);
                }
            }
            ExprKind::Ref(n) => {
                let text = n.source_text();
                if let Some(t) = alts
                    .iter()
                    .find(|t| matches!(t, Ty::Word(ws) if ws.contains(&text.as_str())))
                {
                    return self.check_value_inner(t, range, e, place);
                }
                if !self.params.contains_key(&text) && text != "pi" {
                    if let Some(t) = alts.iter().find(|t| matches!(t, Ty::Word(_))) {
                        return self.check_value_inner(t, range, e, place);
                    }
                }
            }
            _ => {}
        }
        // A number where a whole number is one of the forms (`transient_cycles = 400` beside
        // `auto`): checked as that whole number.
        if let Some(t) = alts.iter().find(|t| matches!(t, Ty::Int)) {
            return self.check_value_inner(t, range, e, place);
        }
        let qtys: Vec<Dim> = alts
            .iter()
            .filter_map(|t| if let Ty::Qty(d) = t { Some(*d) } else { None })
            .collect();
        if qtys.is_empty() {
            self.push(
                Diagnostic::error(
                    codes::WRONG_TYPE,
                    format!(
                        "{} must be {}",
                        place.text,
                        alts.iter().map(describe).collect::<Vec<_>>().join(", or ")
                    ),
                )
                .primary(e.span, "not an accepted form"),
            );
            return None;
        }
        let n = self.eval_num(e)?;
        if let Some(d) = qtys.iter().find(|d| **d == n.dim) {
            self.expect_range(n.si, *d, range, e.span, place)?;
            return Some(Value::Num(n));
        }
        let expected = alts.iter().map(describe).collect::<Vec<_>>().join(", or ");
        let code = if n.dim.is_none() {
            codes::MISSING_UNIT
        } else {
            codes::WRONG_DIMENSION
        };
        let found = if n.dim.is_none() {
            "a plain number".to_string()
        } else {
            n.dim.with_article()
        };
        let examples: Vec<&str> = qtys
            .iter()
            .map(|d| d.example_units())
            .filter(|s| !s.is_empty())
            .collect();
        self.push(
            Diagnostic::error(
                code,
                format!("{} must be {expected}; found {found}", place.text),
            )
            .primary(e.span, format!("this is {found}"))
            .help(format!("accepted units: {}", examples.join("; "))),
        );
        None
    }

    fn check_direction(&mut self, e: &Expr, place: &Place) -> Option<Value> {
        let (neg, inner) = match &e.kind {
            ExprKind::Neg(x) => (true, x.as_ref()),
            _ => (false, e),
        };
        if let Some(w) = plain_ref(inner) {
            let axis = match w.as_str() {
                "x" => [1.0, 0.0, 0.0],
                "y" => [0.0, 1.0, 0.0],
                "z" => [0.0, 0.0, 1.0],
                _ => {
                    let mut d =
                        Diagnostic::error(codes::UNKNOWN_WORD, format!("`{w}` is not an axis"))
                            .primary(e.span, "expected x, y, z, -x, -y, -z or [a, b, c]");
                    if let Some(s) = did_you_mean(&w, ["x", "y", "z"]) {
                        d = d.help(format!("did you mean `{s}`?"));
                    } else {
                        d = d.help("write `x`, `y`, `z`, `-x`, ... or a vector `[cos(30 deg), sin(30 deg), 0]`");
                    }
                    self.push(d);
                    return None;
                }
            };
            let s = if neg { -1.0 } else { 1.0 };
            return Some(Value::Vec3(
                [axis[0] * s, axis[1] * s, axis[2] * s],
                Dim::NONE,
            ));
        }
        let v = self.check_value_inner(&Ty::Vec3(Dim::NONE), Range::Any, inner, place)?;
        let Value::Vec3(mut a, _) = v else {
            return None;
        };
        let len = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if len < 1e-12 {
            self.push(
                Diagnostic::error(
                    codes::OUT_OF_RANGE,
                    format!("{} is a zero vector", place.text),
                )
                .primary(e.span, "has no direction"),
            );
            return None;
        }
        let s = if neg { -1.0 } else { 1.0 } / len;
        a.iter_mut().for_each(|x| *x *= s);
        Some(Value::Vec3(a, Dim::NONE))
    }

    fn check_ctor(
        &mut self,
        ctors: &[crate::schema::Ctor],
        e: &Expr,
        place: &Place,
    ) -> Option<Value> {
        let names: Vec<&str> = ctors.iter().map(|c| c.name).collect();
        let ExprKind::Call { func, args } = &strip_parens(e).kind else {
            self.push(
                Diagnostic::error(
                    codes::WRONG_TYPE,
                    format!(
                        "{} must be a call to {}",
                        place.text,
                        names
                            .iter()
                            .map(|n| format!("`{n}(...)`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
                .primary(e.span, "not a call")
                .help(format!(
                    "for example `{}({} = ...)`",
                    ctors[0].name,
                    ctors[0].args.first().map(|a| a.name).unwrap_or("")
                )),
            );
            return None;
        };
        let Some(ctor) = ctors.iter().find(|c| c.name == func.text) else {
            let mut d = Diagnostic::error(
                codes::UNKNOWN_WORD,
                format!("`{}` is not a valid form for {}", func.text, place.text),
            )
            .primary(func.span, format!("expected one of {}", names.join(", ")));
            d = match did_you_mean(&func.text, names.iter().copied()) {
                Some(s) => d.help(format!("did you mean `{s}(...)`?")),
                None => d.help(format!(
                    "write one of: {}",
                    names
                        .iter()
                        .map(|n| format!("{n}(...)"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            };
            self.push(d);
            return None;
        };
        let mut out: BTreeMap<String, Checked> = BTreeMap::new();
        let mut spans: BTreeMap<String, Span> = BTreeMap::new();
        let mut ok = true;
        // A misspelt argument is usually the missing one: report it once, as unknown.
        let mut misspelt = false;
        for (i, a) in args.iter().enumerate() {
            let arg_name = match &a.name {
                Some(n) => n.text.clone(),
                None if ctor.args.len() == 1 && i == 0 => ctor.args[0].name.to_string(),
                None => {
                    self.push(
                        Diagnostic::error(
                            codes::UNKNOWN_ARGUMENT,
                            format!("arguments of `{}` must be named", ctor.name),
                        )
                        .primary(a.span, "unnamed argument")
                        .help(format!(
                            "write `{}({} = ...)`; its arguments are {}",
                            ctor.name,
                            ctor.args[0].name,
                            arg_list(ctor)
                        )),
                    );
                    ok = false;
                    misspelt = true;
                    continue;
                }
            };
            let Some(spec) = ctor.arg(&arg_name) else {
                let mut d = Diagnostic::error(
                    codes::UNKNOWN_ARGUMENT,
                    format!("`{}` has no argument `{arg_name}`", ctor.name),
                )
                .primary(
                    a.name.as_ref().map(|n| n.span).unwrap_or(a.span),
                    "unknown argument",
                );
                d = match did_you_mean(&arg_name, ctor.args.iter().map(|x| x.name)) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.help(format!(
                        "the arguments of `{}` are {}",
                        ctor.name,
                        arg_list(ctor)
                    )),
                };
                self.push(d);
                ok = false;
                misspelt = true;
                continue;
            };
            if let Some(prev) = spans.get(&arg_name) {
                self.push(
                    Diagnostic::error(
                        codes::DUPLICATE_PROPERTY,
                        format!("argument `{arg_name}` is given twice"),
                    )
                    .primary(a.span, "given again here")
                    .secondary(*prev, "first given here"),
                );
                ok = false;
                continue;
            }
            spans.insert(arg_name.clone(), a.span);
            let arg_place =
                Place::new(format!("`{arg_name}` of `{}` in {}", ctor.name, place.text));
            match self.check_value(&spec.ty, spec.range, &a.value, &arg_place) {
                Some(c) => {
                    out.insert(arg_name, c);
                }
                None => ok = false,
            }
        }
        for spec in ctor.args {
            if spec.req == crate::schema::Req::Required
                && !spans.contains_key(spec.name)
                && !misspelt
            {
                self.push(
                    Diagnostic::error(
                        codes::UNKNOWN_ARGUMENT,
                        format!("`{}` needs the argument `{}`", ctor.name, spec.name),
                    )
                    .primary(e.span, format!("`{}` missing", spec.name))
                    .help(format!(
                        "add `{} = ...` ({})",
                        spec.name,
                        spec.doc.trim_end_matches('.')
                    )),
                );
                ok = false;
            }
        }
        if !ok {
            return None;
        }
        // Defaults of omitted arguments, so later stages see every value.
        for spec in ctor.args {
            if let (false, Some(d)) = (out.contains_key(spec.name), spec.default) {
                if let Some(c) = self.default_value(spec, d, e.span) {
                    out.insert(spec.name.to_string(), c);
                }
            }
        }
        Some(Value::Call {
            name: ctor.name.to_string(),
            args: out,
        })
    }

    /// The schema default as a checked value (defaults are written in the language).
    pub fn default_value(
        &mut self,
        spec: &crate::schema::Prop,
        text: &str,
        span: Span,
    ) -> Option<Checked> {
        // Defaults are schema constants: each is parsed and checked once per checker
        // (they name no parameter, so the value is the same for every item).
        let key = (spec.name, format!("{text}\u{0}{}", describe(&spec.ty)));
        if let Some(c) = self.default_cache.get(&key) {
            let mut c = c.clone();
            c.span = span;
            return Some(c);
        }
        let e = crate::syntax::parse_expr(text).ok()?;
        let saved = std::mem::take(&mut self.diags);
        let v = self.check_value(&spec.ty, Range::Any, &e, &Place::new(spec.name.to_string()));
        self.diags = saved;
        let v = v.map(|mut c| {
            c.span = span;
            c.defaulted = true;
            c
        });
        if let Some(c) = &v {
            self.default_cache.insert(key, c.clone());
        }
        v
    }

    pub fn expect_dim(&mut self, n: &Num, dim: Dim, e: &Expr, place: &Place) -> Option<()> {
        if n.dim == dim {
            return Some(());
        }
        let examples = dim.example_units();
        let d = if n.dim.is_none() {
            let written = match &strip_parens(e).kind {
                ExprKind::Number { text, .. } => Some(text.clone()),
                _ => None,
            };
            let mut d = Diagnostic::error(
                codes::MISSING_UNIT,
                format!(
                    "{} needs a unit: expected {}",
                    place.text,
                    dim.with_article()
                ),
            )
            .primary(e.span, "a plain number has no unit");
            d = match (written, examples.is_empty()) {
                (Some(t), false) => d.help(format!(
                    "write the unit after the number, e.g. `{t} {}`; accepted units: {examples}",
                    examples.split(", ").next().unwrap_or("")
                )),
                _ => d.help(format!("accepted units: {examples}")),
            };
            d
        } else if dim.is_none() {
            Diagnostic::error(
                codes::WRONG_DIMENSION,
                format!(
                    "{} is a plain number, found {}",
                    place.text,
                    n.dim.with_article()
                ),
            )
            .primary(e.span, format!("this is {}", n.dim.with_article()))
            .help("remove the unit")
        } else {
            let mut d = Diagnostic::error(
                codes::WRONG_DIMENSION,
                format!(
                    "{} must be {}, found {}",
                    place.text,
                    dim.with_article(),
                    n.dim.with_article()
                ),
            )
            .primary(e.span, format!("this is {}", n.dim.with_article()));
            if n.dim == Dim::RATE && dim == Dim::SPEED {
                d = d.help("a bare rate such as sqrt(k / m) is an angular frequency in rad/s: multiply it by `1 rad`");
            } else if !examples.is_empty() {
                d = d.help(format!("accepted units: {examples}"));
            }
            d
        };
        self.push(d);
        None
    }

    pub fn expect_range(
        &mut self,
        si: f64,
        dim: Dim,
        range: Range,
        span: Span,
        place: &Place,
    ) -> Option<()> {
        let q = |v: f64| crate::render::quantity(v, dim);
        if range.admits(si) {
            if let Some((lo, hi)) = crate::schema::plausible(dim) {
                if si.abs() > hi || (si.abs() < lo && si != 0.0) {
                    let (bound, side) = if si.abs() > hi {
                        (hi, "above")
                    } else {
                        (lo, "below")
                    };
                    self.push(
                        Diagnostic::warning(
                            codes::IMPLAUSIBLE_MAGNITUDE,
                            format!(
                                "{} is {}, {side} {} and far outside any machine",
                                place.text,
                                q(si),
                                q(bound)
                            ),
                        )
                        .primary(span, "implausible magnitude")
                        .help("check the exponent and the unit; a rigid link can stay very stiff, but the solvers lose accuracy (or fail) many decades beyond the rest of the model"),
                    );
                }
            }
            return Some(());
        }
        let need = match range {
            Range::Any => "finite".to_string(),
            Range::Positive => "greater than zero".into(),
            Range::NonNegative => "zero or more".into(),
            Range::Open(lo, hi) => format!("strictly between {} and {}", q(lo), q(hi)),
            Range::HalfOpen(lo, hi) => format!("at least {} and less than {}", q(lo), q(hi)),
            Range::AtLeast(lo) => format!("at least {}", q(lo)),
        };
        self.push(
            Diagnostic::error(
                codes::OUT_OF_RANGE,
                format!("{} must be {need}, found {}", place.text, q(si)),
            )
            .primary(span, "physically impossible value")
            .help(format!("give {} a value {need}", place.text)),
        );
        None
    }

    /// Resolve a name to an item or node of one of `kinds`.
    pub fn resolve_ref(
        &mut self,
        name: &str,
        kinds: &[&str],
        span: Span,
        place: &Place,
    ) -> Option<String> {
        if kinds.contains(&"param") && self.params.contains_key(name) {
            self.used_params.insert(name.to_string());
            return Some(name.to_string());
        }
        match self.symbols.get(name) {
            Some(sym) if kinds.contains(&sym.kind.as_str()) => Some(name.to_string()),
            Some(sym) => {
                let d = Diagnostic::error(
                    codes::WRONG_KIND_REF,
                    format!(
                        "{} must name a {}, but `{name}` is {}",
                        place.text,
                        kinds.join(" or "),
                        article(&sym.kind)
                    ),
                )
                .primary(span, format!("expected a {}", kinds.join(" or ")))
                .secondary(
                    sym.span,
                    format!("`{name}` is declared here as {}", article(&sym.kind)),
                );
                self.push(d);
                None
            }
            None => {
                let candidates: Vec<String> = self
                    .symbols
                    .iter()
                    .filter(|(_, s)| kinds.contains(&s.kind.as_str()))
                    .map(|(n, _)| n.clone())
                    .chain(if kinds.contains(&"param") {
                        self.params.keys().cloned().collect()
                    } else {
                        Vec::new()
                    })
                    .collect();
                let mut d = Diagnostic::error(
                    codes::UNKNOWN_NAME,
                    format!("unknown {} `{name}`", kinds.join(" or ")),
                )
                .primary(span, "not declared anywhere in the file");
                d = match did_you_mean(name, candidates.iter().map(String::as_str)) {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None if candidates.is_empty() => {
                        d.help(format!("declare a {} named `{name}`", kinds[0]))
                    }
                    None => {
                        let mut c = candidates.clone();
                        c.truncate(6);
                        d.help(format!("known names of that kind: {}", c.join(", ")))
                    }
                };
                self.push(d);
                None
            }
        }
    }
}

fn arg_list(c: &crate::schema::Ctor) -> String {
    c.args
        .iter()
        .map(|a| format!("`{}`", a.name))
        .collect::<Vec<_>>()
        .join(", ")
}

fn scale_shown(a: &Num, b: &Num, div: bool) -> Option<crate::model::Shown> {
    // `2 * backlash` keeps backlash's unit when the other side is a plain number.
    match (&a.shown, &b.shown) {
        (Some(x), Some(y)) if y.unit.is_empty() && !(div && y.value == 0.0) => Some(Shown {
            value: if div {
                x.value / y.value
            } else {
                x.value * y.value
            },
            unit: x.unit.clone(),
        }),
        (Some(x), Some(y)) if x.unit.is_empty() && !div => Some(Shown {
            value: x.value * y.value,
            unit: y.unit.clone(),
        }),
        _ => None,
    }
}

pub fn strip_parens(e: &Expr) -> &Expr {
    match &e.kind {
        ExprKind::Paren(x) => strip_parens(x),
        _ => e,
    }
}

/// The plain name of a bare reference.
pub fn plain_ref(e: &Expr) -> Option<String> {
    match &strip_parens(e).kind {
        ExprKind::Ref(n) => n.as_plain().map(str::to_string),
        _ => None,
    }
}

pub fn article(kind: &str) -> String {
    match kind.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => format!("an {kind}"),
        _ => format!("a {kind}"),
    }
}
