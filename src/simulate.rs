//! Time response of a compiled model: the assembled system (`assemble::System`) and its
//! element graph turned into the nonlinear second-order system of `dynamics` — the mesh
//! laws the lowering built (`lower::law`: stiffness, transmission error, phase, damping,
//! backlash, friction) on the assembled coupling vectors; torques and unbalances as
//! loads — integrated from the static equilibrium, with per-mesh statistics of the
//! dynamic transmission error (DTE) over the last cycles. Nothing here reads the model.
//!
//! The mesh cycle that sets the time step is the mesh frequency of the first mesh
//! (every mesh has its own frequency in its law); a model without meshes counts
//! revolutions of the reference shaft instead (`cycle_frequency`).
//!
//! Start conventions: every run starts at `t = 0` from the static equilibrium (or rest,
//! `--from-rest`) with zero velocity. Newmark computes its initial acceleration from the
//! equations of motion there, `a0 = M^-1 (F(0) - C v0 - K q0 - f_nl(q0, v0))`; RK4 and
//! RK45 integrate the first-order form `[q, v]` and need none. RK45 (Dormand-Prince 5(4)):
//! relative tolerance `--tolerance` (default 1e-6, at least 1e-12, less than 1), absolute
//! tolerance 1e-6 of it, the largest step an eighth of the shortest excitation period, the
//! smallest `RK45_MIN_STEP_PER_PERIOD` (1e-12) of the cycle period and at most
//! `RK45_STEPS_PER_CYCLE` (100 000) steps per cycle integrated. Probes (`crate::probe`) are recorded
//! into buffers allocated for the kept window before the run. The DTE of a mesh is its deflection
//! along the line of action, `delta = H . q - e(t)`, the argument of the force law.
//!
//! Bearing and spline clearances: the graph's `clearances` (`lower::clearance` says what
//! is modelled); mesh friction: `lower::law`. Start state with clearances: the static solve is linear per
//! contact state, so each clearance enters it as one more piecewise-linear contact
//! (like a mesh with backlash: no force inside the dead zone, `k (d -+ b)` outside), and
//! the run starts from that equilibrium — the clearances taken up by the mean loads.
//! Its limits: a clearance that ends inside its dead zone carries no static force even
//! with `clearance_ratio > 0` (the dynamic law then has `alpha k d`), friction is not in
//! the static balance (its mean over a cycle is small but not zero), and a body held
//! only by open clearances is a free motion that the static solve leaves at the centre
//! of its gap. The transient after the start settles these differences.
//!
//! Dimensionless runs (`dimensionless_scales`, `SimulateResult::make_dimensionless`):
//! single-mesh models, `tau = omega_n t` with `omega_n = sqrt(k_m / m_e)`,
//! `m_e = 1 / (H^T M^-1 H)` over every DOF the mesh vector touches (translations too:
//! for paper 001's model this is not its eq. 15's rotational `m_e`), and
//! `lambda = delta / b`.

pub use crate::analysis::{Integrator, SimulateOptions};
use crate::assemble::{System, SystemMesh};
use crate::diagnostics::{codes, Diagnostic};
use crate::dynamics::{
    Clearance, Coupling, DormandPrince, Mesh, MeshScales, Newmark, NewmarkParams, Rk4, Rk45Options,
    Rk4Options, Sampling, SecondOrderSystem, State,
};
use crate::lower::{ClearanceElement, ElementGraph, MeshDynamics, MeshElement};
use crate::solve::static_::StaticResult;
pub use crate::solve::SolverError;
use crate::syntax::ast::Span;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::f64::consts::PI;

/// What the dynamic system knows of each mesh, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct MeshInfo {
    /// Mesh name.
    pub name: String,
    /// Mesh frequency (rad/s) at the simulated speed.
    pub mesh_frequency: f64,
    /// Half the backlash (m; 0 without backlash).
    pub half_backlash_m: f64,
    /// Static (mean-load) normal force, when the static solve gave one.
    pub static_force_n: Option<f64>,
    /// Span of the mesh item's name (for diagnostics).
    #[serde(skip)]
    pub span: Span,
}

/// A bearing or spline clearance of the dynamic system (`lower::clearance`), for the
/// report. Its coordinate is `w . q` along the bearing axis, or the relative twist of a
/// spline (times its radius when the clearance is a length).
#[derive(Debug, Clone, Serialize)]
pub struct ClearanceInfo {
    /// `bearing.x`, `bearing.y`, `bearing.z`, or the spline's name.
    pub name: String,
    /// The model item.
    pub item: String,
    /// Unit of the deflection: `m` or `rad`.
    pub unit: &'static str,
    /// Half clearance (the dead zone is `|w . q| <= half`).
    pub half_clearance: f64,
    /// Stiffness outside the dead zone (N/m or N m/rad).
    pub stiffness: f64,
}

/// The nonlinear system at one speed.
pub struct DynamicModel {
    /// The second-order system the integrators run.
    pub system: SecondOrderSystem,
    /// Each mesh's report data, in the system's mesh order.
    pub meshes: Vec<MeshInfo>,
    /// Clearances, after the meshes in `system.element_eval` order.
    pub clearances: Vec<ClearanceInfo>,
    /// Reference speed (rad/s).
    pub speed: f64,
    /// Static equilibrium under the mean loads (the start of a run), when it exists.
    pub static_state: Option<Vec<f64>>,
    /// The reduction `system` is in (`crate::reduction`): its states are reduced
    /// coordinates `p`, the full DOFs `T p`. `None`: the full system.
    pub(crate) reduced: Option<crate::reduction::Basis>,
}

fn faer_to_na(m: &faer::Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Build the nonlinear system of `sys` at `speed` (rad/s, reference body): the linear part
/// without the meshes and clearances, the static start, the mesh laws of the element graph,
/// the loads and the clearances.
pub fn dynamic_model(sys: &System, speed: f64) -> Result<DynamicModel, Vec<Diagnostic>> {
    let sys = sys.at_speed(speed);
    let (m, c, k) = linear_part(&sys);
    check_finite(&sys, &m, &c, &k)?;
    let mut out = SecondOrderSystem::new(m, c, k).map_err(|e| {
        vec![Diagnostic::error(
            codes::ELEMENT,
            format!("the dynamic system cannot be built: {e}"),
        )]
    })?;
    let g = &sys.graph;
    let stat = static_start(&sys);
    let static_state = stat.as_ref().map(|r| start_state(g, r));
    let mut errors = Vec::new();
    let meshes = add_meshes(&mut out, &sys, speed, stat.as_ref(), &mut errors);
    add_loads(&mut out, g, &sys.f, speed);
    let clearances = add_clearances(&mut out, &g.clearances, &mut errors);
    if !errors.is_empty() {
        return Err(errors);
    }
    let dm = DynamicModel {
        system: out,
        meshes,
        clearances,
        speed,
        static_state,
        reduced: None,
    };
    reduced(dm, &sys)
}

/// `dm` in the coordinates of the reduction its graph asks for (`crate::reduction`): the
/// basis from `M` and the assembled `K`, every DOF a coupling of `dm.system` touches kept
/// as a boundary DOF.
fn reduced(dm: DynamicModel, sys: &System) -> Result<DynamicModel, Vec<Diagnostic>> {
    let reduction = sys.graph.reduction;
    let boundary = crate::reduction::touched_dofs(&dm.system);
    let m = &dm.system.mass;
    let refused = |e| vec![crate::reduction::diagnostic(reduction, &e, &sys.graph)];
    let Some(basis) =
        crate::reduction::basis(reduction, m, &faer_to_na(&sys.k), &boundary).map_err(refused)?
    else {
        return Ok(dm);
    };
    let system = crate::reduction::reduce_system(&dm.system, &basis).map_err(refused)?;
    let static_state = match &dm.static_state {
        Some(x) => Some(
            basis
                .coordinates_of(m, x)
                .ok_or_else(|| refused(crate::reduction::ReductionError::Mass { dof: None }))?,
        ),
        None => None,
    };
    Ok(DynamicModel {
        system,
        static_state,
        reduced: Some(basis),
        ..dm
    })
}

/// The estimate of the error the reduction of `dm` makes ([`crate::reduction::estimate`]),
/// `None` without a reduction; `sys` is the system `dm` was built from.
pub(crate) fn reduction_estimate(
    sys: &System,
    dm: &DynamicModel,
) -> Result<Option<crate::reduction::ReductionEstimate>, Vec<Diagnostic>> {
    let Some(basis) = &dm.reduced else {
        return Ok(None);
    };
    let reduction = sys.graph.reduction;
    crate::reduction::estimate(reduction, basis, &faer_to_na(&sys.m), &faer_to_na(&sys.k))
        .map(Some)
        .map_err(|e| vec![crate::reduction::diagnostic(reduction, &e, &sys.graph)])
}

/// `M`, `C + G(speed)` and `K` without the meshes' mean stiffness and damping and the
/// clearances' linear stiffness: in the time response the mesh laws and clearances supply
/// them (the clearances' damping stays, `lower::clearance`).
fn linear_part(sys: &System) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = sys.n();
    let mut k = faer_to_na(&sys.k);
    let mut c = faer_to_na(&sys.c) + faer_to_na(&sys.g());
    let mut removed_k = DMatrix::<f64>::zeros(n, n);
    let mut removed_c = DMatrix::<f64>::zeros(n, n);
    for me in &sys.meshes {
        for i in 0..n {
            if !me.touches(i) {
                continue;
            }
            for j in 0..n {
                let (dk, dc) = (me.stiffness_entry(i, j), me.c * me.h[i] * me.h[j]);
                k[(i, j)] -= dk;
                c[(i, j)] -= dc;
                removed_k[(i, j)] += dk.abs();
                removed_c[(i, j)] += dc.abs();
            }
        }
    }
    for cl in &sys.graph.clearances {
        for i in 0..n {
            if cl.row[i] == 0.0 {
                continue;
            }
            for j in 0..n {
                let dk = cl.stiffness * cl.row[i] * cl.row[j];
                k[(i, j)] -= dk;
                removed_k[(i, j)] += dk.abs();
            }
        }
    }
    clear_residue(&mut k, &mut c, &removed_k, &removed_c);
    (faer_to_na(&sys.m), c, k)
}

