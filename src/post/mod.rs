//! Post-processing of sampled signals: the statistics, Poincare sections, spectra,
//! motion classes, Lyapunov exponents and jumps that `gear simulate` and `gear sweep`
//! report, plus CSV and atomic file writing.
//!
//! Everything here works on plain slices of samples and knows nothing of the model or
//! the integrators, so each piece is tested alone against closed forms. Functions
//! return [`PostError`] instead of panicking on bad input (empty or non-finite data,
//! impossible arguments).

pub mod classify;
pub mod csv;
pub mod error;
pub mod io;
pub mod jumps;
pub mod lyapunov;
pub mod poincare;
pub mod spectrum;
pub mod stats;
#[cfg(test)]
mod validation_tests;

pub use classify::{
    classify_motion, correlation_dimension, order_preservation, system_motion, transient_visible,
    Classification, ClassifyOptions, MeshMotion, Motion, MotionInput,
};
pub use csv::{csv_number, sweep_csv, sweep_csv_header, sweep_csv_row, CsvColumns, SweepCsvRow};
pub use error::PostError;
pub use io::{remove_stale_temporaries, write_atomic};
pub use jumps::{detect_jumps, group_jumps, Jump, JumpGroup, JumpOptions, MeshCurve, MeshJump};
pub use lyapunov::{
    lyapunov_benettin, lyapunov_benettin_projected, lyapunov_rosenstein, BenettinOptions,
    LyapunovEstimate, RosensteinOptions,
};
pub use poincare::{poincare_points, poincare_samples, PoincareOptions};
pub use spectrum::{
    amplitude_spectrum, assign_orders, dominant_peaks, line_fraction, BaseFrequency, OrderMatch,
    OrderOptions, Peak, PeakOptions, Spectrum, SpectrumOptions, Window,
};
pub use stats::{contact_fractions, window_stats, ContactFractions, ContactState, WindowStats};
