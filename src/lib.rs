//! `gear`: a compiler and solver suite for gear-transmission dynamics.
//!
//! The pipeline (see `ARCHITECTURE.md`): `syntax` (text to AST) -> `expand`
//! (templates) -> `check` (typed [`model::Model`] in SI units, or diagnostics) ->
//! lowering and solvers. `fmt` and `diff` work on the AST and the checked model.

pub mod analysis;
pub mod assemble;
pub mod check;
pub mod diagnostics;
pub mod diff;
pub mod dynamics;
pub mod elements;
pub mod expand;
pub mod fmt;
pub mod gear_kind;
pub mod limits;
pub mod lower;
pub mod model;
pub mod pipeline;
pub mod plot;
pub mod post;
pub mod render;
pub mod report;
pub mod results;
pub mod run;
pub mod schema;
pub mod simulate;
pub mod solve;
pub mod sweep;
pub mod syntax;
pub mod units;

#[cfg(test)]
pub(crate) mod test_models;

pub use check::{check_path, check_source, quantity_arg, Options, Outcome};
pub use diagnostics::Diagnostic;
pub use model::Model;

/// Parse and check a model: the typed model, or every diagnostic found.
pub fn compile(source: &str) -> Result<Model, Vec<Diagnostic>> {
    let out = check_source(source, &Options::default());
    match out.model {
        Some(m) => Ok(m),
        None => Err(out.diagnostics),
    }
}
