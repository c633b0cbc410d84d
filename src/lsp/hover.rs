//! Hover text: a property's documentation from the schema; a parameter's value as
//! written and in SI; an item's derived values from the checked model and its lowered
//! element graph (the numbers `gear check --explain` and `gear build` print).

use super::document::Document;
use super::symbols::DefKind;
use crate::lower::ElementGraph;
use crate::model::Model;
use crate::render::{number, quantity};
use crate::schema::{self, Prop, Ty};
use crate::syntax::ast::{Expr, ExprKind, Item, Span, Statement, TemplateEntry};
use crate::units::Dim;
use std::fmt::Write;

const RPM_PER_RAD_S: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// The hover text (markdown) at byte `offset` and the span it is about.
pub(crate) fn hover(doc: &Document, offset: usize) -> Option<(String, Span)> {
    if let Some(o) = doc.symbols.at(offset) {
        let kind = doc.symbols.def(&o.key).map(|d| d.kind.clone());
        let text = match kind {
            Some(DefKind::Param) => param_text(doc, &o.key),
            Some(DefKind::Template) => Some(format!("**template** `{}`", o.key)),
            Some(DefKind::TemplateParam(t)) => {
                let name = o.key.rsplit("::").next().unwrap_or(&o.key);
                Some(format!("parameter `{name}` of template `{t}`"))
            }
            Some(DefKind::Item(_)) | Some(DefKind::Station(_)) | None => named_text(doc, &o.key),
        };
        if let Some(t) = text {
            return Some((t, o.span));
        }
    }
    let ast = doc.ast.as_ref()?;
    for it in all_items(&ast.statements) {
        if let Some(found) = item_syntax_hover(it, offset) {
            return Some(found);
        }
    }
    None
}

/// Every item of the file, those in template bodies included.
pub(crate) fn all_items(statements: &[Statement]) -> impl Iterator<Item = &Item> {
    statements.iter().flat_map(|st| {
        let items: Vec<&Item> = match st {
            Statement::Item(i) => vec![i],
            Statement::Template(t) => t
                .body
                .iter()
                .filter_map(|e| match e {
                    TemplateEntry::Item(i) => Some(i),
                    TemplateEntry::Use(_) => None,
                })
                .collect(),
            Statement::Param(_) | Statement::Use(_) => Vec::new(),
        };
        items
    })
}

/// Hover over the syntax of an item: its kind word, a property key, a constructor or
/// one of its argument names.
fn item_syntax_hover(it: &Item, offset: usize) -> Option<(String, Span)> {
    let inside = |s: Span| s.start <= offset && offset <= s.end;
    let kind = schema::kind(&it.kind.text);
    if inside(it.kind.span) {
        let doc = kind.map(|k| k.doc).unwrap_or("not an item kind");
        return Some((format!("**{}**: {doc}", it.kind.text), it.kind.span));
    }
    for p in &it.props {
        if !inside(p.span) {
            continue;
        }
        let prop = kind.and_then(|k| k.prop(&p.key.text));
        if inside(p.key.span) {
            let text = match prop {
                Some(pr) => prop_text(&it.kind.text, pr),
                None => format!("`{}` is not a property of `{}`", p.key.text, it.kind.text),
            };
            return Some((text, p.key.span));
        }
        if let Some(pr) = prop {
            return call_hover(&p.value, pr, offset);
        }
    }
    None
}

/// Hover over a constructor call in a property's value (`ratio(zeta = 0.03)`).
fn call_hover(value: &Expr, prop: &Prop, offset: usize) -> Option<(String, Span)> {
    let ctors = match prop.ty {
        Ty::Ctor(cs) => cs,
        Ty::Either(tys) => tys
            .iter()
            .find_map(|t| match t {
                Ty::Ctor(cs) => Some(*cs),
                _ => None,
            })
            .unwrap_or(&[]),
        _ => &[],
    };
    let ExprKind::Call { func, args } = &value.kind else {
        return None;
    };
    let ctor = ctors.iter().find(|c| c.name == func.text)?;
    if func.span.start <= offset && offset <= func.span.end {
        return Some((format!("**{}(...)**: {}", ctor.name, ctor.doc), func.span));
    }
    args.iter().find_map(|a| {
        let n = a.name.as_ref()?;
        let inside = n.span.start <= offset && offset <= n.span.end;
        let arg = ctor.arg(&n.text).filter(|_| inside)?;
        Some((prop_text(ctor.name, arg), n.span))
    })
}

/// A property's documentation: form, unit, range and default, from the schema.
pub(crate) fn prop_text(owner: &str, p: &Prop) -> String {
    let mut s = format!("**{owner}.{}**: {}\n\n", p.name, p.doc);
    let _ = write!(s, "- value: {}", schema::describe(&p.ty));
    if let Ty::Qty(d) = p.ty {
        if !d.is_none() {
            let _ = write!(s, "; units such as {}", d.example_units());
        }
    }
    s.push('\n');
    let _ = writeln!(
        s,
        "- {}",
        match (p.req, p.default) {
            (schema::Req::Required, _) => "required".to_string(),
            (_, Some(d)) => format!("default `{d}`"),
            (_, None) => "optional".to_string(),
        }
    );
    if p.range != schema::Range::Any {
        let _ = writeln!(s, "- range: {:?}", p.range);
    }
    s
}

