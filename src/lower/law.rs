//! The time-response law of each mesh, built once in lowering from the mesh item: the
//! `dynamics` stiffness law its stiffness model gave (`stiffness::StiffnessModel`, tables
//! resolved from the model's tables; `helical_analytic`'s from the sampled [`HelicalParts`]), the transmission error, the resolved phase (`auto`
//! included), backlash and the stiffness ratio inside it, the back side, the gap damping,
//! the damping, paper 003's tilt parts and the friction with its geometry.
//! `simulate::dynamic_model` only sets the mesh frequency of the speed it runs at and puts
//! the laws on the assembled coupling vectors.
//!
//! Mesh phase `auto`: a mesh whose pinion sits at distribution angle `gamma` around a
//! central gear of `z` teeth starts its mesh cycle at `frac(z gamma / 2 pi)` of a
//! cycle after the mesh at angle 0 — the tooth-passing offset of equally spaced or
//! unequally spaced pinions (the planetary phasing rule of Parker and Lin). A mesh
//! without a distribution angle has phase 0.
//!
//! # Friction
//! For a placed mesh with `friction = mu`: the friction force `eta mu F_n` acts at the
//! pitch point along the sliding direction `s`, the unit vector perpendicular to the
//! line of action `n` in the plane of `n` and the pinion's radial direction `rho` at the
//! contact (`s ~ rho - (rho.n) n`; for paper 001's helical face gear this is its
//! `(a6, -a1, -a2)` against `n = (a5, a3, a4)`, eq. 7). Its generalized vector is the
//! rigid-body one, `[s, (c - p) x s]` on the pinion and the opposite on the gear (paper
//! 001 eq. 12, where the friction enters the torque through `F_z r_p`, i.e. at the pitch
//! point). The sign of `s` is chosen from the kinematics so that friction opposes
//! sliding ([`MeshFriction::at_speed`]: it depends on the sign of the speed run): in the
//! recess (`eta = +1`) the contact lies at `c + u n`, `u > 0` (the contact travels along
//! the force on the gear), where the pinion slides relative to the gear with
//! `v_p - v_g = u (w_p - w_g) x n`; the friction on the pinion, `-eta mu F s`, must point
//! against it, so `s . ((w_p - w_g) x n) > 0`. (This is eq. 7's printed sign reversed:
//! with eq. 8's `eta` the paper's friction on the pinion points to its root in the
//! recess, against the sliding; on the driver friction points away from the pitch
//! point.) The pitch-point fraction of the mesh cycle is paper 001's eqs. 8-9 evaluated
//! with the pinion's tip radius `r_a1 = r_p + m_n (addendum + x)`, base radius
//! `r_b1 = r_p cos alpha_t`, transverse base pitch `p_b = 2 pi r_b1 / z_1` and the mesh's
//! contact ratio: `s_pitch = eps - (sqrt(r_a1^2 - r_b1^2) - r_b1 tan alpha_t) / p_b`. Not
//! modelled: the travel of the contact point (the friction arm `l_p` of paper 001 eq. 15
//! enters only at its pitch-point value), friction in the static equilibrium.
//!
//! A law the time response cannot use (a stiffness table that is not a periodic table,
//! friction on gears without positions) is kept as its diagnostic in
//! [`MeshElement::law`]: the linear analyses do not need it, `simulate` reports it.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use super::clearance::projection;
use super::stiffness::StiffnessLaw;
use super::{v3, HelicalParts, Lowerer, MeshElement};
use crate::diagnostics::{codes, Diagnostic};
use crate::dynamics::{
    Coupling, DampingMode, Friction, MeshLaw, PeriodicTable, PinionGeometry, Stiffness,
    TiltStiffness, TransmissionError,
};
use crate::elements::GearMesh;
use crate::model::{Checked, Model, ModelItem, Value};

type Args = BTreeMap<String, Checked>;

