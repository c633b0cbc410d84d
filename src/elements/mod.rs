//! Element library: one file per element kind, each giving its own matrices.
//!
//! Every element speaks the same node language so that an assembler can add its matrices
//! without knowing what the element is:
//!
//! * A node has 6 DOF in the order `[x, y, z, rx, ry, rz]` (indices [`X`] .. [`RZ`]):
//!   three translations and a small rotation *vector* (right-handed, radians).
//! * A two-node element has 12 DOF: node 1's six, then node 2's six.
//! * Shaft-like elements are written in a local frame with `z` along the shaft axis and
//!   spin about `+z`; [`transform`] rotates them into the global frame.
//! * With rotation vectors, a rigid rotation `theta` moves a point at offset `r` by
//!   `theta x r`. Along a shaft this means `ry` is the `+x` slope (`dx/dz`) and `rx` is the
//!   `-y` slope (`-dy/dz`). Bending in the y-z plane therefore carries a sign flip on the
//!   rotation that the x-z plane does not; see [`shaft`].
//! * Gyroscopic matrices are given per rad/s of spin, for the equation
//!   `M q'' + (C + Omega G) q' + K q = f`.

pub mod bearing;
pub mod mesh;
pub mod rotor;
pub mod shaft;
pub mod transform;

#[cfg(test)]
pub(crate) mod test_support;
#[cfg(test)]
mod validation;

pub use bearing::{Bearing, TorsionalCoupling};
pub use mesh::GearMesh;
pub use rotor::RigidRotor;
#[cfg(test)]
pub use shaft::ShearModel;
pub use shaft::{Material, ShaftElement, ShaftSection};
pub use transform::{frame_from_axis, lift12, lift6, to_global12, to_global6};

use nalgebra::{SMatrix, SVector};

/// 6x6 matrix on one node's DOFs.
pub type Mat6 = SMatrix<f64, 6, 6>;
/// 12x12 matrix on a two-node element's DOFs.
pub type Mat12 = SMatrix<f64, 12, 12>;
/// 12-entry vector on a two-node element's DOFs.
pub type Vec12 = SVector<f64, 12>;

#[cfg(test)]
/// Number of DOF per node.
pub const NODE_DOF: usize = 6;
/// Translation along x.
pub const X: usize = 0;
/// Translation along y.
pub const Y: usize = 1;
/// Translation along z (axial in a shaft's local frame).
pub const Z: usize = 2;
/// Rotation-vector component about x.
pub const RX: usize = 3;
/// Rotation-vector component about y.
pub const RY: usize = 4;
/// Rotation-vector component about z (torsion / spin in a shaft's local frame).
pub const RZ: usize = 5;

/// Why an element could not be built. Element constructors check their inputs so that the
/// matrix methods can be infallible: a bad diameter should fail where it is given, not show up
/// later as NaN frequencies.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ElementError {
    /// A quantity that must be finite and strictly positive was not.
    #[error("{what} must be finite and > 0, got {value}")]
    NotPositive {
        /// Name of the quantity.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that must be finite and non-negative was not.
    #[error("{what} must be finite and >= 0, got {value}")]
    Negative {
        /// Name of the quantity.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A quantity that may have any sign was not finite.
    #[error("{what} must be finite, got {value}")]
    NotFinite {
        /// Name of the quantity.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// Bore not smaller than the outer diameter.
    #[error("inner diameter {id} must be in [0, od) with od = {od}")]
    BadBore {
        /// Outer diameter.
        od: f64,
        /// Inner diameter.
        id: f64,
    },
    /// A direction was zero, not finite, or parallel to the axis it must be transverse to.
    #[error("{what} is not a usable direction")]
    BadDirection {
        /// Name of the direction.
        what: &'static str,
    },
    /// A point had a non-finite coordinate.
    #[error("{what} has a non-finite coordinate")]
    NonFinite {
        /// Name of the point.
        what: &'static str,
    },
}

/// Checks `value` is finite and > 0.
pub(crate) fn positive(what: &'static str, value: f64) -> Result<f64, ElementError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ElementError::NotPositive { what, value })
    }
}

/// Checks `value` is finite and >= 0.
pub(crate) fn non_negative(what: &'static str, value: f64) -> Result<f64, ElementError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ElementError::Negative { what, value })
    }
}