fn si_text(si: f64, dim: Dim) -> String {
    let unit = dim.si_unit();
    if unit.is_empty() {
        number(si)
    } else {
        format!("{} {unit}", number(si))
    }
}

/// A parameter: its expression as written, its value in the unit written and in SI.
fn param_text(doc: &Document, name: &str) -> Option<String> {
    let written = doc.ast.as_ref().and_then(|f| {
        f.statements.iter().find_map(|st| match st {
            Statement::Param(p) if p.name.text == name => Some(crate::fmt::inline(&p.value)),
            _ => None,
        })
    });
    let mut s = format!("**param** `{name}` = `{}`", written.unwrap_or_default());
    if let Some(p) = doc.outcome.model.as_ref().and_then(|m| m.params.get(name)) {
        let _ = write!(
            s,
            "\n\n- value: {} = {} (SI)",
            p.value.display(),
            si_text(p.value.si, p.value.dim)
        );
        if !p.value.dim.is_none() {
            let _ = write!(s, "\n- dimension: {}", p.value.dim);
        }
    }
    Some(s)
}

/// An item or node by name: its kind and what the checked and lowered model derive
/// for it.
fn named_text(doc: &Document, name: &str) -> Option<String> {
    let model = doc.outcome.model.as_ref()?;
    let graph = crate::lower::lower(model).ok();
    if let Some(it) = model.items.get(name) {
        let mut s = format!("**{}** `{name}`", it.kind);
        if let Some(k) = schema::kind(&it.kind) {
            let _ = write!(s, ": {}", k.doc);
        }
        s.push_str("\n\n");
        body_lines(&mut s, model, graph.as_ref(), name);
        mesh_lines(&mut s, model, graph.as_ref(), name);
        for d in model.derivations.iter().filter(|d| d.item == name) {
            let _ = writeln!(s, "- {} = {}   ({})", d.quantity, d.value, d.how);
        }
        return Some(s);
    }
    let node = model.nodes.get(name)?;
    let mut s = format!("**node** `{name}` on `{}`\n\n", node.owner);
    if node.placed {
        let p = node.position;
        let _ = writeln!(
            s,
            "- position: [{}, {}, {}] mm",
            number(p[0] * 1e3),
            number(p[1] * 1e3),
            number(p[2] * 1e3)
        );
    }
    if let Some(w) = model.node_speeds.get(name) {
        let _ = writeln!(s, "- speed: {} rpm", number(w * RPM_PER_RAD_S));
    }
    Some(s)
}

/// Mass, inertias, pitch radius and speed of a body (gear or disk).
fn body_lines(s: &mut String, model: &Model, graph: Option<&ElementGraph>, name: &str) {
    if let Some(b) = graph.and_then(|g| g.bodies.iter().find(|b| b.name == name)) {
        let _ = writeln!(s, "- mass: {}", quantity(b.mass, Dim::MASS));
        let _ = writeln!(s, "- polar inertia: {}", quantity(b.jp, Dim::INERTIA));
        let _ = writeln!(s, "- diametral inertia: {}", quantity(b.jd, Dim::INERTIA));
    }
    if let Some(g) = model.gears.get(name) {
        let _ = writeln!(
            s,
            "- {} gear, z = {}, module {}, pitch radius {}",
            g.kind,
            g.teeth,
            quantity(g.module, Dim::LENGTH),
            quantity(g.pitch_radius, Dim::LENGTH)
        );
    }
    if let Some(w) = model.body_speed(name) {
        let _ = writeln!(s, "- speed: {} rpm", number(w * RPM_PER_RAD_S));
    }
}

/// A mesh's mean stiffness (as `gear build` assembles it), contact ratio, radii, ratio
/// and mesh frequency.
fn mesh_lines(s: &mut String, model: &Model, graph: Option<&ElementGraph>, name: &str) {
    let Some(m) = model.meshes.get(name) else {
        return;
    };
    let _ = writeln!(
        s,
        "- {} mesh: `{}` -> `{}`, ratio {}",
        m.kind,
        m.pinion,
        m.gear,
        number(m.ratio)
    );
    // The one home of a mesh's tooth-passing rate (relative to a rotating carrier).
    if let Some(f) = model.mesh_frequency_hz(m) {
        let _ = writeln!(s, "- mesh frequency: {} Hz", number(f));
    }
    let Some(e) = graph.and_then(|g| g.meshes.iter().find(|e| e.name == name)) else {
        return;
    };
    let _ = writeln!(
        s,
        "- mean stiffness: {} N/m ({})",
        number(e.k_mean),
        e.stiffness_how
    );
    if let Some(eps) = e.contact_ratio {
        let _ = writeln!(s, "- transverse contact ratio eps_alpha: {}", number(eps));
    }
    if let Some(eps) = e.overlap_ratio.filter(|&b| b > 0.0) {
        let _ = writeln!(s, "- overlap ratio eps_beta: {}", number(eps));
    }
    let _ = writeln!(
        s,
        "- pitch radii: {} / {}",
        quantity(e.radii[0], Dim::LENGTH),
        quantity(e.radii[1], Dim::LENGTH)
    );
    let _ = writeln!(
        s,
        "- moment arms on the line of action (base radii): {} / {}",
        quantity(e.arms[0].abs(), Dim::LENGTH),
        quantity(e.arms[1].abs(), Dim::LENGTH)
    );
    let _ = writeln!(s, "- damping: {} N*s/m", number(e.damping));
}
