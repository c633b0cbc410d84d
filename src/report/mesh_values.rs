//! The derived values of every mesh that lowering finds (`gear check --explain`): the mean
//! stiffness and how it was obtained, the contact ratios, the damping coefficient from
//! `ratio(zeta)` with the effective mass it used, the phase with `auto` resolved, the
//! friction's pitch-point switch, and the hands of a helical or spiral pair.

use std::fmt::Write;

use serde::Serialize;

use crate::lower::ElementGraph;
use crate::model::{Model, Value};
use crate::render::number;

/// What `--explain` reports of one mesh; SI values under keys that name their unit.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MeshValues {
    pub name: String,
    pub k_mean_n_per_m: f64,
    /// How `k_mean` was obtained (the stiffness model's arithmetic in words).
    pub stiffness_how: String,
    /// Transverse contact ratio `eps_alpha`.
    pub eps_alpha: Option<f64>,
    /// Overlap ratio `eps_beta` (0 for spur teeth).
    pub eps_beta: Option<f64>,
    pub damping_n_s_per_m: f64,
    /// `ratio(zeta)`: the ratio and the effective mass `m_e` of `c = 2 zeta sqrt(k_mean m_e)`.
    pub damping_zeta: Option<f64>,
    pub effective_mass_kg: Option<f64>,
    /// Phase of the mesh cycle (rad), `auto` resolved; `None` when the time response
    /// cannot use the mesh.
    pub phase_rad: Option<f64>,
    pub phase_auto: bool,
    /// Coulomb coefficient and the mesh-cycle fraction where the contact passes the pitch
    /// point and the friction turns; `None` without friction.
    pub friction_coefficient: Option<f64>,
    pub friction_switch_fraction: Option<f64>,
    /// Hands of pinion and gear for a pair whose teeth lead (helix or spiral angle); `None`
    /// otherwise.
    pub hands: Option<[String; 2]>,
}

/// A gear's hand as the checker left it (given, or derived from a mating gear).
fn hand_of(model: &Model, gear: &str) -> String {
    match model.items.get(gear).and_then(|i| i.get("hand")) {
        Some(c) => match &c.value {
            Value::Word(w) if c.defaulted => format!("{w} (default)"),
            Value::Word(w) => w.clone(),
            _ => "unknown".into(),
        },
        None => "unknown".into(),
    }
}

/// The derived values of every mesh of `graph` (lowered from `model`), in mesh order.
pub fn mesh_values(model: &Model, graph: &ElementGraph) -> Vec<MeshValues> {
    graph
        .meshes
        .iter()
        .map(|m| {
            let dynamics = m.law.as_ref().ok();
            let friction = dynamics.and_then(|d| d.friction.as_ref());
            let leads = model.items.get(&m.name).is_some_and(|it| {
                m.kind
                    .lead_angle_property()
                    .and_then(|p| it.si(p))
                    .is_some_and(|b| b > 0.0)
            });
            MeshValues {
                name: m.name.clone(),
                k_mean_n_per_m: m.k_mean,
                stiffness_how: m.stiffness_how.clone(),
                eps_alpha: m.contact_ratio,
                eps_beta: m.overlap_ratio,
                damping_n_s_per_m: m.damping,
                damping_zeta: m.damping_ratio.map(|d| d.zeta),
                effective_mass_kg: m.damping_ratio.map(|d| d.effective_mass),
                phase_rad: dynamics.map(|d| d.law.phase),
                phase_auto: m.phase.is_none(),
                friction_coefficient: friction.map(|f| f.friction.coefficient),
                friction_switch_fraction: friction.map(|f| f.friction.pitch_fraction),
                hands: leads.then(|| [hand_of(model, &m.pinion), hand_of(model, &m.gear)]),
            }
        })
        .collect()
}

fn opt(v: Option<f64>) -> String {
    v.map(number).unwrap_or_else(|| "unknown".into())
}