/// An entry that only the meshes (or clearances) filled is set to exactly zero, not left as
/// round-off: the assembler built it through the node frames, in another order, so up to
/// ~1e-13 of it remains. The pattern of the linear part is then that of the shafts and
/// bearings (the band ordering of Newmark depends on it). Anything below 1e-10 of the part
/// removed there, or off the diagonal below 1e-12 of the geometric mean of the two diagonal
/// entries (or of the part removed there), is that residue, not a coupling.
fn clear_residue(
    k: &mut DMatrix<f64>,
    c: &mut DMatrix<f64>,
    removed_k: &DMatrix<f64>,
    removed_c: &DMatrix<f64>,
) {
    let n = k.nrows();
    let (dk, dc): (Vec<f64>, Vec<f64>) = (0..n).map(|i| (k[(i, i)].abs(), c[(i, i)].abs())).unzip();
    let cmax = c.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for j in 0..n {
        for i in 0..n {
            if k[(i, j)].abs() <= 1e-10 * removed_k[(i, j)] {
                k[(i, j)] = 0.0;
            }
            if c[(i, j)].abs() <= 1e-10 * removed_c[(i, j)] {
                c[(i, j)] = 0.0;
            }
            if i == j {
                continue;
            }
            let kscale = (dk[i] * dk[j]).sqrt().max(removed_k[(i, j)]);
            if k[(i, j)].abs() <= 1e-12 * kscale {
                k[(i, j)] = 0.0;
            }
            let cscale = (dc[i] * dc[j]).sqrt().max(removed_c[(i, j)]).max(cmax);
            if c[(i, j)].abs() <= 1e-12 * cscale {
                c[(i, j)] = 0.0;
            }
        }
    }
}

/// A property that overflows (a density of 1e303 kg/m^3) leaves an entry that is not
/// finite: name the node whose items carry it, rather than the matrix alone.
fn check_finite(
    sys: &System,
    m: &DMatrix<f64>,
    c: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> Result<(), Vec<Diagnostic>> {
    let n = sys.n();
    for (what, mat) in [
        ("mass matrix", m),
        ("velocity matrix (damping and gyroscopic terms)", c),
        ("stiffness matrix", k),
    ] {
        if let Some(i) = (0..n).find(|&i| (0..n).any(|j| !mat[(i, j)].is_finite())) {
            let node = &node_of_dof(sys, i);
            let mut d = Diagnostic::error(
                codes::NOT_FINITE_MATRIX,
                format!(
                    "the {what} has an entry that is not finite at DOF `{}`: a property of the items at node `{}` overflows",
                    sys.dof_label(i),
                    node.0
                ),
            )
            .help("look for a density, stiffness, mass or inertia far outside any machine (warning W1006 points at it)");
            if let Some(span) = node.1 {
                d = d.primary(span, "the items at this node");
            }
            return Err(vec![d]);
        }
    }
    Ok(())
}

/// Static equilibrium under the mean loads (mean forces per mesh, and the start state).
/// With clearances the static solve sees each as one more piecewise-linear contact (dead
/// zone, no force inside it), so the start state has the clearances taken up by the mean
/// loads.
fn static_start(sys: &System) -> Option<StaticResult> {
    let clearances = &sys.graph.clearances;
    if clearances.is_empty() {
        return crate::solve::static_::static_solve(sys).ok();
    }
    let mut with_clearances = sys.clone();
    with_clearances
        .meshes
        .extend(clearances.iter().map(|cl| SystemMesh {
            name: cl.name.clone(),
            h: cl.row.clone(),
            k: cl.stiffness,
            c: 0.0,
            half_backlash: cl.half_clearance,
            tilt: None,
        }));
    crate::solve::static_::static_solve(&with_clearances).ok()
}

/// The static deflection as a state vector on the system DOFs.
fn start_state(g: &ElementGraph, r: &StaticResult) -> Vec<f64> {
    let mut q = vec![0.0; g.dofs.len()];
    for (i, (node, dof)) in g.dofs.labels.iter().enumerate() {
        let d = &r.nodes[*node];
        q[i] = if *dof < 3 {
            d.translation_m[*dof]
        } else {
            d.rotation_rad[*dof - 3]
        };
    }
    q
}

/// Every mesh of the element graph with its law (built by `lower::law`) on the assembled
/// coupling vectors, at `speed`; a mesh whose law the time response cannot use is an error.
fn add_meshes(
    out: &mut SecondOrderSystem,
    sys: &System,
    speed: f64,
    stat: Option<&StaticResult>,
    errors: &mut Vec<Diagnostic>,
) -> Vec<MeshInfo> {
    let g = &sys.graph;
    let mut infos = Vec::new();
    for (me, sm) in g.meshes.iter().zip(&sys.meshes) {
        let dynamics = match &me.law {
            Ok(d) => d,
            Err(d) => {
                errors.push(d.clone());
                continue;
            }
        };
        let wm = me.mesh_frequency(speed);
        if let Err(e) = out.add_mesh(mesh_at_speed(me, sm, dynamics, wm, speed)) {
            errors.push(
                Diagnostic::error(codes::ELEMENT, format!("mesh `{}`: {e}", me.name))
                    .primary(me.span, "in this mesh"),
            );
            continue;
        }
        let static_force_n = stat
            .and_then(|r| r.meshes.iter().find(|f| f.name == me.name))
            .map(|f| f.normal_force_n);
        infos.push(MeshInfo {
            name: me.name.clone(),
            mesh_frequency: wm,
            half_backlash_m: me.half_backlash,
            static_force_n,
            span: me.span,
        });
    }
    infos
}

/// The dynamic mesh of `me`: its law at mesh frequency `wm`, on the assembled `H` (and tilt
/// coupling `G`), with its friction oriented for `speed`.
fn mesh_at_speed(
    me: &MeshElement,
    sm: &SystemMesh,
    dynamics: &MeshDynamics,
    wm: f64,
    speed: f64,
) -> Mesh {
    let mut law = dynamics.law.clone();
    law.mesh_frequency = wm;
    let tilt_coupling = sm
        .tilt
        .as_ref()
        .filter(|_| law.tilt.is_some())
        .map(|st| Coupling::dense(&st.g));
    if tilt_coupling.is_none() {
        law.tilt = None;
    }
    let mut mesh = Mesh::new(me.name.clone(), Coupling::dense(&sm.h), law);
    if let Some(g) = tilt_coupling {
        mesh = mesh.with_tilt(g);
    }
    if let Some(f) = &dynamics.friction {
        mesh = mesh.with_friction(f.at_speed(speed));
    }
    mesh
}

/// Loads: the assembled mean load `f` (torques' and forces' means), harmonic torques and
/// forces, unbalances.
fn add_loads(out: &mut SecondOrderSystem, g: &ElementGraph, f: &[f64], speed: f64) {
    let mean: Vec<(usize, f64)> = f
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, v)| (i, *v))
        .collect();
    if !mean.is_empty() {
        out.load.add_constant(Coupling::sparse(&mean), 1.0);
    }
    for t in g.torques.iter().filter(|t| t.harmonic.amplitude != 0.0) {
        let Some(dof) = g.dofs.index(t.node, 5) else {
            continue;
        };
        let h = &t.harmonic;
        let w = h.frequency(g.nodes[t.node].speed_ratio * speed);
        out.load
            .add_harmonic(Coupling::unit(dof, 1.0), h.amplitude, w, h.phase);
    }
    for fl in g.forces.iter().filter(|fl| fl.harmonic.amplitude != 0.0) {
        let Ok(parts) = fl.components(&g.dofs) else {
            continue;
        };
        if parts.is_empty() {
            continue;
        }
        let h = &fl.harmonic;
        let w = h.frequency(g.nodes[fl.node].speed_ratio * speed);
        out.load
            .add_harmonic(Coupling::sparse(&parts), h.amplitude, w, h.phase);
    }
    for u in &g.unbalances {
        if let (Some(x), Some(y)) = (g.dofs.index(u.node, 0), g.dofs.index(u.node, 1)) {
            // `f (cos, sin)(w t + phase)` with the whirl `w` signed (backwards for a
            // shaft turning backwards about its axis, relative in a carrier frame).
            let (f, w) = g.unbalance_whirl(u, speed);
            out.load.add_harmonic(Coupling::unit(x, 1.0), f, w, u.phase);
            out.load.add_harmonic(
                Coupling::unit(y, 1.0),
                f,
                w,
                u.phase - std::f64::consts::FRAC_PI_2,
            );
        }
    }
}