/// The time-response law of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshDynamics {
    /// The force law with its mesh frequency left at 0: `simulate::dynamic_model` sets it
    /// from the speed it runs at (`z_p |pinion speed|`).
    pub law: MeshLaw,
    /// Tooth friction, when the mesh has `friction > 0`.
    pub friction: Option<MeshFriction>,
}

impl Default for MeshDynamics {
    /// A placeholder (a zero constant stiffness) that the lowering replaces.
    fn default() -> Self {
        MeshDynamics {
            law: MeshLaw::new(0.0, Stiffness::Constant(0.0)),
            friction: None,
        }
    }
}

/// The friction of a mesh (module docs): the law with the unoriented sliding direction,
/// and what orients it at a speed.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFriction {
    /// Coefficient, pitch-point fraction and the generalized vector of `direction`.
    pub friction: Friction,
    /// Unit sliding direction `s` (global), before its sign is set by the kinematics.
    pub direction: [f64; 3],
    /// Unit line of action (global).
    pub line_of_action: [f64; 3],
    /// Pinion and gear axes (global).
    pub axes: [[f64; 3]; 2],
    /// Pinion and gear speeds over the reference speed.
    pub speed_ratios: [f64; 2],
}

impl MeshFriction {
    /// The friction at reference speed `speed` (rad/s): `s` turned so that the friction
    /// opposes the sliding, `s . ((w_p - w_g) x n) > 0` (module docs).
    pub fn at_speed(&self, speed: f64) -> Friction {
        let (s, n) = (v3(self.direction), v3(self.line_of_action));
        let (ap, ag) = (v3(self.axes[0]), v3(self.axes[1]));
        let wp = self.speed_ratios[0] * speed;
        let wg = self.speed_ratios[1] * speed;
        let slide = (ap * wp - ag * wg).cross(&n);
        let mut f = self.friction.clone();
        if s.dot(&slide) < 0.0 {
            // The generalized vector of -s is exactly the negated one of s.
            let flipped: Vec<(usize, f64)> = f.direction.entries().map(|(i, v)| (i, -v)).collect();
            f.direction = Coupling::sparse(&flipped);
        }
        f
    }
}

pub(super) fn arg(args: &Args, k: &str) -> Option<f64> {
    args.get(k).and_then(Checked::si)
}

pub(super) fn list(args: &Args, k: &str) -> Vec<f64> {
    match args.get(k).map(|c| &c.value) {
        Some(Value::List(l)) => l.iter().filter_map(Checked::si).collect(),
        _ => Vec::new(),
    }
}

/// The model's table named by `file = ...`, as a periodic table.
pub(super) fn table(model: &Model, args: &Args) -> Option<PeriodicTable> {
    let file = match args.get("file").map(|c| &c.value) {
        Some(Value::Str(f)) => f,
        _ => return None,
    };
    let t = model.tables.get(file)?;
    let pts: Vec<(f64, f64)> = t.x.iter().copied().zip(t.y.iter().copied()).collect();
    PeriodicTable::new(&pts).ok()
}

/// One of the sampled parts of a `helical_analytic` mesh as a periodic table, times `scale`.
fn helical_table(
    hp: Option<&HelicalParts>,
    part: impl Fn(&HelicalParts) -> &Vec<f64>,
    scale: f64,
) -> Option<Stiffness> {
    let hp = hp?;
    let v: Vec<f64> = part(hp).iter().map(|x| x * scale).collect();
    PeriodicTable::uniform(&v).ok().map(Stiffness::Table)
}

/// The drive-side stiffness of mesh `me`: the law its stiffness model built, or the sampled
/// `k_l(u)` of `helical_analytic`.
fn stiffness(law: StiffnessLaw, me: &MeshElement) -> Result<Stiffness, Diagnostic> {
    match law {
        StiffnessLaw::Built(law) => law,
        // Paper 003's analytic helical model: k_l(u) sampled over one cycle (its moment and
        // tilt parts are the law's tilt part).
        StiffnessLaw::Sampled => {
            helical_table(me.helical.as_ref(), |hp| &hp.k_l, 1.0).ok_or_else(|| {
                Diagnostic::error(
                    codes::ELEMENT,
                    format!(
                        "mesh `{}`: its analytic helical stiffness has no samples",
                        me.name
                    ),
                )
                .primary(me.span, "in this mesh")
            })
        }
    }
}

