//! The carrier frame of a planetary with a rotating carrier (`model.carrier`).
//!
//! As in Lin & Parker's planetary model ("Analytical characterization of the unique
//! properties of planetary gear free vibration", J. Vib. Acoust. 121, 1999) every member's
//! translations are described in the frame turning with the carrier at `Omega_c`: the mesh
//! geometry, the planet pins and the planets' bearings are then stationary. The frame adds
//! a gyroscopic (Coriolis) matrix `Omega_c (M P + P M)` and a centripetal stiffness
//! `Omega_c^2 P M P` (`P`: the frame's rotation generator on each node's `x, y`; `-Omega_c^2
//! m` on a lumped mass's translations), assembled in `assemble::carrier_frame`.
//! Lowering decides whether the frame applies and checks what it assumes: every node turns
//! about the carrier's axis (E1105 otherwise, when translations are kept); supports to
//! ground are isotropic and tilts are not kept (W1105 otherwise: the frame's terms are then
//! those of the translations only).

use super::Lowerer;
use crate::diagnostics::{codes, Diagnostic};

/// The frame turning with the carrier, as assembly needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct CarrierFrame {
    /// The carrier body.
    pub body: String,
    /// Carrier speed over the reference speed.
    pub ratio: f64,
}

impl Lowerer<'_> {
    /// The carrier frame when the model has a rotating carrier and keeps both in-plane
    /// translations; its diagnostics go to `errors` and `warnings`.
    pub(crate) fn carrier_frame(&mut self, kept: &[usize]) -> Option<CarrierFrame> {
        let carrier = self.model.carrier.as_ref()?;
        if !(kept.contains(&0) && kept.contains(&1)) {
            return None;
        }
        let span = self
            .model
            .model_item()
            .and_then(|m| m.get("carrier"))
            .map(|c| c.span)?;
        for n in &self.nodes {
            let dot: f64 = n.axis.iter().zip(carrier.axis).map(|(a, b)| a * b).sum();
            if dot < 1.0 - 1e-9 {
                self.errors.push(
                    Diagnostic::error(
                        codes::CARRIER_AXIS,
                        format!("node `{}` turns about another axis than the carrier `{}`", n.name, carrier.body),
                    )
                    .primary(n.span, "this node")
                    .secondary(span, "the carrier")
                    .help("the carrier frame describes every member's translations turning with the carrier: give every node the carrier node's `axis`, or keep only `rz` (`dofs = torsional`)"),
                );
            }
        }
        if kept.contains(&3) || kept.contains(&4) {
            self.warnings.push(
                Diagnostic::warning(codes::CARRIER_FRAME, "the carrier frame's Coriolis and centripetal terms act on the translations only: the tilts `rx`, `ry` are described as in a fixed frame")
                    .primary(span, "rotating carrier")
                    .help("keep the in-plane DOFs of Lin & Parker's model, `dofs = [x, y, rz]`, or read tilt results with this in mind"),
            );
        }
        for b in self
            .model
            .items_of("bearing")
            .filter(|b| b.word("to").is_none())
        {
            let get = |p: &str| b.si(p).unwrap_or(0.0);
            if get("kx") != get("ky") || get("cx") != get("cy") {
                self.warnings.push(
                    Diagnostic::warning(codes::CARRIER_FRAME, format!("bearing `{}` is anisotropic, but in the carrier frame it is described as turning with the carrier", b.name))
                        .primary(b.name_span, "kx != ky or cx != cy")
                        .secondary(span, "rotating carrier")
                        .help("in the frame turning with the carrier a support to ground must be isotropic (kx = ky, cx = cy) to be stationary"),
                );
            }
        }
        Some(CarrierFrame {
            body: carrier.body.clone(),
            ratio: carrier.ratio,
        })
    }
}
