//! Static deflection under the mean torques, mean normal force of every mesh, its flank and the
//! load share among parallel branches.
//!
//! # Method
//! `K q = f` with every mesh at its mean stiffness. A drivetrain held only by its loads has
//! free rigid-body motions (the rotation of the whole gear train, and any unsupported
//! translation): `K` is singular. These motions are the zero-frequency modes `Phi` of
//! `K x = w^2 M x` (M-orthonormal). If the load does work on one of them (`|Phi^T f|` above
//! `1e-6 |f|`), it is not balanced and a diagnostic names the moving nodes. Otherwise the solve
//! is `(K + a M Phi Phi^T M) q = f`, `a = trace(K) / trace(M)`: its solution satisfies `K q = f`
//! and `Phi^T M q = 0`, i.e. the deflection with the rigid-body motion removed (mass-orthogonal
//! to it). Mesh forces do not depend on that choice since `H . Phi = 0`.
//!
//! # Backlash
//! With half backlash `b`, a mesh is on its drive flank (`delta > b`, force `k (delta - b)`),
//! back flank (`delta < -b`, `k (delta + b)`) or open (no force). The contact states are found
//! by iterating the piecewise-linear solve until they repeat (at most 50 passes); a mesh that
//! ends open is reported with flank `open`. Without backlash a mesh is never open.
//!
//! # Load share
//! Meshes are parallel branches when they belong to the same stage (same tooth counts and kind,
//! same speed ratios of pinion and gear) and are linked through shared gears. The share of a
//! mesh is `|F| / sum |F|` over its group (1 for a mesh alone in its stage).

use faer::prelude::*;
use faer::{Mat, Side};
use serde::Serialize;

use super::{describe, kinetic_shares, moving_nodes, undamped_of, SolveError};
use crate::assemble::System;
use crate::diagnostics::{codes, Diagnostic};
use crate::render::number;

/// Which flank of a mesh carries the static load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Flank {
    /// The drive flank.
    Drive,
    /// The back flank.
    Back,
    /// Neither: the teeth are apart inside the backlash.
    Open,
}

/// The static force of one mesh.
#[derive(Debug, Clone, Serialize)]
pub struct MeshForce {
    /// Mesh name.
    pub name: String,
    /// Mean normal force along the line of action (N); negative on the back flank.
    pub normal_force_n: f64,
    /// Which flank carries it.
    pub flank: Flank,
    /// Share of the load of its group of parallel meshes (1 for a mesh alone).
    pub load_share: f64,
    /// Mesh deflection `H . q` (m).
    pub deflection_m: f64,
    /// Meshes sharing the load with this one (its parallel-branch group, sorted).
    pub group: Vec<String>,
}

/// The static deflection of one node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeDeflection {
    /// Node name.
    pub node: String,
    /// `[x, y, z]` (m) and `[rx, ry, rz]` (rad) in the node frame; DOFs not kept are 0.
    pub translation_m: [f64; 3],
    /// Rotations `[rx, ry, rz]` (rad) in the node frame.
    pub rotation_rad: [f64; 3],
}

/// The static equilibrium under the mean loads.
#[derive(Debug, Clone, Serialize)]
pub struct StaticResult {
    /// Force of each mesh.
    pub meshes: Vec<MeshForce>,
    /// Deflection of each node.
    pub nodes: Vec<NodeDeflection>,
    /// Number of free rigid-body motions removed from the deflection.
    pub rigid_body_modes: usize,
    /// How it was solved, in words.
    pub method: String,
    /// Passes of the contact-state iteration.
    pub iterations: usize,
    /// Force and moment of every bearing on its node (global frame).
    pub bearing_reactions: Vec<super::reactions::BearingReaction>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Drive,
    Back,
    Open,
}

/// `K` without the meshes (each state adds its own).
fn without_meshes(sys: &System) -> Mat<f64> {
    let n = sys.n();
    let mut k0 = sys.k.clone();
    for me in &sys.meshes {
        for i in 0..n {
            if !me.touches(i) {
                continue;
            }
            for j in 0..n {
                k0[(i, j)] -= me.stiffness_entry(i, j);
            }
        }
    }
    k0
}

