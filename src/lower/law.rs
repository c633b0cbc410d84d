//! The time-response law of each mesh, built once in lowering from the mesh item: the
//! `dynamics` stiffness model (tables resolved from the model's tables, `helical_analytic`
//! from the sampled [`HelicalParts`]), the transmission error, the resolved phase (`auto`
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

use nalgebra::Vector3;

use super::clearance::projection;
use super::{HelicalParts, Lowerer, MeshElement};
use crate::diagnostics::{codes, Diagnostic};
use crate::dynamics::{
    Coupling, DampingMode, Friction, MeshLaw, PeriodicTable, Stiffness, TiltStiffness,
    TransmissionError,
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

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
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

fn arg(args: &Args, k: &str) -> Option<f64> {
    args.get(k).and_then(Checked::si)
}

fn list(args: &Args, k: &str) -> Vec<f64> {
    match args.get(k).map(|c| &c.value) {
        Some(Value::List(l)) => l.iter().filter_map(Checked::si).collect(),
        _ => Vec::new(),
    }
}

/// The model's table named by `file = ...`, as a periodic table.
fn table(model: &Model, args: &Args) -> Option<PeriodicTable> {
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

/// The drive-side stiffness model of mesh `me` from its item (missing means fall back to
/// the lowering's `k_mean`, which the lowering derived from the same arguments).
fn stiffness(model: &Model, it: &ModelItem, me: &MeshElement) -> Result<Stiffness, Diagnostic> {
    let k_mean = me.k_mean;
    let (name, args) = match it.get("stiffness").map(|c| &c.value) {
        Some(Value::Num(x)) => return Ok(Stiffness::Constant(x.si)),
        Some(Value::Call { name, args }) => (name.as_str(), args),
        _ => return Ok(Stiffness::Constant(k_mean)),
    };
    Ok(match name {
        "constant" => Stiffness::Constant(arg(args, "k").unwrap_or(k_mean)),
        "harmonic" => {
            let mut a = list(args, "amplitudes");
            if let Some(a1) = arg(args, "amplitude") {
                a.insert(0, a1);
            }
            Stiffness::Harmonic {
                mean: arg(args, "mean").unwrap_or(k_mean),
                amplitudes: a,
                phases: list(args, "phases"),
            }
        }
        "fourier" => Stiffness::Fourier {
            k0: arg(args, "mean").unwrap_or(k_mean),
            a: list(args, "a"),
            b: list(args, "b"),
        },
        "rectangular" => {
            let (max, min) = (
                arg(args, "max").unwrap_or(k_mean),
                arg(args, "min").unwrap_or(k_mean),
            );
            // The contact ratio the lowering used for the mean (given or from geometry),
            // clamped to [1, 2] as the mean was. It is not rebuilt from the mean: with
            // `max = min` that is 0 / 0, and the wave is constant whatever its contact ratio.
            let eps = arg(args, "contact_ratio")
                .or(me.contact_ratio)
                .map(|e| 1.0 + (e - 1.0).clamp(0.0, 1.0))
                .filter(|e| e.is_finite())
                .unwrap_or(1.0);
            Stiffness::Rectangular {
                max,
                min,
                contact_ratio: eps,
            }
        }
        "iso6336" => Stiffness::Iso6336 {
            mean: k_mean,
            fluctuation: arg(args, "fluctuation").unwrap_or(0.0),
        },
        "table" => table(model, args).map(Stiffness::Table).ok_or_else(|| {
            Diagnostic::error(
                codes::UNSUPPORTED,
                format!("mesh `{}`: its stiffness table was not loaded", me.name),
            )
            .primary(me.span, "in this mesh")
        })?,
        // Paper 003's analytic helical model: k_l(u) sampled over one cycle (its moment and
        // tilt parts are the law's tilt part).
        "helical_analytic" => helical_table(me.helical.as_ref(), |hp| &hp.k_l, 1.0).ok_or_else(
            || {
                Diagnostic::error(
                    codes::ELEMENT,
                    format!(
                        "mesh `{}`: its analytic helical stiffness has no samples",
                        me.name
                    ),
                )
                .primary(me.span, "in this mesh")
            },
        )?,
        _ => Stiffness::Constant(k_mean),
    })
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
    ) -> Result<MeshDynamics, Diagnostic> {
        let model = self.model;
        let phase = match it.get("phase").map(|c| &c.value) {
            Some(Value::Num(p)) => p.si,
            _ => auto_phase(model, it),
        };
        let mut law = MeshLaw::new(0.0, stiffness(model, it, me)?)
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
    fn friction(&self, it: &ModelItem, me: &MeshElement, mu: f64) -> Result<MeshFriction, Diagnostic> {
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
        let sigma = if pinion.map(|p| p.kind.as_str()) == Some("internal") {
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
        let alpha_n = it.si("pressure_angle").unwrap_or(20f64.to_radians());
        let beta = it.si("helix_angle").unwrap_or(0.0);
        let alpha_t = (alpha_n.tan() / beta.cos()).atan();
        let geometry = pinion.map(|p| {
            let ha = pitem.and_then(|i| i.si("addendum")).unwrap_or(1.0);
            let x = pitem.and_then(|i| i.si("profile_shift")).unwrap_or(0.0);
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
                Friction::from_pinion_geometry(mu, direction, None, ra, rb, pb, eps, alpha_t)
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