/// The static transmission error of a mesh item.
fn transmission_error(model: &Model, it: &ModelItem) -> TransmissionError {
    let Some(Value::Call { name, args }) = it.get("error").map(|c| &c.value) else {
        return TransmissionError::None;
    };
    match name.as_str() {
        "harmonic" => {
            let mut a = vec![arg(args, "amplitude").unwrap_or(0.0)];
            a.extend(list(args, "amplitudes"));
            let psi = arg(args, "phase").unwrap_or(0.0);
            // The phase is a shift of the whole error curve: n psi for harmonic n.
            let phases = (1..=a.len()).map(|n| n as f64 * psi).collect();
            TransmissionError::Harmonic {
                amplitudes: a,
                phases,
            }
        }
        "fourier" => TransmissionError::Fourier {
            e0: arg(args, "mean").unwrap_or(0.0),
            a: list(args, "a"),
            b: list(args, "b"),
        },
        "parabolic" => TransmissionError::Parabolic {
            amplitude: arg(args, "amplitude").unwrap_or(0.0),
        },
        "table" => table(model, args).map_or(TransmissionError::None, TransmissionError::Table),
        _ => TransmissionError::None,
    }
}

/// `phase = auto` (module docs): the tooth-passing offset of the pinion's distribution
/// angle on the central gear.
fn auto_phase(model: &Model, mesh: &ModelItem) -> f64 {
    let Some(gamma) = mesh.si("angle") else {
        return 0.0;
    };
    let Some(z) = mesh
        .word("gear")
        .and_then(|g| model.gears.get(g))
        .map(|g| g.teeth as f64)
    else {
        return 0.0;
    };
    let cycles = z * gamma / (2.0 * PI);
    2.0 * PI * (cycles - cycles.floor())
}

/// Paper 003's moment and tilt parts: `k_x = k_a / rho` and `k_g = k_t / rho^2` on the tilt
/// coupling (placed gears only); the back side is the phase-shifted copy, scaled with the
/// line part when `back_stiffness` gives its mean.
fn tilt(me: &MeshElement, back_k: Option<f64>) -> Option<TiltStiffness> {
    let hp = me.helical.as_ref().filter(|hp| hp.g.is_some())?;
    let r = hp.rho;
    Some(TiltStiffness {
        cross: helical_table(Some(hp), |hp| &hp.k_a, 1.0 / r)?,
        tilt: helical_table(Some(hp), |hp| &hp.k_t, 1.0 / (r * r))?,
        back_scale: back_k.map_or(1.0, |b| b / me.k_mean),
    })
}

