//! The `fit` block of a checked model as typed values: the free params (name, dimension,
//! bounds, start) and the targets (what is measured, its value in SI, its weight).

use crate::diagnostics::{codes, Diagnostic};
use crate::model::{Checked, Model, Value};
use crate::units::Dim;

/// A param the fit varies, within `lo ..= hi` (SI, both positive).
#[derive(Debug, Clone)]
pub(crate) struct FreeParam {
    pub name: String,
    pub dim: Dim,
    pub lo: f64,
    pub hi: f64,
    /// The model's value, moved into the bounds.
    pub start: f64,
}

/// What a target measures.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Quantity {
    /// The natural frequency (Hz) of the target's mode: `order` among the measured modes
    /// (1-based), paired by order or by the words of `describe`.
    Frequency {
        order: usize,
        describe: Option<String>,
    },
    /// The static mean normal force (N) of a mesh.
    MeshForce { mesh: String },
    /// The static load share of a mesh.
    LoadShare { mesh: String },
}

#[derive(Debug, Clone)]
pub(crate) struct Target {
    pub quantity: Quantity,
    /// The measured value: Hz for a frequency, N for a force, a fraction for a share.
    pub value: f64,
    pub weight: f64,
    /// Where it is written (for E1113).
    pub span: crate::syntax::ast::Span,
}

impl Target {
    /// The scale of the target's relative residual: `|value|`, or 1 for a zero target.
    pub fn scale(&self) -> f64 {
        if self.value != 0.0 {
            self.value.abs()
        } else {
            1.0
        }
    }

    /// A short name for tables: `f3`, `F left_input_upper`, `share left_input_upper`.
    pub fn label(&self) -> String {
        match &self.quantity {
            Quantity::Frequency { order, .. } => format!("f{order}"),
            Quantity::MeshForce { mesh } => format!("F {mesh}"),
            Quantity::LoadShare { mesh } => format!("share {mesh}"),
        }
    }

    /// The unit the target's values are printed in.
    pub fn unit(&self) -> &'static str {
        match self.quantity {
            Quantity::Frequency { .. } => "Hz",
            Quantity::MeshForce { .. } => "N",
            Quantity::LoadShare { .. } => "",
        }
    }
}

/// A `fit` block.
#[derive(Debug, Clone)]
pub(crate) struct FitSpec {
    pub name: String,
    pub name_span: crate::syntax::ast::Span,
    pub free: Vec<FreeParam>,
    pub targets: Vec<Target>,
    pub iterations: usize,
}

fn arg<'a>(args: &'a Args, key: &str) -> Option<&'a Value> {
    args.get(key).map(|c| &c.value)
}

type Args = std::collections::BTreeMap<String, Checked>;

fn calls(v: Option<&Checked>) -> Vec<(&str, &Args, crate::syntax::ast::Span)> {
    let Some(Value::List(entries)) = v.map(|c| &c.value) else {
        return Vec::new();
    };
    entries
        .iter()
        .filter_map(|e| match &e.value {
            Value::Call { name, args } => Some((name.as_str(), args, e.span)),
            _ => None,
        })
        .collect()
}

fn free_param(model: &Model, args: &Args) -> Option<FreeParam> {
    let Some(Value::Ref(name)) = arg(args, "param") else {
        return None;
    };
    let p = model.params.get(name)?;
    let lo = args.get("from")?.si()?;
    let hi = args.get("to")?.si()?;
    Some(FreeParam {
        name: name.clone(),
        dim: p.value.dim,
        lo,
        hi,
        start: p.value.si.clamp(lo, hi),
    })
}

fn target(name: &str, args: &Args, span: crate::syntax::ast::Span) -> Option<Target> {
    let value = args.get("value")?.si()?;
    let weight = args.get("weight").and_then(Checked::si).unwrap_or(1.0);
    let mesh = || match arg(args, "mesh") {
        Some(Value::Ref(m)) => Some(m.clone()),
        _ => None,
    };
    let (quantity, value) = match name {
        "frequency" => {
            let order = args.get("mode")?.si()? as usize;
            let describe = match arg(args, "describe") {
                Some(Value::Str(s)) => Some(s.clone()),
                _ => None,
            };
            // Frequencies are held in rad/s in the model; the fit compares Hz.
            (
                Quantity::Frequency { order, describe },
                value / (2.0 * std::f64::consts::PI),
            )
        }
        "mesh_force" => (Quantity::MeshForce { mesh: mesh()? }, value),
        "load_share" => (Quantity::LoadShare { mesh: mesh()? }, value),
        _ => return None,
    };
    Some(Target {
        quantity,
        value,
        weight,
        span,
    })
}

/// The model's first `fit` block (or the one named `name`), typed. The checker has
/// already validated it; a model without one gives E1115.
pub(crate) fn fit_spec(model: &Model, name: Option<&str>) -> Result<FitSpec, Diagnostic> {
    let item = model
        .order
        .iter()
        .filter_map(|n| model.items.get(n))
        .find(|it| it.kind == "fit" && name.is_none_or(|w| it.name == w));
    let Some(item) = item else {
        let what = name.map_or("a `fit` block".to_string(), |n| {
            format!("the fit block `{n}`")
        });
        return Err(Diagnostic::error(
            codes::FIT_NO_BLOCK,
            format!("the model has no {}", what.trim_start_matches("a ")),
        )
        .help("add `fit NAME { free = [bounds(param = ..., from = ..., to = ...)]  targets = [...] }` (docs/language.md, \"Model updating\")"));
    };
    let free = calls(item.get("free"))
        .into_iter()
        .filter_map(|(_, args, _)| free_param(model, args))
        .collect();
    let targets = calls(item.get("targets"))
        .into_iter()
        .filter_map(|(n, args, span)| target(n, args, span))
        .collect();
    let iterations = item.si("iterations").map_or(50, |v| v as usize);
    Ok(FitSpec {
        name: item.name.clone(),
        name_span: item.name_span,
        free,
        targets,
        iterations,
    })
}
