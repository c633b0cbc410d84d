//! Bearing reactions of a static solution: the force and moment each bearing exerts on its
//! node, from the bearing element's own stiffness and the node's deflection,
//! `-K_e P q_e` (global frame; `P` lifts the kept DOFs of the node frames to the global
//! 6 DOFs of each node).

use nalgebra::DVector;
use serde::Serialize;

use crate::assemble::System;
use crate::elements::lift6;
use crate::lower::ElementKind;

/// What one bearing carries in the static solution.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BearingReaction {
    /// The bearing item.
    pub bearing: String,
    /// The node it supports (the first, for a bearing between two nodes).
    pub node: String,
    /// True for a bearing to the ground; false for one between two nodes (whose reaction
    /// on the second node is the opposite force).
    pub to_ground: bool,
    /// Force on the node (N), global frame.
    pub force_n: [f64; 3],
    /// Moment on the node about the node (N m), global frame.
    pub moment_n_m: [f64; 3],
}

/// The global 6-DOF displacement of every node of an element, from the reduced `q`.
fn element_displacement(sys: &System, nodes: &[usize], q: &[f64]) -> DVector<f64> {
    let g = &sys.graph;
    let kept = &g.dofs.kept;
    let nk = kept.len();
    let mut u = DVector::zeros(6 * nodes.len());
    for (a, &node) in nodes.iter().enumerate() {
        let t = lift6(&g.nodes[node].frame);
        for (j, &d) in kept.iter().enumerate() {
            let qj = q[node * nk + j];
            for r in 0..6 {
                u[6 * a + r] += t[(r, d)] * qj;
            }
        }
    }
    u
}

/// The reactions of every bearing element for the static deflection `q`, in element order.
pub fn bearing_reactions(sys: &System, q: &[f64]) -> Vec<BearingReaction> {
    let g = &sys.graph;
    g.elements
        .iter()
        .filter(|e| e.kind == ElementKind::Bearing)
        .filter_map(|e| {
            let k = e.k.as_ref()?;
            let u = element_displacement(sys, &e.nodes, q);
            let f = -(k * u);
            Some(BearingReaction {
                bearing: e.source.clone(),
                node: g.nodes[*e.nodes.first()?].name.clone(),
                to_ground: e.nodes.len() == 1,
                force_n: [f[0], f[1], f[2]],
                moment_n_m: [f[3], f[4], f[5]],
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::lift6;

    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    /// Force and moment about the global origin of the applied loads (the model's torques,
    /// from `sys.f` lifted to the global frame) and of the ground bearings' reactions.
    fn resultants(sys: &System, reactions: &[BearingReaction]) -> ([f64; 6], [f64; 6], f64) {
        let g = &sys.graph;
        let kept = &g.dofs.kept;
        let nk = kept.len();
        let mut applied = [0.0; 6];
        let mut scale = 0.0f64;
        for (i, node) in g.nodes.iter().enumerate() {
            let t = lift6(&node.frame);
            let mut w = [0.0; 6];
            for (j, &d) in kept.iter().enumerate() {
                for (r, wr) in w.iter_mut().enumerate() {
                    *wr += t[(r, d)] * sys.f[i * nk + j];
                }
            }
            let m = cross(node.position, [w[0], w[1], w[2]]);
            for r in 0..3 {
                applied[r] += w[r];
                applied[3 + r] += w[3 + r] + m[r];
            }
            scale = scale.max(w.iter().fold(0.0, |a, b| a.max(b.abs())));
        }
        let mut support = [0.0; 6];
        for b in reactions.iter().filter(|b| b.to_ground) {
            let at = g.nodes[g.node_index(&b.node).unwrap_or(0)].position;
            let m = cross(at, b.force_n);
            for r in 0..3 {
                support[r] += b.force_n[r];
                support[3 + r] += b.moment_n_m[r] + m[r];
            }
            let big = b.force_n.iter().chain(&b.moment_n_m);
            scale = scale.max(big.fold(0.0, |a, v| a.max(v.abs())));
        }
        (applied, support, scale)
    }

    /// Static equilibrium of the whole machine: the ground bearings' reactions balance the
    /// applied torques in force and in moment about the origin (every mesh, shaft and
    /// coupling force is internal and cancels). The applied side is summed from the
    /// model's loads alone, independently of the solve.
    #[test]
    fn ground_reactions_balance_the_applied_loads() {
        // The components the model can carry: all six with every DOF kept; in-plane force
        // and the moment about the common axis z for the planar [x, y, rz] model.
        let planar: &[usize] = &[0, 1, 5];
        for (name, text, components) in [
            (
                "split torque",
                include_str!("../../models/split_torque_face_gear.gear"),
                &[0, 1, 2, 3, 4, 5][..],
            ),
            (
                "star gearbox lateral",
                include_str!("../../models/star_gearbox_lateral.gear"),
                planar,
            ),
        ] {
            let c = match crate::pipeline::Compiled::from_source(
                "m.gear",
                text,
                &crate::Options::default(),
            ) {
                Ok(c) => c,
                Err(f) => panic!("{name}: {:?}", f.diagnostics),
            };
            let sys = &c.system;
            let r = match super::super::static_::static_solve(sys) {
                Ok(r) => r,
                Err(e) => panic!("{name}: {e}"),
            };
            assert!(!r.bearing_reactions.is_empty(), "{name}");
            let (applied, support, scale) = resultants(sys, &r.bearing_reactions);
            for &k in components {
                let residual = applied[k] + support[k];
                assert!(
                    residual.abs() <= 1e-6 * scale,
                    "{name}: component {k}: applied {} + support {} = {residual} (scale {scale})",
                    applied[k],
                    support[k]
                );
            }
        }
    }
}
