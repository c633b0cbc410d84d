//! Why a periodic orbit or a branch could not be computed: one typed error whose
//! variants become coded diagnostics (E1090-E1095) through [`IntoDiagnostics`].

use crate::diagnostics::{codes, Diagnostic, IntoDiagnostics};
use crate::dynamics::DynamicsError;

/// A failure of `gear continue` (or of the shooting under it).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinueError {
    /// E1090: nothing makes the system periodic in time.
    #[error("the model is not periodic in time: {why}")]
    NotPeriodic { why: String, help: String },
    /// E1091: Newton's method on the shooting residual did not converge.
    #[error("no periodic orbit found at {at}: {why}")]
    NoConvergence {
        at: String,
        why: String,
        /// The relative residual of the last iterate, when Newton ran out of iterations.
        residual: Option<f64>,
    },
    /// E1092: the arclength step was halved below its minimum.
    #[error("the branch cannot be followed past {at}: the arclength step was halved to its minimum ({min:.0e}) and the corrector still found no point ({cause})")]
    StepTooSmall {
        at: String,
        min: f64,
        cause: Box<ContinueError>,
    },
    /// E1093: `--param NAME` names no param of the model.
    #[error("`{name}` is not a param of the model")]
    UnknownParam {
        name: String,
        params: Vec<String>,
        suggestion: Option<String>,
    },
    /// E1094: a period that is not a whole number of mesh periods.
    #[error("{what}")]
    PeriodNotWhole { what: String, help: String },
    /// E1095: the linear algebra of the continuation failed (singular Jacobian, no
    /// multipliers).
    #[error("at {at}: {why}")]
    Numerical { at: String, why: String },
    /// The time integration of a period failed (its own code).
    #[error("at {at}: {error}")]
    Dynamics { at: String, error: DynamicsError },
    /// The model's own diagnostics (an unknown probe name, E1070), exit 1.
    #[error("{}", .0.iter().map(|d| format!("{}: {}", d.code, d.message)).collect::<Vec<_>>().join("; "))]
    Model(Vec<Diagnostic>),
    /// A flag's value is unusable (no code, exit 2).
    #[error("{0}")]
    Usage(String),
    /// A result file could not be written or read (no code, exit 2).
    #[error("{0}")]
    Io(String),
}

impl ContinueError {
    /// The exit code: 2 for a command-line or file error, 1 when the model fails.
    pub fn exit_code(&self) -> u8 {
        match self {
            ContinueError::Usage(_)
            | ContinueError::Io(_)
            | ContinueError::UnknownParam { .. }
            | ContinueError::PeriodNotWhole { .. } => 2,
            _ => 1,
        }
    }

    /// `self` at parameter value `at` (a dynamics error or a failure without a place).
    pub(crate) fn shooting(at: &str, e: super::shooting::ShootError) -> ContinueError {
        use super::shooting::ShootError;
        match e {
            ShootError::Dynamics(error) => ContinueError::Dynamics {
                at: at.to_string(),
                error,
            },
            ShootError::Singular => ContinueError::Numerical {
                at: at.to_string(),
                why: e.to_string(),
            },
            ShootError::NotConverged { residual, .. } => ContinueError::NoConvergence {
                at: at.to_string(),
                why: e.to_string(),
                residual: Some(residual),
            },
        }
    }
}

impl IntoDiagnostics for ContinueError {
    fn into_diagnostics(self) -> Vec<Diagnostic> {
        let message = self.to_string();
        match self {
            ContinueError::NotPeriodic { help, .. } => {
                vec![Diagnostic::error(codes::NOT_PERIODIC, message).help(help)]
            }
            ContinueError::NoConvergence { residual, .. } => {
                let d = Diagnostic::error(codes::SHOOTING_NO_CONVERGENCE, message);
                let d = match residual {
                    Some(r) => d.note(format!("the last relative residual was {r:.3e} (converged below 1e-10)")),
                    None => d,
                };
                vec![d.help("start nearer the orbit (--start at a value where the response is settled), give the --period of the motion that settles there (`gear simulate --floquet` reports it), give more --points-per-cycle, or continue over a smaller range")]
            }
            ContinueError::StepTooSmall { .. } => vec![Diagnostic::error(
                codes::CONTINUATION_STEP_TOO_SMALL,
                message,
            )
            .help("the branch may end here or turn too sharply: give more --points-per-cycle, or start a new branch past this value with --start")],
            ContinueError::UnknownParam {
                params, suggestion, ..
            } => {
                let d = Diagnostic::error(codes::UNKNOWN_CONTINUATION_PARAM, message);
                let known = if params.is_empty() {
                    "the model has no params".to_string()
                } else {
                    format!("the model's params: {}", params.join(", "))
                };
                let d = d.note(known);
                vec![match suggestion {
                    Some(s) => d.help(format!("did you mean `{s}`?")),
                    None => d.help("give --param speed, frequency_ratio or one of the model's params"),
                }]
            }
            ContinueError::PeriodNotWhole { help, .. } => {
                vec![Diagnostic::error(codes::PERIOD_NOT_WHOLE, message).help(help)]
            }
            ContinueError::Numerical { .. } => vec![Diagnostic::error(
                codes::CONTINUATION_SINGULAR,
                message,
            )
            .help("a multiplier sits at exactly 1 here (a free or undamped motion, or a fold): start the branch at another value with --start")],
            ContinueError::Dynamics { at, error } => error
                .into_diagnostics()
                .into_iter()
                .map(|mut d| {
                    d.message = format!("at {at}: {}", d.message);
                    d
                })
                .collect(),
            ContinueError::Model(d) => d,
            ContinueError::Usage(_) | ContinueError::Io(_) => {
                vec![Diagnostic::error(codes::UNCODED, message)]
            }
        }
    }
}

/// `--period` (or `period = ...`): a whole number of mesh periods, 1 to 64.
pub(crate) fn whole_period(value: f64) -> Result<usize, ContinueError> {
    if value.fract() != 0.0 || !value.is_finite() {
        return Err(ContinueError::PeriodNotWhole {
            what: format!("period {value}: an orbit lasts a whole number of mesh periods"),
            help: "give --period 1 for the mesh period, 2 for a period-doubled branch, and so on"
                .into(),
        });
    }
    if !(1.0..=64.0).contains(&value) {
        return Err(ContinueError::Usage(
            "--period must be 1 to 64 mesh periods".into(),
        ));
    }
    Ok(value as usize)
}