/// The clearances of the element graph as dynamic clearances (no damping of their own: the
/// element's damping stays in `C`).
fn add_clearances(
    out: &mut SecondOrderSystem,
    clearances: &[ClearanceElement],
    errors: &mut Vec<Diagnostic>,
) -> Vec<ClearanceInfo> {
    let mut infos = Vec::new();
    for cl in clearances {
        let dynamic = Clearance::new(
            cl.name.clone(),
            Coupling::dense(&cl.row),
            cl.stiffness,
            0.0,
            cl.half_clearance,
            cl.inside_ratio,
        );
        if let Err(e) = out.add_clearance(dynamic) {
            errors.push(
                Diagnostic::error(codes::ELEMENT, format!("clearance `{}`: {e}", cl.name))
                    .primary(cl.span, "in this item"),
            );
            continue;
        }
        infos.push(ClearanceInfo {
            name: cl.name.clone(),
            item: cl.item.clone(),
            unit: cl.unit,
            half_clearance: cl.half_clearance,
            stiffness: cl.stiffness,
        });
    }
    infos
}

/// Share of the kept time a mesh spends in each contact state (they add up to 1).
#[derive(Debug, Clone, Serialize)]
pub struct ContactShare {
    /// Drive flank in contact.
    pub drive: f64,
    /// Teeth apart (inside the backlash).
    pub open: f64,
    /// Back flank in contact.
    pub back: f64,
}

/// Statistics of one mesh over the kept cycles.
#[derive(Debug, Clone, Serialize)]
pub struct MeshSummary {
    /// Mesh name.
    pub name: String,
    /// Mesh (tooth-passing) frequency (Hz).
    pub mesh_frequency_hz: f64,
    /// RMS of the DTE about its mean over the kept cycles.
    pub rms_dte_m: f64,
    /// Peak-to-peak DTE (m).
    pub p2p_dte_m: f64,
    /// Mean DTE (m).
    pub mean_dte_m: f64,
    /// Mean normal mesh force (N).
    pub mean_force_n: f64,
    /// Largest normal mesh force (N).
    pub max_force_n: f64,
    /// max |dynamic force| / |static force|.
    pub dynamic_factor: Option<f64>,
    /// Time shares of the contact states.
    pub contact: ContactShare,
    /// Dimensionless runs only: RMS, peak-to-peak and mean DTE over the half backlash.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rms_dte: Option<f64>,
    /// Peak-to-peak DTE over the half backlash (dimensionless runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p2p_dte: Option<f64>,
    /// Mean DTE over the half backlash (dimensionless runs only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_dte: Option<f64>,
}

/// Time in each state of a clearance: beyond `+half` (`positive`), inside the dead zone
/// (`open`), beyond `-half` (`negative`).
#[derive(Debug, Clone, Serialize)]
pub struct ClearanceContact {
    /// Share of the kept time beyond `+half`.
    pub positive: f64,
    /// Share inside the dead zone.
    pub open: f64,
    /// Share beyond `-half`.
    pub negative: f64,
}

/// Statistics of one clearance over the kept cycles (deflections in `unit`).
#[derive(Debug, Clone, Serialize)]
pub struct ClearanceSummary {
    /// Name of the clearance (its element and direction).
    pub name: String,
    /// The bearing or spline item it belongs to.
    pub item: String,
    /// Unit of the deflections (`m` or `rad`).
    pub unit: &'static str,
    /// Half the clearance.
    pub half_clearance: f64,
    /// Mean deflection.
    pub mean_deflection: f64,
    /// RMS deflection about the mean.
    pub rms_deflection: f64,
    /// Peak-to-peak deflection.
    pub p2p_deflection: f64,
    /// Time shares of its contact states.
    pub contact: ClearanceContact,
}

/// The scales of a dimensionless run (paper 001 / 004): `tau = omega_n t`,
/// `lambda = delta / b`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DimensionlessScales {
    /// `omega_n = sqrt(k_m / m_e)` (rad/s).
    pub omega_n: f64,
    /// Half backlash `b` (m).
    pub half_backlash_m: f64,
    /// `m_e = 1 / (H^T M^-1 H)` (kg).
    pub equivalent_mass_kg: f64,
    /// Cycle mean of the drive-side mesh stiffness (N/m).
    pub mean_stiffness_n_per_m: f64,
    /// Mesh frequency over `omega_n`.
    pub frequency_ratio: f64,
    /// The time step in `tau`.
    pub step: f64,
}

/// A run: summary per mesh and the kept records (time, DTE, force per mesh).
#[derive(Debug, Clone, Serialize)]
pub struct SimulateResult {
    /// What the reduction keeps and the error it makes (`None`: the full model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) reduction: Option<crate::reduction::ReductionEstimate>,
    /// The model's title, for the figures (`run::simulate_analysis` sets it).
    #[serde(skip)]
    pub title: Option<String>,
    /// Reference speed (rpm).
    pub speed_rpm: f64,
    /// Integrator used.
    pub integrator: Integrator,
    /// Mesh cycles integrated.
    pub cycles: usize,
    /// Time steps per mesh cycle.
    pub points_per_cycle: usize,
    /// Last cycles kept for the statistics and records.
    pub keep_cycles: usize,
    /// Grid time step (s).
    pub step_s: f64,
    /// Grid steps that Newmark subdivided after a Newton failure at the full step
    /// (see `dynamics::newmark`), and the smallest step used.
    pub subdivided_steps: u64,
    /// Smallest step used (s).
    pub smallest_step_s: f64,
    /// Steps on the grid.
    pub steps: u64,
    /// Statistics of each mesh.
    pub meshes: Vec<MeshSummary>,
    /// Bearing and spline clearances: contact fractions and deflection statistics over
    /// the kept cycles (absent when the model has none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub clearances: Vec<ClearanceSummary>,
    /// The scales of a dimensionless run ([`SimulateResult::make_dimensionless`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dimensionless: Option<DimensionlessScales>,
    /// Sample times of the kept cycles (s).
    #[serde(skip)]
    pub time: Vec<f64>,
    /// DTE of each mesh at the sample times (m).
    #[serde(skip)]
    pub dte: Vec<Vec<f64>>,
    /// DTE rate of each mesh (m/s).
    #[serde(skip)]
    pub dte_rate: Vec<Vec<f64>>,
    /// Normal force of each mesh (N).
    #[serde(skip)]
    pub force: Vec<Vec<f64>>,
    /// The state at the end of the run (continuation starts from it).
    #[serde(skip)]
    pub end_state: Option<(Vec<f64>, Vec<f64>)>,
    /// Probed quantities (`--probe`): statistics over the kept cycles.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeSummary>,
    /// The kept samples of every probed quantity, in `probes` order.
    #[serde(skip)]
    pub probe_records: Vec<Vec<f64>>,
    /// The periodic orbit the run settled on and its Floquet multipliers (`--floquet`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floquet: Option<crate::continuation::settled::SettledOrbit>,
}

