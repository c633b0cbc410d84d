//! Model updating (issue 17): the `fit` block's free params and targets as typed values
//! (`spec`), the weighted least-squares fit in log(param) by Levenberg-Marquardt with
//! analytic eigenvalue sensitivities (`solver`), and what `gear fit` prints and writes
//! (`report`).
//!
//! The model is compiled again at every trial value from the AST in memory with typed
//! overrides (`pipeline::Compiled::with_overrides`), never read from disk. `spec` is the
//! one place that reads the checked `Model` (its `fit` item and the params' values), as
//! `lower::analysis` does for analysis blocks; `solver` works on assembled `System`s and
//! the static and undamped solvers of `solve`.

mod lm;
mod report;
mod solver;
mod spec;
#[cfg(test)]
mod tests;

pub(crate) use report::{fit_outputs, run_fit, FitArgs, FitError};