/// The stiffness and right-hand side of the linear solve with the meshes in `states`:
/// `K0 + sum k h h^T` over the meshes in contact, `f` plus their backlash offsets.
fn with_states(sys: &System, k0: &Mat<f64>, states: &[State]) -> (Mat<f64>, Vec<f64>) {
    let n = sys.n();
    let mut k = k0.clone();
    let mut rhs = sys.f.clone();
    for (me, st) in sys.meshes.iter().zip(states) {
        let s = match st {
            State::Drive => 1.0,
            State::Back => -1.0,
            State::Open => continue,
        };
        // Tilt part (paper 003): the whole 2x2 law switches with the line contact.
        me.offset_load(s * me.half_backlash, &mut rhs);
        for i in 0..n {
            if !me.touches(i) {
                continue;
            }
            for j in 0..n {
                k[(i, j)] += me.stiffness_entry(i, j);
            }
        }
    }
    (k, rhs)
}

/// The contact states, the deflection and the solve's counts.
struct Contact {
    states: Vec<State>,
    q: Vec<f64>,
    rigid: usize,
    iterations: usize,
}

fn contact(sys: &System) -> Result<Contact, SolveError> {
    let n = sys.n();
    let k0 = without_meshes(sys);
    let f = &sys.f;
    // Start from the flanks the loads choose with every mesh in contact and no backlash
    // (a mesh pushed backwards starts on its back flank). Starting all meshes on the
    // drive flank would open every back-loaded mesh on the first pass and set free the
    // bodies they carry, which the rigid-body check would then wrongly report.
    let mut states: Vec<State> = {
        let mut k = k0.clone();
        for me in &sys.meshes {
            for i in 0..n {
                if !me.touches(i) {
                    continue;
                }
                for j in 0..n {
                    k[(i, j)] += me.stiffness_entry(i, j);
                }
            }
        }
        let (q0, _) = solve_with_rigid_modes(sys, &k, f)?;
        sys.meshes
            .iter()
            .map(|me| {
                let d: f64 = me.h.iter().zip(&q0).map(|(a, b)| a * b).sum();
                if d >= 0.0 {
                    State::Drive
                } else {
                    State::Back
                }
            })
            .collect()
    };
    let mut iterations = 0;
    let mut q;
    let mut rigid;
    loop {
        iterations += 1;
        let (k, rhs) = with_states(sys, &k0, &states);
        let (sol, nr) = solve_with_rigid_modes(sys, &k, &rhs)?;
        q = sol;
        rigid = nr;
        let new: Vec<State> = sys
            .meshes
            .iter()
            .map(|me| {
                let d: f64 = me.h.iter().zip(&q).map(|(a, b)| a * b).sum();
                if me.half_backlash == 0.0 {
                    if d >= 0.0 {
                        State::Drive
                    } else {
                        State::Back
                    }
                } else if d > me.half_backlash {
                    State::Drive
                } else if d < -me.half_backlash {
                    State::Back
                } else {
                    State::Open
                }
            })
            .collect();
        if new == states || iterations >= 50 {
            states = new;
            break;
        }
        states = new;
    }
    Ok(Contact {
        states,
        q,
        rigid,
        iterations,
    })
}

/// The mean normal force of every mesh of `sys` (in `sys.meshes` order) at deflection `q`
/// with the contact `states`.
fn mesh_forces(sys: &System, states: &[State], q: &[f64]) -> Vec<(f64, Flank)> {
    sys.meshes
        .iter()
        .zip(states)
        .map(|(me, st)| {
            let d = me.deflection(q);
            let w = me.tilt_coordinate(q);
            match st {
                State::Open => (0.0, Flank::Open),
                State::Drive => (me.line_force(d - me.half_backlash, w), Flank::Drive),
                State::Back => (me.line_force(d + me.half_backlash, w), Flank::Back),
            }
        })
        .collect()
}

/// Derivatives of the static mean mesh forces along one parameter, from one solve with the
/// base model's constrained stiffness (the contact states held): `K dq/dp = df/dp - dK/dp q`,
/// then `dF = dk (h.q - b) + k h.dq` through the forces of the shifted models at the
/// linearised deflections. The shifted models are those at `p e^(+-h)` (central
/// differences of the matrices and loads in log p, exact up to `h^2` for a param that
/// enters them linearly); the result is per unit of log p.
pub(crate) struct StaticSensitivity {
    states: Vec<State>,
    q: Vec<f64>,
    solver: Constrained,
}

impl StaticSensitivity {
    /// The base model's contact solution and its factorised constrained stiffness.
    pub(crate) fn new(sys: &System) -> Result<Self, SolveError> {
        let c = contact(sys)?;
        let k0 = without_meshes(sys);
        let (k, _) = with_states(sys, &k0, &c.states);
        let (solver, _) = Constrained::new(sys, &k, None)?;
        Ok(StaticSensitivity {
            states: c.states,
            q: c.q,
            solver,
        })
    }