/// Statistics of one probed quantity over the kept cycles: mean, RMS about the mean,
/// peak-to-peak and largest magnitude, in `unit`. Its JSON keys carry the unit
/// (`rms_m`, `max_abs_n`, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSummary {
    /// The probe as named (`n2`, `n2.x`, `brg0`, a mesh).
    pub name: String,
    /// The DOF or component: `x` ... `rz`, `fx` ... `mz`, `dte`, `force`.
    pub dof: String,
    /// `m`, `rad`, `N`, `N*m`.
    pub unit: &'static str,
    /// The unit as a key suffix: `m`, `rad`, `n`, `n_m`.
    pub key_unit: &'static str,
    /// Mean over the kept cycles.
    pub mean: f64,
    /// RMS about the mean.
    pub rms: f64,
    /// Peak to peak.
    pub p2p: f64,
    /// Largest absolute value.
    pub max_abs: f64,
    /// The node of a displacement (its orbit is drawn), and whether it is a bearing's
    /// reaction (drawn against time).
    pub node: Option<String>,
    /// Whether it is a bearing's reaction.
    pub bearing: bool,
}

impl Serialize for ProbeSummary {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let u = self.key_unit;
        let mut m = s.serialize_map(Some(7))?;
        m.serialize_entry("name", &self.name)?;
        m.serialize_entry("dof", &self.dof)?;
        m.serialize_entry("unit", self.unit)?;
        m.serialize_entry(&format!("mean_{u}"), &self.mean)?;
        m.serialize_entry(&format!("rms_{u}"), &self.rms)?;
        m.serialize_entry(&format!("p2p_{u}"), &self.p2p)?;
        m.serialize_entry(&format!("max_abs_{u}"), &self.max_abs)?;
        m.end()
    }
}

/// Mean, RMS about the mean, peak-to-peak and largest magnitude of `x`.
pub(crate) fn signal_stats(x: &[f64]) -> [f64; 4] {
    let cnt = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / cnt;
    let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / cnt).sqrt();
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let max_abs = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    [mean, rms, if hi >= lo { hi - lo } else { 0.0 }, max_abs]
}

struct Recorder<'a> {
    sys: &'a SecondOrderSystem,
    meshes: usize,
    time: Vec<f64>,
    dte: Vec<Vec<f64>>,
    rate: Vec<Vec<f64>>,
    force: Vec<Vec<f64>>,
    states: Vec<[usize; 3]>,
    /// Per clearance (after the meshes): contact-state counts and running sums of the
    /// deflection (count, sum, sum of squares, min, max) — no records are kept.
    clear_states: Vec<[usize; 3]>,
    clear_sums: Vec<[f64; 4]>,
    /// The probed quantities and their samples (preallocated for the kept window; the
    /// mesh quantities are copied from the mesh records after the run).
    probes: &'a [crate::probe::Quantity],
    probe_values: Vec<Vec<f64>>,
}

fn state_index(s: crate::dynamics::ContactState) -> usize {
    match s {
        crate::dynamics::ContactState::Drive => 0,
        crate::dynamics::ContactState::Open => 1,
        crate::dynamics::ContactState::Back => 2,
    }
}

impl Recorder<'_> {
    /// One sample, with `eval(i)` element `i` (meshes, then clearances) at it.
    #[inline]
    fn record(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        eval: impl Fn(usize) -> Option<crate::dynamics::MeshEval>,
    ) {
        self.time.push(t);
        for i in 0..self.meshes {
            if let Some(e) = eval(i) {
                self.dte[i].push(e.deflection);
                self.rate[i].push(e.deflection_rate);
                self.force[i].push(e.force);
                self.states[i][state_index(e.state)] += 1;
            }
        }
        for (p, out) in self.probes.iter().zip(self.probe_values.iter_mut()) {
            if let crate::probe::Reading::Linear { .. } = p.reading {
                out.push(p.reading.linear(q, v));
            }
        }
        for (j, (st, sums)) in self
            .clear_states
            .iter_mut()
            .zip(self.clear_sums.iter_mut())
            .enumerate()
        {
            if let Some(e) = eval(self.meshes + j) {
                st[state_index(e.state)] += 1;
                let x = e.deflection;
                sums[0] += x;
                sums[1] += x * x;
                sums[2] = sums[2].min(x);
                sums[3] = sums[3].max(x);
            }
        }
    }
}

impl crate::dynamics::Observer for Recorder<'_> {
    fn observe(&mut self, t: f64, q: &[f64], v: &[f64]) {
        let sys = self.sys;
        self.record(t, q, v, |i| sys.element_eval(i, t, q, v));
    }

    fn observe_excited(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        excitations: &[crate::dynamics::Excitation],
    ) {
        let sys = self.sys;
        self.record(t, q, v, |i| {
            excitations
                .get(i)
                .and_then(|x| sys.element_eval_with(i, x, q, v))
        });
    }
}

/// The node of DOF `i` of `sys`: its name and span.
fn node_of_dof(sys: &System, i: usize) -> (String, Option<crate::syntax::ast::Span>) {
    let g = &sys.graph;
    g.dofs
        .labels
        .get(i)
        .and_then(|(node, _)| g.nodes.get(*node))
        .map_or((sys.dof_label(i), None), |n| (n.name.clone(), Some(n.span)))
}

/// The words a divergence starts with, after the integrator and the speed (the sweep
/// matches on the code, people on the words).
const DIVERGED: &str = "the response diverged";

/// The rk45 tolerances `simulate` accepts, `[lo, hi)` (the schema's range of the blocks'
/// `tolerance`): below 1e-12 the error estimate is round-off (the steps shrink without
/// end); 1 or more controls nothing.
pub(crate) const TOLERANCE_RANGE: (f64, f64) = (1e-12, 1.0);

/// The RK45 step budget per mesh cycle integrated: a run needing more is not converging
/// (a well-posed run takes tens to hundreds of steps per cycle; see `docs/performance.md`).
pub(crate) const RK45_STEPS_PER_CYCLE: u64 = 100_000;

/// The smallest RK45 step, relative to the mesh period: below it the step control is
/// fighting round-off or a response that grows without bound.
pub(crate) const RK45_MIN_STEP_PER_PERIOD: f64 = 1e-12;

/// The longest mesh period (s) `simulate` integrates: beyond it the speed is
/// effectively zero (and the step counts and times run out of floating point).
pub(crate) const LONGEST_PERIOD_S: f64 = 1e9;

/// What `--discard auto` lets the slowest mode's transient decay to: 1e-6 of its start,
/// far below the period test's 1e-2 ([`crate::post::transient_visible`]).
pub(crate) const AUTO_DISCARD_DECAY: f64 = 1e-6;

/// The vibration mode of the linearised system (every mesh in contact at its mean
/// stiffness, clearances closed) whose free response decays slowest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SlowestMode {
    /// `zeta omega_n` (1/s): the envelope of its free response is `exp(-zeta omega_n t)`.
    pub decay_rate: f64,
    /// Its natural frequency (Hz).
    pub frequency_hz: f64,
    /// Its damping ratio.
    pub damping_ratio: f64,
}

impl SlowestMode {
    /// Mesh cycles (of period `2 pi / mesh_frequency`) for its transient to shrink to
    /// `fraction` of its start: `ln(1 / fraction) / (zeta omega_n)` seconds, rounded up to
    /// whole cycles (infinite for a mode that does not decay).
    pub(crate) fn cycles_to_decay(&self, fraction: f64, mesh_frequency: f64) -> f64 {
        let seconds = (1.0 / fraction).ln() / self.decay_rate;
        if self.decay_rate > 0.0 && seconds.is_finite() {
            (seconds * mesh_frequency / (2.0 * PI)).ceil()
        } else {
            f64::INFINITY
        }
    }
}