/// The text section of [`mesh_values`]: one block per mesh, every value with its unit.
pub fn render(values: &[MeshValues]) -> String {
    let mut s = String::new();
    if values.is_empty() {
        return s;
    }
    let _ = writeln!(s, "\nmesh values (lowering):");
    for v in values {
        let _ = writeln!(s, "  {}", v.name);
        let _ = writeln!(
            s,
            "    k_mean = {} N/m   ({})",
            number(v.k_mean_n_per_m),
            v.stiffness_how
        );
        let _ = writeln!(
            s,
            "    contact ratios eps_alpha = {}, eps_beta = {}",
            opt(v.eps_alpha),
            opt(v.eps_beta)
        );
        match (v.damping_zeta, v.effective_mass_kg) {
            (Some(z), Some(me)) => {
                let _ = writeln!(
                    s,
                    "    damping c = {} N*s/m   (2 zeta sqrt(k_mean m_e), zeta = {}, m_e = {} kg = 1 / (t1^2/J1 + t2^2/J2))",
                    number(v.damping_n_s_per_m),
                    number(z),
                    number(me)
                );
            }
            _ => {
                let _ = writeln!(s, "    damping c = {} N*s/m", number(v.damping_n_s_per_m));
            }
        }
        let phase = match v.phase_rad {
            Some(p) => format!(
                "{} rad = {} of a mesh cycle",
                number(p),
                number(p / std::f64::consts::TAU)
            ),
            None => "not used (the time response cannot run this mesh)".into(),
        };
        let how = if v.phase_auto {
            "   (auto: from the tooth counts and the distribution angle)"
        } else {
            "   (given)"
        };
        let _ = writeln!(s, "    phase = {phase}{how}");
        if let (Some(mu), Some(at)) = (v.friction_coefficient, v.friction_switch_fraction) {
            let _ = writeln!(
                s,
                "    friction mu = {}, switches at the pitch point, {} of the mesh cycle",
                number(mu),
                number(at)
            );
        }
        if let Some([p, g]) = &v.hands {
            let _ = writeln!(s, "    hands: pinion {p}, gear {g}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAIR: &str = "
node a { }
node b { }
gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
mesh m { pinion = p  gear = w  stiffness = 3e8 N/m  damping = ratio(zeta = 0.1) }
model pair { dofs = torsional  reference = p  speed = 1000 rpm }
";

    /// The torsional spur pair against closed forms: `m_e = 1 / (r_b1^2/J_1 + r_b2^2/J_2)`
    /// with base radii `r cos 20 deg`, `c = 2 zeta sqrt(k m_e)`, and the standard involute
    /// contact ratio `eps_alpha = (sqrt(ra1^2 - rb1^2) + sqrt(ra2^2 - rb2^2) - a sin 20 deg)
    /// / (pi m cos 20 deg)` with tip radii `r + m`.
    #[test]
    fn a_spur_pair_against_its_closed_forms() {
        let c = match crate::pipeline::Compiled::from_source(
            "p.gear",
            PAIR,
            &crate::Options::default(),
        ) {
            Ok(c) => c,
            Err(f) => panic!("{:?}", f.diagnostics),
        };
        let v = mesh_values(&c.model, &c.system.graph);
        assert_eq!(v.len(), 1);
        let v = &v[0];
        let alpha = 20f64.to_radians();
        let (r1, r2, m) = (0.020, 0.040, 0.002);
        let (rb1, rb2) = (r1 * alpha.cos(), r2 * alpha.cos());
        let m_e = 1.0 / (rb1 * rb1 / 1e-4 + rb2 * rb2 / 1.6e-3);
        let me = v.effective_mass_kg.unwrap_or(f64::NAN);
        assert!((me - m_e).abs() < 1e-12 * m_e, "{me} {m_e}");
        let c_want = 2.0 * 0.1 * (3e8 * m_e).sqrt();
        assert!((v.damping_n_s_per_m - c_want).abs() < 1e-9 * c_want);
        assert_eq!(v.damping_zeta, Some(0.1));
        let (ra1, ra2) = (r1 + m, r2 + m);
        let eps = ((ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt()
            - (r1 + r2) * alpha.sin())
            / (std::f64::consts::PI * m * alpha.cos());
        let got = v.eps_alpha.unwrap_or(f64::NAN);
        assert!(
            (got - eps).abs() < 1e-9,
            "eps_alpha {got}, closed form {eps}"
        );
        assert_eq!(v.eps_beta, Some(0.0));
        assert!(v.phase_auto);
        assert_eq!(v.phase_rad, Some(0.0), "no distribution angle: phase 0");
        assert_eq!(v.friction_coefficient, None);
        assert_eq!(v.hands, None, "spur teeth have no hand");
        let text = render(std::slice::from_ref(v));
        assert!(text.contains("m_e = "), "{text}");
        assert!(text.contains("eps_alpha = "), "{text}");
    }
}