    /// `d F_i / d log p` of every mesh (in `sys.meshes` order) from the models at
    /// `p e^h` (`plus`) and `p e^-h` (`minus`); `None` when their DOFs differ from the base.
    pub(crate) fn force_derivatives(
        &self,
        plus: &System,
        minus: &System,
        h: f64,
    ) -> Option<Vec<f64>> {
        let n = self.q.len();
        if plus.n() != n
            || minus.n() != n
            || plus.meshes.len() != self.states.len()
            || minus.meshes.len() != self.states.len()
        {
            return None;
        }
        let (kp, fp) = with_states(plus, &without_meshes(plus), &self.states);
        let (km, fm) = with_states(minus, &without_meshes(minus), &self.states);
        // y = df/dp - dK/dp q, both per unit of log p.
        let y: Vec<f64> = (0..n)
            .map(|i| {
                let dkq: f64 = (0..n).map(|j| (kp[(i, j)] - km[(i, j)]) * self.q[j]).sum();
                ((fp[i] - fm[i]) - dkq) / (2.0 * h)
            })
            .collect();
        let dq = self.solver.solve(&y)?;
        let at = |s: f64| -> Vec<f64> { (0..n).map(|i| self.q[i] + s * h * dq[i]).collect() };
        let fplus = mesh_forces(plus, &self.states, &at(1.0));
        let fminus = mesh_forces(minus, &self.states, &at(-1.0));
        Some(
            fplus
                .iter()
                .zip(&fminus)
                .map(|(a, b)| (a.0 - b.0) / (2.0 * h))
                .collect(),
        )
    }

    /// The base model's mean mesh forces (for load-share derivatives).
    pub(crate) fn forces(&self, sys: &System) -> Vec<f64> {
        mesh_forces(sys, &self.states, &self.q)
            .into_iter()
            .map(|f| f.0)
            .collect()
    }
}

/// Static solve at the mean loads.
pub fn static_solve(sys: &System) -> Result<StaticResult, SolveError> {
    let Contact {
        states,
        q,
        rigid,
        iterations,
    } = contact(sys)?;
    let mut forces: Vec<MeshForce> = sys
        .meshes
        .iter()
        .zip(mesh_forces(sys, &states, &q))
        .map(|(me, (force, flank))| MeshForce {
            name: me.name.clone(),
            normal_force_n: force,
            flank,
            load_share: 1.0,
            deflection_m: me.deflection(&q),
            group: Vec::new(),
        })
        .collect();
    load_shares(sys, &mut forces);
    let g = &sys.graph;
    let nk = g.dofs.kept.len();
    let nodes = g
        .nodes
        .iter()
        .enumerate()
        .map(|(i, node)| {
            let mut v = [0.0; 6];
            for (j, &d) in g.dofs.kept.iter().enumerate() {
                v[d] = q[i * nk + j];
            }
            NodeDeflection {
                node: node.name.clone(),
                translation_m: [v[0], v[1], v[2]],
                rotation_rad: [v[3], v[4], v[5]],
            }
        })
        .collect();
    Ok(StaticResult {
        meshes: forces,
        nodes,
        rigid_body_modes: rigid,
        method: "K q = f; free rigid-body motions removed by the mass-orthogonal constraint Phi^T M q = 0 (solve of K + a M Phi Phi^T M); contact states iterated for backlash".into(),
        iterations,
        bearing_reactions: super::reactions::bearing_reactions(sys, &q),
    })
}

/// Solve `K q = rhs` with the rigid-body modes of `(K, M)` constrained (module docs).
fn solve_with_rigid_modes(
    sys: &System,
    k: &Mat<f64>,
    rhs: &[f64],
) -> Result<(Vec<f64>, usize), SolveError> {
    let (c, nr) = Constrained::new(sys, k, Some(rhs))?;
    let x = c.solve(rhs).ok_or_else(|| singular(sys))?;
    Ok((x, nr))
}

fn singular(sys: &System) -> SolveError {
    SolveError::Numerical(super::SolverError::new(
        crate::diagnostics::codes::NOT_FINITE_MATRIX,
        format!(
            "the constrained stiffness matrix (non-symmetric: cross-coupled bearings) is singular; the largest stiffness is {}",
            super::stiffest_item(sys)
        ),
    ))
}