/// The slowest decaying underdamped vibration mode of `sys` at its speed (rigid-body
/// and overdamped modes do not ring: they are left out), `None` when there is none or
/// the eigenproblem fails.
///
/// From the eigenvalues alone (`solve::modes::flexible_eigenvalues`, the eigenvalues of
/// the flexible modes of `solve::modes::modes` bit for bit, in the same order, without
/// the shapes): the same mode at about a third of the cost, a sweep solving it at most
/// once per value.
pub(crate) fn slowest_mode(sys: &System) -> Option<SlowestMode> {
    let eigenvalues = crate::solve::modes::flexible_eigenvalues(sys).ok()?;
    eigenvalues
        .into_iter()
        // A real eigenvalue is an overdamped mode.
        .filter(|lam| !(lam.im == 0.0 && lam.norm() > 0.0))
        .map(|lam| {
            let zeta = crate::solve::modes::damping_ratio(lam);
            SlowestMode {
                decay_rate: zeta * 2.0 * PI * (lam.norm() / (2.0 * PI)),
                frequency_hz: lam.im.abs() / (2.0 * PI),
                damping_ratio: zeta,
            }
        })
        .filter(|m| m.damping_ratio < 1.0)
        .min_by(|a, b| a.decay_rate.total_cmp(&b.decay_rate))
}

/// The cycles `--discard auto` discards for the transient of `mode` to decay to
/// [`AUTO_DISCARD_DECAY`] at the mesh frequency `mesh_frequency` (rad/s), or an error
/// (code E1015) that says why there is no such count: the mode does not decay, or the
/// count, with `keep` kept cycles of `points_per_cycle` steps, exceeds
/// the step limit (10^12 integrator steps, `limits::STEP_LIMIT`) in `runs` integrations.
pub(crate) fn auto_discard(
    mode: Option<SlowestMode>,
    mesh_frequency: f64,
    keep: usize,
    points_per_cycle: usize,
    runs: usize,
    at: &str,
) -> Result<usize, SolverError> {
    let Some(mode) = mode else {
        // Nothing rings: the static start is the steady state up to the excitation.
        return Ok(0);
    };
    let cycles = mode.cycles_to_decay(AUTO_DISCARD_DECAY, mesh_frequency);
    let steps = (cycles + keep as f64) * points_per_cycle as f64 * runs.max(1) as f64;
    if steps.is_nan() || steps > crate::limits::STEP_LIMIT {
        let needed = if cycles.is_finite() {
            format!("needs {} mesh cycles", crate::render::number(cycles))
        } else {
            "never decays".to_string()
        };
        return Err(SolverError::new(
            codes::AUTO_DISCARD,
            format!(
                "--discard auto {at}: the transient of the {} Hz mode (damping ratio {}) {needed} to decay to {} of its start, beyond the work limit of {} integrator steps; give the mode damping, or a --discard count and accept a response that has not settled",
                crate::render::number(mode.frequency_hz),
                crate::render::number(mode.damping_ratio),
                crate::render::number(AUTO_DISCARD_DECAY),
                crate::render::number(crate::limits::STEP_LIMIT),
            ),
        ));
    }
    Ok(cycles as usize)
}

/// Warning W1015's text when `discarded` mesh cycles (at `mesh_frequency`, rad/s) leave
/// the transient of `mode` visible in the kept window ([`crate::post::transient_visible`]),
/// with the count `--discard auto` would discard.
pub(crate) fn unsettled_warning(
    mode: Option<SlowestMode>,
    mesh_frequency: f64,
    discarded: usize,
) -> Option<String> {
    let mode = mode?;
    let period = 2.0 * PI / mesh_frequency;
    let o = crate::post::ClassifyOptions::default();
    if !crate::post::transient_visible(mode.decay_rate, discarded as f64 * period, &o) {
        return None;
    }
    let visible = mode.cycles_to_decay(o.relative_tolerance, mesh_frequency);
    let auto = mode.cycles_to_decay(AUTO_DISCARD_DECAY, mesh_frequency);
    let number = |c: f64| {
        if c.is_finite() {
            crate::render::number(c)
        } else {
            "infinitely many".to_string()
        }
    };
    Some(format!(
        "the response has not settled: {discarded} mesh cycles are discarded before the kept window, but the transient of the {} Hz mode (damping ratio {}) needs {} to fall below {} of its start and {} to fall to {}; give --discard auto (or --cycles with {} more than --keep)",
        crate::render::number(mode.frequency_hz),
        crate::render::number(mode.damping_ratio),
        number(visible),
        crate::render::number(o.relative_tolerance),
        number(auto),
        crate::render::number(AUTO_DISCARD_DECAY),
        number(auto),
    ))
}

/// Why [`simulate`] gave no result. Every variant is a solver error in words (`Deref`
/// gives its code and message).
#[derive(Debug, Clone, PartialEq)]
pub enum SimulateError {
    /// The response grew without bound (the integrators' divergence, or a sample or a
    /// statistic that overflowed): a property of the model at this speed, which a sweep
    /// reports as an `unbounded` step.
    Diverged(SolverError),
    /// The run could not be made: the time span, a setting or the integrator failed.
    Failed(SolverError),
}

impl SimulateError {
    /// The dynamics error `e` in the words `words`: a divergence is
    /// [`SimulateError::Diverged`], everything else [`SimulateError::Failed`].
    fn of(e: &crate::dynamics::DynamicsError, words: SolverError) -> SimulateError {
        match e {
            crate::dynamics::DynamicsError::Diverged { .. } => SimulateError::Diverged(words),
            _ => SimulateError::Failed(words),
        }
    }
    /// The solver error in words.
    pub fn solver_error(&self) -> &SolverError {
        match self {
            SimulateError::Diverged(e) | SimulateError::Failed(e) => e,
        }
    }
}

impl std::ops::Deref for SimulateError {
    type Target = SolverError;
    fn deref(&self) -> &SolverError {
        self.solver_error()
    }
}

impl std::fmt::Display for SimulateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.solver_error().fmt(f)
    }
}

impl std::error::Error for SimulateError {}

impl From<SimulateError> for SolverError {
    fn from(e: SimulateError) -> SolverError {
        match e {
            SimulateError::Diverged(e) | SimulateError::Failed(e) => e,
        }
    }
}

impl crate::diagnostics::IntoDiagnostics for SimulateError {
    fn into_diagnostics(self) -> Vec<Diagnostic> {
        SolverError::from(self).into_diagnostics()
    }
}

impl crate::diagnostics::IntoDiagnostics for crate::dynamics::DynamicsError {
    fn into_diagnostics(self) -> Vec<Diagnostic> {
        vec![Diagnostic::error(self.code(), self.to_string())]
    }
}

/// The time grid of a run: the mesh period, the step, the cycles integrated and kept,
/// and the speed in words (`at N rpm`).
struct Grid {
    period: f64,
    points_per_cycle: usize,
    dt: f64,
    cycles: usize,
    keep: usize,
    at: String,
}

impl Grid {
    /// The grid of `opts` at the first mesh's frequency of `dm`, or why there is none.
    fn of(dm: &DynamicModel, opts: &SimulateOptions) -> Result<Grid, SolverError> {
        let Some(frequency) = cycle_frequency(dm) else {
            return Err(SolverError::new(
                codes::TIME_SPAN,
                "the reference shaft does not turn: give a reference speed (model `speed`, or --speed); a cycle is a mesh cycle of the first mesh, or a revolution of the reference shaft in a model without meshes",
            ));
        };
        let rpm_text = rpm_words(dm.speed * 60.0 / (2.0 * PI));
        let period = 2.0 * PI / frequency;
        let what = match dm.meshes.first() {
            Some(m) => format!("mesh `{}`", m.name),
            None => "a revolution of the reference shaft".to_string(),
        };
        let points_per_cycle = opts.points_per_cycle.max(4);
        let dt = period / points_per_cycle as f64;
        let cycles = opts.cycles.max(1);
        let t_end = cycles as f64 * period;
        if !(period <= LONGEST_PERIOD_S && dt.is_normal() && t_end.is_finite()) {
            return Err(SolverError::new(
                codes::TIME_SPAN,
                format!(
                    "the speed {rpm_text} rpm gives {what} a period of {} s, beyond the longest period integrated ({} s) or too short for a time step; give a speed of a machine (--speed, or the model's `speed`)",
                    crate::render::number(period),
                    crate::render::number(LONGEST_PERIOD_S)
                ),
            )
            .at_speed(dm.speed));
        }
        let (lo, hi) = TOLERANCE_RANGE;
        if opts.integrator == Integrator::Rk45 && !(opts.tolerance >= lo && opts.tolerance < hi) {
            return Err(SolverError::new(
                codes::INTEGRATOR_SETUP,
                format!(
                    "the rk45 tolerance {} must be at least {} and less than {}",
                    crate::render::number(opts.tolerance),
                    crate::render::number(lo),
                    crate::render::number(hi)
                ),
            ));
        }
        Ok(Grid {
            period,
            points_per_cycle,
            dt,
            cycles,
            keep: opts.keep_cycles.clamp(1, cycles),
            at: format!("at {rpm_text} rpm"),
        })
    }
    fn t_end(&self) -> f64 {
        self.cycles as f64 * self.period
    }
}