impl Lowerer<'_> {
    /// The time-response law of mesh `me` (lowered from item `it`), or the diagnostic that
    /// the time response reports for it.
    pub(super) fn mesh_law(
        &self,
        it: &ModelItem,
        me: &MeshElement,
        stiffness_law: StiffnessLaw,
    ) -> Result<MeshDynamics, Diagnostic> {
        let model = self.model;
        // The given phase is read once, into the mesh element; `auto` is resolved here.
        let phase = me.phase.unwrap_or_else(|| auto_phase(model, it));
        let mut law = MeshLaw::new(0.0, stiffness(stiffness_law, me)?)
            .with_phase(phase)
            .with_error(transmission_error(model, it))
            .with_damping(me.damping);
        let (inside, back_k, back_phase) = match it.get("backlash").map(|c| &c.value) {
            Some(Value::Call { args, .. }) => (
                arg(args, "inside_ratio").unwrap_or(0.0),
                arg(args, "back_stiffness"),
                arg(args, "back_phase").unwrap_or(0.0),
            ),
            _ => (0.0, None, 0.0),
        };
        if me.half_backlash > 0.0 || it.get("backlash").is_some() {
            law = law.with_backlash(me.half_backlash, inside);
            // Damping in the gap is the model's choice (`gap_damping`): papers 001, 002
            // and 004 write c delta' at all times, paper 000 multiplies it by lambda_0.
            if it.word("gap_damping") == Some("off") {
                law.damping_mode = DampingMode::InContact;
            }
        }
        let tilt = tilt(me, back_k);
        let back_stiffness = match (&me.helical, back_k) {
            (Some(hp), Some(b)) => helical_table(Some(hp), |hp| &hp.k_l, b / me.k_mean),
            (_, b) => b.map(Stiffness::Constant),
        };
        if back_k.is_some() || back_phase != 0.0 {
            law = law.with_back_side(back_stiffness, back_phase);
        }
        if let Some(t) = tilt {
            law = law.with_tilt(t);
        }
        let mu = it.si("friction").unwrap_or(0.0);
        let friction = if mu > 0.0 {
            Some(self.friction(it, me, mu)?)
        } else {
            None
        };
        Ok(MeshDynamics { law, friction })
    }

    /// The friction of mesh `me` (module docs), or a diagnostic.
    fn friction(
        &self,
        it: &ModelItem,
        me: &MeshElement,
        mu: f64,
    ) -> Result<MeshFriction, Diagnostic> {
        let unplaced = || {
            Diagnostic::error(
                codes::UNSUPPORTED,
                format!(
                    "mesh `{}`: friction needs the gears placed in space (node positions), to find the sliding direction",
                    me.name
                ),
            )
            .primary(me.span, "friction on this mesh")
            .help("give the gear nodes positions, or leave `friction` out")
        };
        let (Some(c), Some(n)) = (me.contact, me.line_of_action) else {
            return Err(unplaced());
        };
        let (c, n) = (v3(c), v3(n));
        let (np, ng) = (me.nodes[0], me.nodes[1]);
        let nodes = &self.nodes;
        let (op, og) = (v3(nodes[np].position), v3(nodes[ng].position));
        let ap = nodes[np].frame.column(2).into_owned();
        let ag = nodes[ng].frame.column(2).into_owned();
        let pinion = self.model.gears.get(&me.pinion);
        let pitem = self.model.items.get(&me.pinion);
        let sigma = if pinion.is_some_and(|p| p.kind.is_internal()) {
            -1.0
        } else {
            1.0
        };
        let rho = (c - op) - ap * ap.dot(&(c - op));
        let mut s = (rho * sigma) - n * n.dot(&(rho * sigma));
        let sn = s.norm();
        if !(sn.is_finite() && sn > 1e-12 * rho.norm().max(1e-300)) {
            return Err(unplaced());
        }
        s /= sn;
        let gm = GearMesh::new(s, c, op, og).map_err(|_| unplaced())?;
        let d = gm.coupling_vector();
        let kept = self.model.dofs();
        let nk = kept.len();
        let mut entries = Vec::new();
        for (a, &node) in [np, ng].iter().enumerate() {
            let p = projection(&nodes[node].frame, &kept);
            for j in 0..nk {
                let val: f64 = (0..6).map(|r| p[(r, j)] * d[6 * a + r]).sum();
                if val != 0.0 {
                    entries.push((node * nk + j, val));
                }
            }
        }
        // Pitch-point fraction (paper 001, eqs. 8-9).
        let alpha_n = it
            .si("pressure_angle")
            .unwrap_or(crate::schema::defaults::PRESSURE_ANGLE_DEG.to_radians());
        let beta = it.si("helix_angle").unwrap_or(0.0);
        let alpha_t = (alpha_n.tan() / beta.cos()).atan();
        let geometry = pinion.map(|p| {
            let ha = pitem
                .and_then(|i| i.si("addendum"))
                .unwrap_or(crate::schema::defaults::ADDENDUM);
            let x = pitem
                .and_then(|i| i.si("profile_shift"))
                .unwrap_or(crate::schema::defaults::PROFILE_SHIFT);
            let rb = p.pitch_radius * alpha_t.cos();
            (
                p.pitch_radius + p.module * (ha + x),
                rb,
                2.0 * PI * rb / p.teeth as f64,
            )
        });
        let direction = Coupling::sparse(&entries);
        let friction = match (geometry, me.contact_ratio) {
            (Some((ra, rb, pb)), Some(eps)) => {
                let pinion = PinionGeometry {
                    addendum_radius: ra,
                    base_radius: rb,
                    base_pitch: pb,
                    contact_ratio: eps,
                    pressure_angle: alpha_t,
                };
                Friction::from_pinion_geometry(mu, direction, None, &pinion)
                    .map_err(|e| {
                        Diagnostic::error(codes::ELEMENT, format!("mesh `{}`: {e}", me.name))
                            .primary(me.span, "friction on this mesh")
                    })?
            }
            _ => return Err(Diagnostic::error(
                codes::UNSUPPORTED,
                format!(
                    "mesh `{}`: friction needs the contact ratio of the pair, which was not derived for this mesh",
                    me.name
                ),
            )
            .primary(me.span, "friction on this mesh")),
        };
        Ok(MeshFriction {
            friction,
            direction: [s.x, s.y, s.z],
            line_of_action: [n.x, n.y, n.z],
            axes: [[ap.x, ap.y, ap.z], [ag.x, ag.y, ag.z]],
            speed_ratios: [nodes[np].speed_ratio, nodes[ng].speed_ratio],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assemble::{assemble, System};
    use crate::model::Table;
    use nalgebra::Vector3;

    fn shipped(path: &str) -> String {
        std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path))
            .unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    /// `examples/spur_pair.gear` with its mesh's `stiffness = 3e8 N/m` line replaced, and
    /// `extra` added to the mesh.
    fn spur_pair(stiffness: &str, extra: &str) -> String {
        shipped("examples/spur_pair.gear").replace(
            "  stiffness = 3e8 N/m\n",
            &format!("  stiffness = {stiffness}\n{extra}\n"),
        )
    }

    /// Check, add `tables`, lower and assemble.
    fn system_with(src: &str, tables: &[(&str, Table)]) -> System {
        let mut model = crate::compile(src).unwrap_or_else(|d| panic!("{d:?}"));
        for (name, t) in tables {
            model.tables.insert(name.to_string(), t.clone());
        }
        let graph = crate::lower::lower(&model).unwrap_or_else(|d| panic!("{d:?}"));
        assemble(&graph, None).unwrap_or_else(|d| panic!("{d:?}"))
    }

    fn system(src: &str) -> System {
        system_with(src, &[])
    }

    fn dynamics(me: &MeshElement) -> &MeshDynamics {
        me.law.as_ref().unwrap_or_else(|d| panic!("{}", d.message))
    }

    /// The mean over one mesh cycle of `k(theta)` by the midpoint rule on `n` points.
    fn cycle_mean(k: &Stiffness, n: usize) -> f64 {
        (0..n)
            .map(|i| k.value(2.0 * PI * (i as f64 + 0.5) / n as f64))
            .sum::<f64>()
            / n as f64
    }

    /// The mean stiffness the linear analyses assemble into K (`k_mean`, the system mesh's
    /// `k`, and the tilt part's means) is the cycle mean of the law the time response
    /// integrates, for every stiffness model of the schema. The reference is the midpoint
    /// rule over 2^16 points of the law itself: exact up to the round-off of the sum
    /// (some 1e-12 of it over 2^16 terms) for the constants and the trigonometric series
    /// (their harmonics integrate to zero on a uniform grid), within the grid's
    /// resolution (1 / 2^16 of max - min) for the rectangular wave, and within the
    /// midpoint rule's O(1/n^2) for the piecewise-linear tables.
    #[test]
    fn the_law_mean_over_a_cycle_is_the_assembled_mean_stiffness() {
        const N: usize = 1 << 16;
        let table = Table {
            x: vec![0.0, 0.3, 0.55, 0.8],
            y: vec![2.5e8, 3.5e8, 3.0e8, 2.0e8],
        };
        let cases: [(&str, &str, f64); 10] = [
            ("constant (a number)", "3e8 N/m", 1e-10),
            ("constant", "constant(k = 3.2e8 N/m)", 1e-10),
            (
                "harmonic",
                "harmonic(mean = 3e8 N/m, amplitude = 0.2, amplitudes = [0.05, 0.01], phases = [0.3 rad, 1 rad, 2 rad])",
                1e-10,
            ),
            (
                "fourier",
                "fourier(mean = 3e8 N/m, a = [2e7 N/m, 5e6 N/m], b = [1e7 N/m])",
                1e-10,
            ),
            (
                "rectangular from geometry",
                "rectangular(max = 4e8 N/m, min = 2.5e8 N/m)",
                2.0 / N as f64,
            ),
            (
                "rectangular given",
                "rectangular(max = 4e8 N/m, min = 2.5e8 N/m, contact_ratio = 1.4)",
                2.0 / N as f64,
            ),
            (
                "rectangular max = min",
                "rectangular(max = 3e8 N/m, min = 3e8 N/m)",
                1e-10,
            ),
            ("iso6336", "iso6336()", 1e-10),
            ("iso6336 fluctuating", "iso6336(fluctuation = 0.1)", 1e-10),
            ("table", "table(file = \"k.csv\")", 1e-8),
        ];
        let mut checked = Vec::new();
        for (what, stiffness, tol) in cases {
            let sys = system_with(&spur_pair(stiffness, ""), &[("k.csv", table.clone())]);
            let me = &sys.graph.meshes[0];
            let k = &dynamics(me).law.stiffness;
            let numeric = cycle_mean(k, N);
            assert!(
                (numeric - me.k_mean).abs() <= tol * me.k_mean,
                "{what}: cycle mean {numeric:e} vs k_mean {:e}",
                me.k_mean
            );
            assert!(
                (k.mean() - me.k_mean).abs() <= 1e-15 * me.k_mean,
                "{what}: {:e} vs {:e}",
                k.mean(),
                me.k_mean
            );
            assert_eq!(sys.meshes[0].k, me.k_mean, "{what}");
            checked.push(what);
        }
        // Paper 003's analytic helical mesh: the line part, and the cross and tilt parts of
        // its 2x2 law against the means assembled with the tilt coupling.
        let sys = system(&shipped("models/helical_pair.gear"));
        let me = &sys.graph.meshes[0];
        let law = &dynamics(me).law;
        let numeric = cycle_mean(&law.stiffness, N);
        assert!(
            (numeric - me.k_mean).abs() <= 1e-8 * me.k_mean,
            "helical_analytic: {numeric:e} vs {:e}",
            me.k_mean
        );
        let (tilt, st) = (
            law.tilt.as_ref().unwrap(),
            sys.meshes[0].tilt.as_ref().unwrap(),
        );
        for (what, part, mean) in [
            ("cross", &tilt.cross, st.k_cross),
            ("tilt", &tilt.tilt, st.k_tilt),
        ] {
            let numeric = cycle_mean(part, N);
            assert!(
                (numeric - mean).abs() <= 1e-8 * mean.abs(),
                "helical_analytic {what}: {numeric:e} vs {mean:e}"
            );
        }
        checked.push("helical_analytic");
        // Every stiffness model of the schema is covered.
        for m in crate::schema::MESH_STIFFNESS.iter().map(|c| c.name) {
            assert!(
                checked.iter().any(|c| c.starts_with(m)),
                "stiffness model `{m}` has no case"
            );
        }
    }

    /// Two lumped gears (no positions): the torsional pair the friction and phase tests use.
    const UNPLACED: &str = r#"
model m { dofs = torsional }
node a {}
node b {}
gear g1 { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  polar_inertia = 1e-3 kg*m^2 }
gear g2 { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  polar_inertia = 4e-3 kg*m^2 }
mesh m1 { pinion = g1  gear = g2  stiffness = 3e8 N/m  MESH }
"#;

    /// `phase = auto` is resolved in lowering: the tooth-passing offset `frac(z gamma / 2 pi)`
    /// of the distribution angle on the gear's teeth (z = 40, gamma = 100 deg: 11.111...
    /// cycles, phase 0.111... of a cycle); no angle is phase 0; a given phase is kept.
    #[test]
    fn auto_phase_is_resolved_in_lowering() {
        let phase = |mesh: &str| {
            let sys = system(&UNPLACED.replace("MESH", mesh));
            dynamics(&sys.graph.meshes[0]).law.phase
        };
        let want = 2.0 * PI * (40.0 * 100f64.to_radians() / (2.0 * PI)).fract();
        assert!((phase("angle = 100 deg") - want).abs() < 1e-12);
        assert_eq!(phase(""), 0.0);
        assert_eq!(phase("angle = 100 deg  phase = 0.5 rad"), 0.5);
    }

    /// Spur pair m = 2 mm, z = 20/40, alpha = 20 deg, standard centre distance.
    /// By hand: r_b1 = 20 cos 20 = 18.7939 mm, r_a1 = 22 mm, p_b = 2 pi r_b1 / 20 =
    /// 5.904263 mm, eps = 1.635186 (ISO 21771 formula, also the lowering's worked example),
    /// recess length sqrt(r_a1^2 - r_b1^2) - r_b1 tan 20 = 4.595991 mm, so the contact
    /// passes the pitch point at 1.635186 - 4.595991 / 5.904263 = 0.856767 of the cycle
    /// (paper 001 eqs. 8-9). The friction force on the driving pinion points away from the
    /// pitch point (towards its tip in the recess; e.g. Niemann-Winter, or any gear text:
    /// on the driver, the sliding velocity points towards the pitch line): with
    /// `eta = +1` the force on the pinion is `-mu F s`, so `s . rho < 0`, `rho` the radial
    /// direction from the pinion centre to the pitch point. The moment of a unit friction
    /// force at the pitch point about the pinion axis is `r_p sin alpha = 6.840403 mm`.
    /// At the opposite speed the sliding reverses and so does the direction.
    #[test]
    fn spur_friction_geometry_by_hand() {
        let sys = system(&spur_pair("3e8 N/m", "  friction = 0.08"));
        let me = &sys.graph.meshes[0];
        let mf = dynamics(me).friction.as_ref().unwrap();
        let f = mf.at_speed(sys.speed);
        assert_eq!(f.coefficient, 0.08);
        assert!(
            (f.pitch_fraction - 0.8567668118838825).abs() < 1e-9,
            "{}",
            f.pitch_fraction
        );
        assert_eq!(f.sliding_sign(0.5 * 2.0 * PI), -1.0);
        assert_eq!(f.sliding_sign(0.9 * 2.0 * PI), 1.0);
        // Pinion node DOFs (node frame = global here: axis z).
        let g = &sys.graph;
        let np = me.nodes[0];
        let dof = |d: usize| g.dofs.index(np, d).unwrap();
        let d = f.direction.to_dense(sys.n());
        let c = me.contact.unwrap();
        let p = g.nodes[np].position;
        let rho = [c[0] - p[0], c[1] - p[1]];
        let rn = (rho[0] * rho[0] + rho[1] * rho[1]).sqrt();
        let s_rho = (d[dof(0)] * rho[0] + d[dof(1)] * rho[1]) / rn;
        assert!(
            s_rho < 0.0,
            "friction on the pinion in the recess must point to its tip"
        );
        // Unit vector perpendicular to the line of action.
        let n = me.line_of_action.unwrap();
        let (sx, sy) = (d[dof(0)], d[dof(1)]);
        assert!((sx * sx + sy * sy - 1.0).abs() < 1e-12);
        assert!((sx * n[0] + sy * n[1]).abs() < 1e-12);
        let arm = d[dof(5)].abs();
        assert!((arm - 0.006840402866513375).abs() < 1e-12, "{arm}");
        let back = mf.at_speed(-sys.speed).direction.to_dense(sys.n());
        assert_eq!(back, -d);
    }

    /// Paper 001, eq. 7, for its own frame (the model's: x along the face-gear axis, y
    /// along the pinion axis, z tangential) with alpha_n = 20 deg, beta = 15 deg: the line
    /// of action is (a5, a3, a4) = (0.342020, 0.243210, 0.907673) and the friction
    /// direction (a6, -a1, -a2) = (0.939693, -0.088521, -0.330366), up to the sign of
    /// each (the model's hand and sense of rotation choose those; the friction's is set by
    /// the sliding kinematics). The pinion's translational parts of `H` and of the
    /// friction vector are compared component by component in magnitude, and `s . n = 0`.
    #[test]
    fn helical_face_gear_friction_matches_paper_001_eq_7() {
        let sys = system(&shipped("models/helical_face_gear.gear"));
        let me = &sys.graph.meshes[0];
        let f = dynamics(me).friction.as_ref().unwrap().at_speed(sys.speed);
        let g = &sys.graph;
        let np = g.node_index("pinion_center").unwrap();
        let nk = g.dofs.kept.len();
        // Pinion node frame: z along its axis (global y); take the global components.
        let frame = g.nodes[np].frame;
        let d = f.direction.to_dense(sys.n());
        let local = |v: &nalgebra::DVector<f64>| {
            let mut l = Vector3::zeros();
            for (j, &k) in g.dofs.kept.iter().enumerate() {
                if k < 3 {
                    l[k] = v[np * nk + j];
                }
            }
            frame * l
        };
        let s = local(&d);
        let h = local(&nalgebra::DVector::from_column_slice(&sys.meshes[0].h));
        let close =
            |got: f64, want: f64| assert!((got.abs() - want).abs() < 1e-9, "{got} vs {want}");
        close(h.x, 0.3420201433256687);
        close(h.y, 0.24321034680169396);
        close(h.z, 0.9076733711903687);
        close(s.x, 0.9396926207859084);
        close(s.y, 0.08852132690137686);
        close(s.z, 0.33036608954935215);
        assert!(s.dot(&h).abs() < 1e-12);
        // Signs: eq. 7 with eq. 8's eta puts the friction on the pinion (-a6 eta f F along
        // x) towards the pinion's axis in the recess, against the sliding kinematics (on
        // the driver, friction points away from the pitch point; see the spur test). The
        // friction here follows the kinematics, so its direction is eq. 7's reversed:
        // s ~ -(a6, -a1, -a2) when n ~ (a5, a3, a4).
        assert!(s.x * h.x < 0.0 && s.y * h.y > 0.0 && s.z * h.z > 0.0);
    }

    /// Friction on gears without positions has no sliding direction: the law keeps the
    /// diagnostic (E1004) for the time response, and the linear analyses still lower.
    #[test]
    fn friction_on_unplaced_gears_is_kept_as_a_diagnostic() {
        let src = UNPLACED.replace("MESH", "friction = 0.05");
        let sys = system(&src);
        let d = sys.graph.meshes[0].law.as_ref().unwrap_err();
        assert_eq!(d.code, codes::UNSUPPORTED);
        assert!(d.message.contains("placed in space"), "{}", d.message);
    }

    /// A stiffness table that is not a periodic table (its cycle fractions do not increase)
    /// still has a mean for the linear analyses; its law is the diagnostic simulate reports.
    #[test]
    fn a_table_that_is_not_periodic_is_kept_as_a_diagnostic() {
        let table = Table {
            x: vec![0.0, 0.5, 0.5],
            y: vec![2.5e8, 3.5e8, 3.0e8],
        };
        let src = spur_pair("table(file = \"k.csv\")", "");
        let sys = system_with(&src, &[("k.csv", table.clone())]);
        let me = &sys.graph.meshes[0];
        assert_eq!(me.k_mean, table.periodic_mean());
        assert_eq!(sys.meshes[0].k, me.k_mean);
        let d = me.law.as_ref().unwrap_err();
        assert_eq!(d.code, codes::UNSUPPORTED);
        assert!(d.message.contains("stiffness table"), "{}", d.message);
    }
}