/// `K + a M Phi Phi^T M` factorised: Cholesky, or LU with partial pivoting for a stiffness
/// with cross-coupled bearings (not symmetric).
enum Constrained {
    Llt(faer::linalg::solvers::Llt<f64>),
    Lu(faer::linalg::solvers::PartialPivLu<f64>),
}

impl Constrained {
    /// The constrained stiffness of `k` factorised, and the number of rigid-body modes.
    /// With `check`, a load that does work on a rigid-body motion is an error.
    fn new(sys: &System, k: &Mat<f64>, check: Option<&[f64]>) -> Result<(Self, usize), SolveError> {
        let n = sys.n();
        let und = undamped_of(&sys.m, k)?;
        let nr = und.rigid_count();
        let mut kr = k.clone();
        if nr > 0 {
            let mut errs = Vec::new();
            let mut mphi = Mat::<f64>::zeros(n, nr);
            for r in 0..nr {
                let phi: Vec<f64> = (0..n).map(|i| und.shapes[(i, r)]).collect();
                if let Some(rhs) = check {
                    if let Some(d) = unbalanced(sys, &phi, rhs) {
                        errs.push(d);
                    }
                }
                for i in 0..n {
                    let s: f64 = (0..n).map(|j| sys.m[(i, j)] * phi[j]).sum();
                    mphi[(i, r)] = s;
                }
            }
            if !errs.is_empty() {
                return Err(SolveError::Model(errs));
            }
            let tk: f64 = (0..n).map(|i| k[(i, i)]).sum();
            let tm: f64 = (0..n).map(|i| sys.m[(i, i)]).sum();
            let a = tk / tm;
            kr += (&mphi * mphi.transpose()) * faer::Scale(a);
        }
        let c = if sys.is_cross_coupled() {
            Constrained::Lu(kr.partial_piv_lu())
        } else {
            Constrained::Llt(kr.llt(Side::Lower).map_err(|_| {
                SolveError::Numerical(super::SolverError::new(
                    crate::diagnostics::codes::NOT_FINITE_MATRIX,
                    format!(
                        "the constrained stiffness matrix is not positive definite; the largest stiffness is {}: a stiffness far outside any machine (see warning W1006), or not finite",
                        super::stiffest_item(sys)
                    ),
                ))
            })?)
        };
        Ok((c, nr))
    }

    /// The solution of the factorised system, `None` when it is not finite (singular).
    fn solve(&self, rhs: &[f64]) -> Option<Vec<f64>> {
        let b = Mat::from_fn(rhs.len(), 1, |i, _| rhs[i]);
        let x = match self {
            Constrained::Llt(l) => l.solve(&b),
            Constrained::Lu(l) => l.solve(&b),
        };
        let x: Vec<f64> = (0..x.nrows()).map(|i| x[(i, 0)]).collect();
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

/// The diagnostic of a load `rhs` that does work on the rigid-body motion `phi`, if it does.
fn unbalanced(sys: &System, phi: &[f64], rhs: &[f64]) -> Option<Diagnostic> {
    let fnorm = rhs.iter().map(|v| v * v).sum::<f64>().sqrt();
    let pnorm = phi.iter().map(|v| v * v).sum::<f64>().sqrt();
    let work: f64 = phi.iter().zip(rhs).map(|(a, b)| a * b).sum();
    if !(work.abs() > 1e-6 * fnorm * pnorm && fnorm > 0.0) {
        return None;
    }
    let v: Vec<c64> = phi.iter().map(|&x| c64::new(x, 0.0)).collect();
    let nodes = moving_nodes(sys, &v);
    let what = describe(&kinetic_shares(sys, &v));
    let mut d = Diagnostic::error(
        codes::RIGID_BODY_LOAD,
        format!("the mean loads are not balanced: they drive an unsupported rigid-body motion ({what}) of {}", nodes.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")),
    );
    for nm in nodes.iter().take(4) {
        if let Some(i) = sys.graph.node_index(nm) {
            d = d.secondary(sys.graph.nodes[i].span, "moves freely");
        }
    }
    for t in &sys.graph.torques {
        d = d.primary(t.span, "load");
    }
    for fl in sys.graph.forces.iter().filter(|fl| fl.harmonic.mean != 0.0) {
        d = d.primary(fl.span, "load");
    }
    Some(d.help(
        "balance the torques (input power = output power) or support the motion with a bearing",
    ))
}

fn load_shares(sys: &System, forces: &mut [MeshForce]) {
    let g = &sys.graph;
    let key = |i: usize| {
        let m = &g.meshes[i];
        let gr = g.nodes[m.nodes[1]].speed_ratio;
        (
            m.kind,
            m.teeth,
            format!("{:.9e}", m.pinion_speed_ratio.abs()),
            format!("{:.9e}", gr.abs()),
        )
    };
    let n = g.meshes.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut r = i;
        while p[r] != r {
            r = p[r];
        }
        p[i] = r;
        r
    }
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (&g.meshes[i], &g.meshes[j]);
            let share = a.pinion == b.pinion
                || a.gear == b.gear
                || a.pinion == b.gear
                || a.gear == b.pinion;
            if share && key(i) == key(j) {
                let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                parent[ri.max(rj)] = ri.min(rj);
            }
        }
    }
    let roots: Vec<usize> = (0..n).map(|i| find(&mut parent, i)).collect();
    for i in 0..n {
        let members: Vec<usize> = (0..n).filter(|&j| roots[j] == roots[i]).collect();
        let total: f64 = members
            .iter()
            .map(|&j| forces[j].normal_force_n.abs())
            .sum();
        forces[i].load_share = if total > 0.0 {
            forces[i].normal_force_n.abs() / total
        } else {
            0.0
        };
        let mut names: Vec<String> = members.iter().map(|&j| g.meshes[j].name.clone()).collect();
        names.sort();
        forces[i].group = names;
    }
}