/// The frequency (rad/s) of the cycle a run counts: the mesh frequency of the first mesh,
/// or in a model without meshes the reference shaft's speed (a cycle is then one of its
/// revolutions); `None` when that does not turn.
pub(crate) fn cycle_frequency(dm: &DynamicModel) -> Option<f64> {
    let w = match dm.meshes.first() {
        Some(m) => m.mesh_frequency,
        None => dm.speed.abs(),
    };
    (w > 0.0).then_some(w)
}

/// A speed in rpm in words: `render::number` prints magnitudes below its floor as 0; a
/// speed that small is what a message is about, so it keeps its exponent.
fn rpm_words(rpm: f64) -> String {
    match crate::render::number(rpm) {
        z if z == "0" && rpm != 0.0 => {
            let e = format!("{rpm:.5e}");
            let (mantissa, exp) = e.split_once('e').unwrap_or((&e, "0"));
            format!(
                "{}e{exp}",
                mantissa.trim_end_matches('0').trim_end_matches('.')
            )
        }
        t => t,
    }
}

/// Integrate `dm` from `start` (the static equilibrium, or rest, when `None`).
pub fn simulate(
    dm: &DynamicModel,
    start: Option<(&[f64], &[f64])>,
    opts: &SimulateOptions,
) -> Result<SimulateResult, SimulateError> {
    simulate_probed(dm, start, opts, &[])
}

/// [`simulate`], recording the probed quantities `probes` over the kept window.
pub(crate) fn simulate_probed(
    dm: &DynamicModel,
    start: Option<(&[f64], &[f64])>,
    opts: &SimulateOptions,
    probes: &[crate::probe::Quantity],
) -> Result<SimulateResult, SimulateError> {
    let n = dm.system.ndof();
    let grid = Grid::of(dm, opts).map_err(SimulateError::Failed)?;
    let projected;
    let probes = match &dm.reduced {
        Some(basis) => {
            projected = crate::reduction::project_probes(basis, probes);
            &projected[..]
        }
        None => probes,
    };
    let (q0, v0) = match start {
        Some((q, v)) => (q.to_vec(), v.to_vec()),
        None if opts.from_rest => (vec![0.0; n], vec![0.0; n]),
        None => (
            dm.static_state.clone().unwrap_or_else(|| vec![0.0; n]),
            vec![0.0; n],
        ),
    };
    let mut state = State::new(0.0, DVector::from_vec(q0), DVector::from_vec(v0));
    let (keep, ppc, dt) = (grid.keep, grid.points_per_cycle, grid.dt);
    let t_keep = (grid.cycles - keep) as f64 * grid.period;
    // The window is half open, [t_keep, t_end): `keep` cycles of `ppc` samples, each phase
    // once (the closed window counted the boundary phase twice). The times are those of
    // `Sampling::Uniform`, bit for bit.
    let sampling = Sampling::Times((0..keep * ppc).map(|k| t_keep + k as f64 * dt).collect());
    let nm = dm.meshes.len();
    let mut rec = Recorder {
        sys: &dm.system,
        meshes: nm,
        time: Vec::with_capacity(keep * ppc),
        dte: vec![Vec::with_capacity(keep * ppc); nm],
        rate: vec![Vec::with_capacity(keep * ppc); nm],
        force: vec![Vec::with_capacity(keep * ppc); nm],
        states: vec![[0; 3]; nm],
        clear_states: vec![[0; 3]; dm.clearances.len()],
        clear_sums: vec![[0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY]; dm.clearances.len()],
        probes,
        probe_values: vec![Vec::with_capacity(keep * ppc); probes.len()],
    };
    let stats = integrate(dm, opts, &grid, &mut state, &sampling, &mut rec)
        .map_err(|e| in_words(&e, dm, opts, &grid.at, grid.period))?;
    let meshes = mesh_summaries(dm, &rec);
    if let Some(e) = overflow(&meshes, &rec, opts, &grid.at) {
        return Err(SimulateError::Diverged(e.at_speed(dm.speed)));
    }
    let (probe_summaries, probe_records) = probe_results(probes, &mut rec);
    if let Some(p) = probe_summaries.iter().find(|p| {
        ![p.mean, p.rms, p.p2p, p.max_abs]
            .iter()
            .all(|v| v.is_finite())
    }) {
        return Err(SimulateError::Diverged(
            SolverError::new(
                codes::DIVERGED,
                format!(
                    "{} {}: {DIVERGED}: probe `{}` ({}) overflowed in the kept cycles; the system is unstable at this speed or a value is far outside any machine",
                    opts.integrator.name(),
                    grid.at,
                    p.name,
                    p.dof
                ),
            )
            .at_speed(dm.speed),
        ));
    }
    Ok(SimulateResult {
        reduction: None,
        title: None,
        speed_rpm: dm.speed * 60.0 / (2.0 * PI),
        integrator: opts.integrator,
        cycles: grid.cycles,
        points_per_cycle: ppc,
        keep_cycles: keep,
        step_s: dt,
        subdivided_steps: stats.subdivided_steps,
        smallest_step_s: dt / 2f64.powi(stats.max_halvings as i32),
        steps: stats.steps,
        meshes,
        clearances: clearance_summaries(dm, &rec),
        dimensionless: None,
        time: rec.time,
        dte: rec.dte,
        dte_rate: rec.rate,
        force: rec.force,
        end_state: Some((state.q.as_slice().to_vec(), state.v.as_slice().to_vec())),
        probes: probe_summaries,
        probe_records,
        floquet: None,
    })
}

/// The probes' records (mesh quantities taken from the mesh records) and statistics.
fn probe_results(
    probes: &[crate::probe::Quantity],
    rec: &mut Recorder,
) -> (Vec<ProbeSummary>, Vec<Vec<f64>>) {
    use crate::probe::Reading;
    let records: Vec<Vec<f64>> = probes
        .iter()
        .zip(std::mem::take(&mut rec.probe_values))
        .map(|(p, values)| match p.reading {
            Reading::MeshDte(i) => rec.dte.get(i).cloned().unwrap_or_default(),
            Reading::MeshForce(i) => rec.force.get(i).cloned().unwrap_or_default(),
            Reading::Linear { .. } => values,
        })
        .collect();
    let summaries = probes
        .iter()
        .zip(&records)
        .map(|(p, x)| {
            let [mean, rms, p2p, max_abs] = signal_stats(x);
            ProbeSummary {
                name: p.name.clone(),
                dof: p.dof.clone(),
                unit: p.unit,
                key_unit: p.key_unit,
                mean,
                rms,
                p2p,
                max_abs,
                node: p.node.clone(),
                bearing: p.bearing,
            }
        })
        .collect();
    (summaries, records)
}

/// The run of `opts.integrator` over `grid` from `state`, recorded by `rec`.
fn integrate(
    dm: &DynamicModel,
    opts: &SimulateOptions,
    grid: &Grid,
    state: &mut State,
    sampling: &Sampling,
    rec: &mut Recorder,
) -> Result<crate::dynamics::RunStats, crate::dynamics::DynamicsError> {
    let t_end = grid.t_end();
    match opts.integrator {
        Integrator::Newmark => Newmark::new(&dm.system, grid.dt, NewmarkParams::default())
            .and_then(|mut i| i.run(state, t_end, sampling, rec)),
        Integrator::Rk4 => Rk4::new(&dm.system, grid.dt, Rk4Options::default())
            .and_then(|mut i| i.run(state, t_end, sampling, rec)),
        Integrator::Rk45 => {
            let o = Rk45Options {
                rtol: opts.tolerance,
                atol: opts.tolerance * 1e-6,
                max_steps: RK45_STEPS_PER_CYCLE.saturating_mul(grid.cycles as u64),
                min_step: RK45_MIN_STEP_PER_PERIOD * grid.period,
                ..Rk45Options::default()
            };
            DormandPrince::new(&dm.system, o).and_then(|mut i| i.run(state, t_end, sampling, rec))
        }
    }
}

/// The statistics of every mesh over the kept window.
fn mesh_summaries(dm: &DynamicModel, rec: &Recorder) -> Vec<MeshSummary> {
    dm.meshes
        .iter()
        .enumerate()
        .map(|(i, info)| {
            let x = &rec.dte[i];
            let f = &rec.force[i];
            let [mean, rms, p2p, _] = signal_stats(x);
            let cnt = f.len().max(1) as f64;
            let fmax = f.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
            let s = rec.states[i];
            let total = (s[0] + s[1] + s[2]).max(1) as f64;
            MeshSummary {
                name: info.name.clone(),
                mesh_frequency_hz: info.mesh_frequency / (2.0 * PI),
                rms_dte_m: rms,
                p2p_dte_m: p2p,
                mean_dte_m: mean,
                mean_force_n: f.iter().sum::<f64>() / cnt,
                max_force_n: fmax,
                dynamic_factor: info
                    .static_force_n
                    .filter(|s| s.abs() > 0.0)
                    .map(|s| fmax / s.abs()),
                contact: ContactShare {
                    drive: s[0] as f64 / total,
                    open: s[1] as f64 / total,
                    back: s[2] as f64 / total,
                },
                rms_dte: None,
                p2p_dte: None,
                mean_dte: None,
            }
        })
        .collect()
}

/// An overflow is never a result: the divergence (E1012) of the first mesh with a sample
/// or a statistic that is not finite (the samples may be finite and their squares not).
fn overflow(
    meshes: &[MeshSummary],
    rec: &Recorder,
    opts: &SimulateOptions,
    at: &str,
) -> Option<SolverError> {
    let (_, m) = meshes.iter().enumerate().find(|(i, m)| {
        let samples = rec.dte[*i]
            .iter()
            .chain(&rec.force[*i])
            .chain(&rec.rate[*i]);
        let stats = [
            m.rms_dte_m,
            m.p2p_dte_m,
            m.mean_dte_m,
            m.mean_force_n,
            m.max_force_n,
        ];
        samples.chain(&stats).any(|v| !v.is_finite())
    })?;
    Some(SolverError::new(
        codes::DIVERGED,
        format!(
            "{} {at}: {DIVERGED}: mesh `{}` overflowed (its deflection, force or their statistics are not finite in the kept cycles); the system is unstable at this speed or a value (error amplitude, stiffness, load) is far outside any machine",
            opts.integrator.name(),
            m.name
        ),
    ))
}

/// The contact fractions and deflection statistics of every clearance over the kept
/// window.
fn clearance_summaries(dm: &DynamicModel, rec: &Recorder) -> Vec<ClearanceSummary> {
    dm.clearances
        .iter()
        .zip(rec.clear_states.iter().zip(&rec.clear_sums))
        .map(|(info, (st, sums))| {
            let cnt = (st[0] + st[1] + st[2]).max(1) as f64;
            let mean = sums[0] / cnt;
            ClearanceSummary {
                name: info.name.clone(),
                item: info.item.clone(),
                unit: info.unit,
                half_clearance: info.half_clearance,
                mean_deflection: mean,
                rms_deflection: (sums[1] / cnt - mean * mean).max(0.0).sqrt(),
                p2p_deflection: if sums[3] >= sums[2] {
                    sums[3] - sums[2]
                } else {
                    0.0
                },
                contact: ClearanceContact {
                    positive: st[0] as f64 / cnt,
                    open: st[1] as f64 / cnt,
                    negative: st[2] as f64 / cnt,
                },
            }
        })
        .collect()
}

/// A dynamics error in the words of the model: its code, the speed, the integrator and
/// the setting to change; a divergence is [`SimulateError::Diverged`].
fn in_words(
    e: &crate::dynamics::DynamicsError,
    dm: &DynamicModel,
    opts: &SimulateOptions,
    at: &str,
    period: f64,
) -> SimulateError {
    use crate::dynamics::DynamicsError as E;
    let integ = opts.integrator.name();
    let msg = match e {
        E::StepSizeTooSmall { time, step } => format!(
            "{integ} {at}: the adaptive step fell to {} s at t = {} s, below {} of the mesh period, without meeting the tolerance {}; the response is probably diverging (mesh stiffness or loads far outside any machine?) or the tolerance is too tight",
            crate::render::number(*step),
            crate::render::number(*time),
            crate::render::number(RK45_MIN_STEP_PER_PERIOD),
            crate::render::number(opts.tolerance)
        ),
        E::TooManySteps { time, max_steps } => format!(
            "{integ} {at}: the step budget of {max_steps} steps ({RK45_STEPS_PER_CYCLE} per mesh cycle) ran out at t = {} s of {} s (mesh cycle {} of {}) with tolerance {}; loosen the tolerance, use the newmark integrator, or look for a stiffness far outside any machine",
            crate::render::number(*time),
            crate::render::number(opts.cycles.max(1) as f64 * period),
            (time / period).floor() as u64 + 1,
            opts.cycles.max(1),
            crate::render::number(opts.tolerance)
        ),
        E::SingularEffectiveStiffness { step } => format!(
            "newmark {at}: the effective stiffness K + M/(beta h^2) + gamma C/(beta h) with step h = {} s is singular{}; a stiffness, mass or inertia far outside any machine, or a speed far too low for its time step",
            crate::render::number(*step),
            largest_mesh(dm)
        ),
        E::UnstableStep { .. } => format!("rk4 {at}: {e}"),
        E::Invalid { what, why } if what.contains("step") => format!(
            "{integ} {at}: the time step is not usable ({what}: {why}); give a speed and --points-per-cycle of a machine"
        ),
        _ => format!("{integ} {at}: {e}"),
    };
    SimulateError::of(e, SolverError::new(e.code(), msg).at_speed(dm.speed))
}

/// `" (largest mesh stiffness: mesh `m`, k N/m)"`, or nothing without meshes.
fn largest_mesh(dm: &DynamicModel) -> String {
    dm.meshes
        .iter()
        .zip(&dm.system.meshes)
        .map(|(info, m)| (info, m.law.stiffness.mean()))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map_or(String::new(), |(info, k)| {
            format!(
                " (stiffest mesh: `{}`, {} N/m)",
                info.name,
                crate::render::number(k)
            )
        })
}

/// The scales of the dimensionless form for `dm` (`MeshScales::for_single_mesh`: the
/// only mesh's `omega_n = sqrt(k_m / m_e)` and half backlash), or a diagnostic (`E1004`)
/// for a model with several meshes or a mesh without backlash.
pub fn dimensionless_scales(dm: &DynamicModel) -> Result<MeshScales, Diagnostic> {
    let unsupported = |msg: String| Diagnostic::error(codes::UNSUPPORTED, msg);
    match dm.meshes.as_slice() {
        [m] if m.half_backlash_m > 0.0 => MeshScales::for_single_mesh(&dm.system).map_err(|e| {
            unsupported(format!("mesh `{}`: {e}", m.name)).primary(m.span, "this mesh")
        }),
        [m] => {
            let d = unsupported(format!(
                "mesh `{}` has no backlash: the dimensionless form scales displacements by the half backlash",
                m.name
            ))
            .help("give the mesh a `backlash`, or run without --dimensionless");
            Err(d.primary(m.span, "no backlash"))
        }
        ms => {
            let mut d = unsupported(format!(
                "the dimensionless form needs a model with exactly one mesh; this one has {}",
                ms.len()
            ))
            .help("run without --dimensionless: the time and length scales of one mesh do not fit the others");
            for m in ms.iter().take(4) {
                d = d.secondary(m.span, "a mesh");
            }
            Err(d)
        }
    }
}

impl SimulateResult {
    /// Rescales the run to the dimensionless form of papers 001 and 004: time
    /// `tau = omega_n t`, DTE `lambda = delta / b`, its rate `delta' / (b omega_n)`, force
    /// `F / (m_e b omega_n^2)`; adds `rms_dte`, `p2p_dte`, `mean_dte` (over `b`) to every
    /// mesh and the scales to the summary. The dimensional keys keep their values.
    pub fn make_dimensionless(&mut self, s: &MeshScales) {
        if self.dimensionless.is_some() {
            return;
        }
        s.scale_times(&mut self.time);
        for d in &mut self.dte {
            s.scale_deflections(d);
        }
        for r in &mut self.dte_rate {
            r.iter_mut().for_each(|x| *x = s.lambda_rate(*x));
        }
        for f in &mut self.force {
            f.iter_mut().for_each(|x| *x = s.force(*x));
        }
        for m in &mut self.meshes {
            m.rms_dte = Some(s.lambda(m.rms_dte_m));
            m.p2p_dte = Some(s.lambda(m.p2p_dte_m));
            m.mean_dte = Some(s.lambda(m.mean_dte_m));
        }
        let wm = self
            .meshes
            .first()
            .map_or(0.0, |m| m.mesh_frequency_hz * 2.0 * PI);
        self.dimensionless = Some(DimensionlessScales {
            omega_n: s.omega_n,
            half_backlash_m: s.half_backlash,
            equivalent_mass_kg: s.equivalent_mass,
            mean_stiffness_n_per_m: s.mean_stiffness,
            frequency_ratio: s.frequency_ratio(wm),
            step: s.tau(self.step_s),
        });
    }