impl StaticResult {
    /// Deterministic text: mesh table, then the largest deflection per node.
    pub fn render(&self) -> String {
        let mut s = format!(
            "static solution ({} rigid-body motion(s) removed)\n",
            self.rigid_body_modes
        );
        s.push_str(&format!(
            "{:<24} {:>14} {:<6} {:>10}\n",
            "mesh", "force N", "flank", "share"
        ));
        for m in &self.meshes {
            let fl = match m.flank {
                Flank::Drive => "drive",
                Flank::Back => "back",
                Flank::Open => "open",
            };
            s.push_str(&format!(
                "{:<24} {:>14} {:<6} {:>10}\n",
                m.name,
                number(m.normal_force_n),
                fl,
                number(m.load_share)
            ));
        }
        s.push_str(&format!(
            "node deflections (node frame)\n  {:<16} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11}\n",
            "node", "x um", "y um", "z um", "rx mrad", "ry mrad", "rz mrad"
        ));
        // Round-off (1e-20 m beside 1e-5 m) reads as 0: below 1e-9 of the largest
        // translation or rotation.
        let largest = |f: fn(&NodeDeflection) -> &[f64; 3]| {
            self.nodes
                .iter()
                .flat_map(|n| f(n).iter())
                .fold(0.0f64, |a, v| a.max(v.abs()))
        };
        let (tmax, rmax) = (largest(|n| &n.translation_m), largest(|n| &n.rotation_rad));
        let shown = |v: f64, max: f64, scale: f64| {
            if v.abs() <= 1e-9 * max {
                "0".to_string()
            } else {
                number(v * scale)
            }
        };
        for n in &self.nodes {
            let t = n.translation_m.iter().map(|v| shown(*v, tmax, 1e6));
            let r = n.rotation_rad.iter().map(|v| shown(*v, rmax, 1e3));
            let cols: Vec<String> = t.chain(r).map(|v| format!("{v:>11}")).collect();
            s.push_str(&format!("  {:<16} {}\n", n.node, cols.join(" ")));
        }
        if !self.bearing_reactions.is_empty() {
            s.push_str(&format!(
                "bearing reactions (on the node, global frame)\n  {:<20} {:<16} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11}\n",
                "bearing", "node", "Fx N", "Fy N", "Fz N", "Mx N*m", "My N*m", "Mz N*m"
            ));
            let fmax = self
                .bearing_reactions
                .iter()
                .flat_map(|b| b.force_n.iter().chain(&b.moment_n_m))
                .fold(0.0f64, |a, v| a.max(v.abs()));
            for b in &self.bearing_reactions {
                let cols: Vec<String> = b
                    .force_n
                    .iter()
                    .chain(&b.moment_n_m)
                    .map(|v| format!("{:>11}", shown(*v, fmax, 1.0)))
                    .collect();
                s.push_str(&format!(
                    "  {:<20} {:<16} {}\n",
                    b.bearing,
                    b.node,
                    cols.join(" ")
                ));
            }
        }
        s
    }
    /// The result as the JSON `gear static --json` prints.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