    /// The result as the text `gear simulate` prints.
    pub fn render(&self) -> String {
        use crate::render::number;
        let mut s = format!(
            "time response at {} rpm: {}, {} {} x {} points (step {} s), statistics over the last {} cycles\n",
            number(self.speed_rpm),
            self.integrator.name(),
            self.cycles,
            if self.meshes.is_empty() {
                "revolutions of the reference shaft"
            } else {
                "mesh cycles"
            },
            self.points_per_cycle,
            number(self.step_s),
            self.keep_cycles
        );
        if self.subdivided_steps > 0 {
            s.push_str(&format!(
                "{} of {} steps were subdivided after a Newton failure (smallest step {} s)\n",
                self.subdivided_steps,
                self.steps,
                number(self.smallest_step_s)
            ));
        }
        if self.meshes.is_empty() {
            self.render_probes_and_clearances(&mut s);
            return s;
        }
        s.push_str(&format!(
            "{:<24} {:>12} {:>12} {:>12} {:>12} {:>9} {:>7} {:>7} {:>7}\n",
            "mesh",
            "rms DTE um",
            "p2p DTE um",
            "mean F N",
            "max F N",
            "dyn fac",
            "drive",
            "open",
            "back"
        ));
        for m in &self.meshes {
            s.push_str(&format!(
                "{:<24} {:>12} {:>12} {:>12} {:>12} {:>9} {:>7} {:>7} {:>7}\n",
                m.name,
                number(m.rms_dte_m * 1e6),
                number(m.p2p_dte_m * 1e6),
                number(m.mean_force_n),
                number(m.max_force_n),
                m.dynamic_factor.map(number).unwrap_or_else(|| "-".into()),
                number(m.contact.drive),
                number(m.contact.open),
                number(m.contact.back)
            ));
        }
        if let Some(d) = &self.dimensionless {
            s.push_str(&format!(
                "dimensionless: tau = omega_n t with omega_n = {} rad/s, lambda = DTE / b with b = {} um; frequency ratio {}\n",
                number(d.omega_n),
                number(d.half_backlash_m * 1e6),
                number(d.frequency_ratio)
            ));
            s.push_str(&format!(
                "{:<24} {:>12} {:>12} {:>12}\n",
                "mesh", "rms DTE/b", "p2p DTE/b", "mean DTE/b"
            ));
            for m in &self.meshes {
                let f = |v: Option<f64>| v.map(number).unwrap_or_else(|| "-".into());
                s.push_str(&format!(
                    "{:<24} {:>12} {:>12} {:>12}\n",
                    m.name,
                    f(m.rms_dte),
                    f(m.p2p_dte),
                    f(m.mean_dte)
                ));
            }
        }
        self.render_probes_and_clearances(&mut s);
        if let Some(f) = &self.floquet {
            s.push_str(&f.render());
            s.push('\n');
        }
        s
    }

    /// The probe and clearance tables of [`SimulateResult::render`].
    fn render_probes_and_clearances(&self, s: &mut String) {
        use crate::render::number;
        if !self.probes.is_empty() {
            s.push_str(&format!(
                "{:<24} {:>5} {:>12} {:>12} {:>12} {:>12}\n",
                "probe", "unit", "mean", "rms", "p2p", "max |x|"
            ));
            for p in &self.probes {
                s.push_str(&format!(
                    "{:<24} {:>5} {:>12} {:>12} {:>12} {:>12}\n",
                    p.label(),
                    p.unit,
                    number(p.mean),
                    number(p.rms),
                    number(p.p2p),
                    number(p.max_abs)
                ));
            }
        }
        if !self.clearances.is_empty() {
            s.push_str(&format!(
                "{:<24} {:>5} {:>12} {:>12} {:>12} {:>7} {:>7} {:>7}\n",
                "clearance", "unit", "half", "rms defl", "mean defl", "+side", "open", "-side"
            ));
            for c in &self.clearances {
                s.push_str(&format!(
                    "{:<24} {:>5} {:>12} {:>12} {:>12} {:>7} {:>7} {:>7}\n",
                    c.name,
                    c.unit,
                    number(c.half_clearance),
                    number(c.rms_deflection),
                    number(c.mean_deflection),
                    number(c.contact.positive),
                    number(c.contact.open),
                    number(c.contact.negative)
                ));
            }
        }
    }

    /// Time history CSV of the kept window: time, then DTE and force of every mesh
    /// (`tau`, `{mesh}_dte`, `{mesh}_force` in a dimensionless run).
    pub fn to_csv(&self) -> String {
        let dimless = self.dimensionless.is_some();
        let mut s = String::from(if dimless { "tau" } else { "time_s" });
        for m in &self.meshes {
            if dimless {
                s.push_str(&format!(",{0}_dte,{0}_force", m.name));
            } else {
                s.push_str(&format!(",{0}_dte_m,{0}_force_n", m.name));
            }
        }
        for p in &self.probes {
            s.push_str(&format!(",{}_{}", p.label(), p.key_unit));
        }
        s.push('\n');
        for (k, t) in self.time.iter().enumerate() {
            s.push_str(&format!("{t:e}"));
            for i in 0..self.meshes.len() {
                s.push_str(&format!(",{:e},{:e}", self.dte[i][k], self.force[i][k]));
            }
            for r in &self.probe_records {
                s.push_str(&format!(",{:e}", r.get(k).copied().unwrap_or(f64::NAN)));
            }
            s.push('\n');
        }
        s
    }
}

impl ProbeSummary {
    /// `NODE.DOF`, `BEARING.fx`, `MESH.dte`: the probe's name with its component, once.
    pub fn label(&self) -> String {
        if self.name.ends_with(&format!(".{}", self.dof)) {
            self.name.clone()
        } else {
            format!("{}.{}", self.name, self.dof)
        }
    }
}

#[cfg(test)]
mod settle_tests {
    use super::*;

    /// A diverged run is the variant `Diverged` (a sweep marks its step `unbounded`); a
    /// failed Newton iteration is a failure of the run.
    #[test]
    fn divergence_is_a_variant() {
        let diverged = crate::dynamics::DynamicsError::Diverged {
            time: 0.1,
            mesh: "m".into(),
            deflection: 60.0,
            limit: 50.0,
        };
        let words = SolverError::new(diverged.code(), diverged.to_string());
        assert!(matches!(
            SimulateError::of(&diverged, words),
            SimulateError::Diverged(_)
        ));
        let newton = crate::dynamics::DynamicsError::NewtonFailed {
            time: 0.1,
            mesh: "m".into(),
            iterations: 50,
        };
        let words = SolverError::new(newton.code(), newton.to_string());
        assert!(matches!(
            SimulateError::of(&newton, words),
            SimulateError::Failed(_)
        ));
    }

    /// A single-DOF oscillator with zeta = 0.05, omega_n = 1 rad/s decays as
    /// exp(-0.05 t): to 1e-6 after ln(1e6) / 0.05 = 276.3 s, 43.97 -> 44 cycles of a
    /// 1 rad/s mesh; without damping it never does and `--discard auto` is refused.
    #[test]
    fn auto_discard_is_the_decay_time_in_cycles_and_refuses_an_undamped_mode() {
        let mode = SlowestMode {
            decay_rate: 0.05,
            frequency_hz: 1.0 / (2.0 * PI),
            damping_ratio: 0.05,
        };
        assert_eq!(mode.cycles_to_decay(AUTO_DISCARD_DECAY, 1.0), 44.0);
        assert_eq!(
            auto_discard(Some(mode), 1.0, 50, 100, 1, "here").ok(),
            Some(44)
        );
        let undamped = SlowestMode {
            decay_rate: 0.0,
            ..mode
        };
        let e = auto_discard(Some(undamped), 1.0, 50, 100, 1, "here").unwrap_err();
        assert_eq!(e.code, codes::AUTO_DISCARD);
        assert!(e.message.contains("never decays"), "{}", e.message);
    }
}
