//! Steady-state frequency response (`gear response`, `type = response` blocks): the linear
//! harmonic response at each reference speed `Omega`, by complex solves of
//!
//! `(K - w^2 M + i w (C + Omega G)) X = F`
//!
//! for each excitation frequency `w` at that speed, `x(t) = Re(X e^{i w t})`. The
//! excitations, each summed into the right-hand side of its frequency:
//! - an unbalance `m e` at a node turning at `w_s`: `m e w_s^2 (cos, sin)(w t + phase)`
//!   on `x, y` with the whirl `w = w_s` signed about the node's axis (order 1 of its
//!   shaft), or in a carrier-frame model `w = w_s - w_c`, its speed relative to the
//!   carrier (`ElementGraph::unbalance_whirl`; the convention of the time response's
//!   loads);
//! - a harmonic torque: its amplitude at its frequency, or its order of its node's speed;
//! - a harmonic force (`force` item): the same, along its direction on the node's
//!   translations;
//! - each mesh's static transmission error `e(theta)`, `theta = w_m t + phase`, in
//!   harmonics `j = 1 .. harmonics` at `j w_m` (orders `j z` of the pinion), from a
//!   256-point DFT of `e` over one mesh cycle (exact for harmonic and Fourier errors up
//!   to round-off): the mesh force `k (H.q - e) + c (H.q' - e')` at the mean mesh
//!   stiffness puts `E_j ((k + i w c) H + k_x G)` on the right-hand side.
//!
//! `K` has every mesh at its mean stiffness (the linearised system of `modes`). A mesh's
//! DTE is `H.X - E`. A frequency of zero (the reference shaft at rest) is no harmonic:
//! the speed has no harmonics of the speed-proportional excitations. A free rigid-body
//! motion is harmless at `w > 0` (the mass holds it, the response is its harmonic
//! motion); a torque harmonic of frequency zero is not accepted by the checker.
//!
//! Structure: `K`, `M`, `C`, `G` are sparse; their union pattern is factorised
//! symbolically once (faer's sparse LU) and numerically once per frequency; every
//! excitation of one frequency shares that factorisation (one right-hand side, summed).
//! Every per-speed matrix access goes through [`linear_matrices_at`].

use crate::assemble::{SparseMat, System};
use crate::diagnostics::{codes, Diagnostic};
use crate::probe::{Quantity, Reading};
use faer::c64;
use serde::Serialize;
use std::f64::consts::PI;

/// Points of the DFT of a transmission error over one mesh cycle.
const ERROR_SAMPLES: usize = 256;

/// The linear system at one reference speed: `K`, `M`, `C` and `speed G`.
pub(crate) struct LinearMatrices {
    pub k: SparseMat,
    pub m: SparseMat,
    pub c: SparseMat,
    pub g: SparseMat,
}

/// The linear matrices of `sys` at reference speed `speed` (rad/s), and `probes` read at
/// that speed. The one place the response reads the system per speed (speed-dependent
/// bearing coefficients go here: a table bearing's probes are its rows at `speed` when
/// `reread`). `System::at_speed` gives the stiffness with a rotating carrier's
/// centripetal term at `speed` (the carrier frame, `assemble::carrier_frame`).
pub(crate) fn linear_matrices_at<'a>(
    sys: &System,
    speed: f64,
    probes: &'a [Quantity],
    reread: bool,
) -> (LinearMatrices, std::borrow::Cow<'a, [Quantity]>) {
    let at = sys.at_speed(speed);
    let probes = if reread {
        std::borrow::Cow::Owned(crate::probe::bearings_at(&at, probes))
    } else {
        std::borrow::Cow::Borrowed(probes)
    };
    let mats = LinearMatrices {
        g: at.g_sparse(),
        k: at.sparse.k,
        m: at.sparse.m,
        c: at.sparse.c,
    };
    (mats, probes)
}

/// What excites the model at one frequency: the summed right-hand side and the
/// transmission error of each mesh at that frequency.
struct Excitation {
    /// rad/s.
    frequency: f64,
    /// Order of the reference shaft (`None` at rest).
    order: Option<f64>,
    rhs: Vec<c64>,
    mesh_error: Vec<c64>,
}

/// One harmonic of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonic {
    pub order: Option<f64>,
    pub frequency_hz: f64,
    pub amplitude: f64,
    pub phase_deg: f64,
    /// The amplitude's key: `amplitude_m`, `amplitude_rad`, `amplitude_n`, `amplitude_dte_m`.
    pub key: &'static str,
}

impl Serialize for Harmonic {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(4))?;
        m.serialize_entry("order", &self.order)?;
        m.serialize_entry("frequency_hz", &self.frequency_hz)?;
        m.serialize_entry(self.key, &self.amplitude)?;
        m.serialize_entry("phase_deg", &self.phase_deg)?;
        m.end()
    }
}

/// A probed quantity at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeResponse {
    pub name: String,
    pub dof: String,
    pub harmonics: Vec<Harmonic>,
}

/// A mesh's DTE at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshResponse {
    pub name: String,
    pub harmonics: Vec<Harmonic>,
}

/// The response at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedResponse {
    pub speed_rpm: f64,
    pub probes: Vec<ProbeResponse>,
    pub meshes: Vec<MeshResponse>,
}

/// The response over the speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseResult {
    pub speeds: Vec<SpeedResponse>,
    /// Units of the probed quantities, in `probes` order (for the text and plots).
    #[serde(skip)]
    pub units: Vec<&'static str>,
}

/// Settings of one run, resolved.
pub(crate) struct ResponseRun<'a> {
    /// Reference speeds (rad/s).
    pub speeds: &'a [f64],
    pub probes: &'a [Quantity],
    /// Transmission-error harmonics per mesh.
    pub harmonics: usize,
}

/// The frequency response of `sys` at every speed of `run`; `step` is called after each
/// speed (progress).
pub(crate) fn response(
    sys: &System,
    run: &ResponseRun,
    step: &mut dyn FnMut(),
) -> Result<ResponseResult, Vec<Diagnostic>> {
    let errors = mesh_error_harmonics(sys, run.harmonics);
    if !has_excitation(sys, &errors) {
        return Err(vec![Diagnostic::error(
            codes::NO_EXCITATION,
            "nothing excites the model: it has no unbalance, no harmonic torque or force and no mesh transmission error",
        )
        .help("add an `unbalance`, a `torque` or `force` with an `amplitude`, or a mesh `error`")]);
    }
    let mut solver = Solver::new(sys)?;
    let mut speeds = Vec::with_capacity(run.speeds.len());
    // A bearing with coefficient tables reacts with its coefficients at each speed.
    let reread = sys.is_speed_dependent() && run.probes.iter().any(|p| p.bearing);
    for &speed in run.speeds {
        let (mats, probes) = linear_matrices_at(sys, speed, run.probes, reread);
        let excitations = excitations_at(sys, speed, &errors);
        let mut solved = Vec::with_capacity(excitations.len());
        for x in &excitations {
            let q = solver
                .solve(&mats, x.frequency, &x.rhs)
                .map_err(|why| vec![singular(speed, x.frequency, &why)])?;
            solved.push(q);
        }
        speeds.push(speed_response(sys, &probes, speed, &excitations, &solved));
        step();
    }
    Ok(ResponseResult {
        speeds,
        units: run.probes.iter().map(|p| p.unit).collect(),
    })
}

impl ResponseResult {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Per speed, every probed quantity's and mesh's harmonics: amplitude and phase.
    pub fn render(&self) -> String {
        use crate::render::number;
        let mut s = String::from("steady-state frequency response\n");
        let row = |s: &mut String, label: &str, unit: &str, h: &Harmonic| {
            s.push_str(&format!(
                "  {:<24} {:>10} {:>12} {:>14} {:<4} {:>9}\n",
                label,
                h.order.map_or("-".to_string(), number),
                number(h.frequency_hz),
                number(h.amplitude),
                unit,
                number(h.phase_deg)
            ));
        };
        for sp in &self.speeds {
            s.push_str(&format!("at {} rpm\n", number(sp.speed_rpm)));
            s.push_str(&format!(
                "  {:<24} {:>10} {:>12} {:>14} {:<4} {:>9}\n",
                "quantity", "order", "freq Hz", "amplitude", "unit", "phase deg"
            ));
            for (p, unit) in sp.probes.iter().zip(&self.units) {
                let label = probe_label(&p.name, &p.dof);
                for h in &p.harmonics {
                    row(&mut s, &label, unit, h);
                }
            }
            for m in &sp.meshes {
                let label = format!("{} DTE", m.name);
                for h in &m.harmonics {
                    row(&mut s, &label, "m", h);
                }
            }
        }
        s
    }

    /// One row per speed and excitation frequency: the amplitude and phase of every
    /// probed quantity and every mesh's DTE.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("speed_rpm,order,frequency_hz");
        if let Some(first) = self.speeds.first() {
            for p in &first.probes {
                let l = probe_label(&p.name, &p.dof);
                let key = p.harmonics.first().map_or("amplitude", |h| h.key);
                s.push_str(&format!(",{l}_{key},{l}_phase_deg"));
            }
            for m in &first.meshes {
                s.push_str(&format!(",{0}_amplitude_dte_m,{0}_phase_deg", m.name));
            }
        }
        s.push('\n');
        for sp in &self.speeds {
            let count = sp
                .meshes
                .first()
                .map(|m| m.harmonics.len())
                .or_else(|| sp.probes.first().map(|p| p.harmonics.len()))
                .unwrap_or(0);
            for k in 0..count {
                let lead = sp
                    .meshes
                    .first()
                    .map(|m| &m.harmonics[k])
                    .or_else(|| sp.probes.first().map(|p| &p.harmonics[k]));
                let Some(lead) = lead else { continue };
                s.push_str(&format!(
                    "{:e},{},{:e}",
                    sp.speed_rpm,
                    lead.order.map_or(String::new(), |o| format!("{o:e}")),
                    lead.frequency_hz
                ));
                let all = sp
                    .probes
                    .iter()
                    .map(|p| &p.harmonics[k])
                    .chain(sp.meshes.iter().map(|m| &m.harmonics[k]));
                for h in all {
                    s.push_str(&format!(",{:e},{:e}", h.amplitude, h.phase_deg));
                }
                s.push('\n');
            }
        }
        s
    }
}

/// `NODE.DOF`, `BEARING.fx`, `MESH.dte`: a probe's name with its component, once.
pub(crate) fn probe_label(name: &str, dof: &str) -> String {
    if name.ends_with(&format!(".{dof}")) {
        name.to_string()
    } else {
        format!("{name}.{dof}")
    }
}

fn singular(speed: f64, w: f64, why: &str) -> Diagnostic {
    Diagnostic::error(
        codes::SINGULAR_RESPONSE,
        format!(
            "the dynamic stiffness K - w^2 M + i w (C + Omega G) at {} rpm cannot be solved at {} Hz ({why}): an undamped natural frequency coincides with the excitation",
            crate::render::number(speed * 60.0 / (2.0 * PI)),
            crate::render::number(w / (2.0 * PI))
        ),
    )
    .help("give the model damping (bearing `cx`, `cy`, mesh `damping`), or leave out this speed")
}

fn has_excitation(sys: &System, errors: &[Vec<c64>]) -> bool {
    let g = &sys.graph;
    g.unbalances.iter().any(|u| u.amount != 0.0)
        || g.torques.iter().any(|t| t.harmonic.amplitude != 0.0)
        || g.forces.iter().any(|f| f.harmonic.amplitude != 0.0)
        || errors.iter().flatten().any(|e| e.norm() > 0.0)
}

/// The complex harmonics `E_j`, `j = 1 ..= count`, of every mesh's transmission error in
/// its mesh angle with its phase applied (`e = sum Re(E_j e^{i j w_m t})`).
fn mesh_error_harmonics(sys: &System, count: usize) -> Vec<Vec<c64>> {
    sys.graph
        .meshes
        .iter()
        .map(|me| {
            let Ok(d) = &me.law else {
                return Vec::new();
            };
            let law = &d.law;
            let n = ERROR_SAMPLES;
            let samples: Vec<f64> = (0..n)
                .map(|k| law.error.eval(2.0 * PI * k as f64 / n as f64, 0.0).0)
                .collect();
            let harmonics: Vec<c64> = (1..=count.min(n / 2 - 1))
                .map(|j| {
                    let mut acc = c64::new(0.0, 0.0);
                    for (k, e) in samples.iter().enumerate() {
                        let a = -2.0 * PI * (j * k) as f64 / n as f64;
                        acc += c64::new(e * a.cos(), e * a.sin());
                    }
                    let shift = j as f64 * law.phase;
                    acc * (2.0 / n as f64) * c64::new(shift.cos(), shift.sin())
                })
                .collect();
            // The DFT's round-off (1e-16 of the error) is no harmonic: a pure cosine
            // error excites its own order only.
            let largest = harmonics.iter().map(|e| e.norm()).fold(0.0, f64::max);
            harmonics
                .into_iter()
                .map(|e| {
                    if e.norm() <= 1e-12 * largest {
                        c64::new(0.0, 0.0)
                    } else {
                        e
                    }
                })
                .collect()
        })
        .collect()
}

/// Every excitation at reference speed `speed`, one per distinct frequency (zero
/// frequencies left out), in increasing frequency.
fn excitations_at(sys: &System, speed: f64, errors: &[Vec<c64>]) -> Vec<Excitation> {
    let g = &sys.graph;
    let n = sys.n();
    let mut out: Vec<Excitation> = Vec::new();
    let order = |w: f64| (speed != 0.0).then(|| w / speed.abs());
    let add = |out: &mut Vec<Excitation>, w: f64, f: &mut dyn FnMut(&mut Excitation)| {
        if !(w > 0.0 && w.is_finite()) {
            return;
        }
        let i = match out
            .iter()
            .position(|x| (x.frequency - w).abs() <= 1e-12 * w)
        {
            Some(i) => i,
            None => {
                out.push(Excitation {
                    frequency: w,
                    order: order(w),
                    rhs: vec![c64::new(0.0, 0.0); n],
                    mesh_error: vec![c64::new(0.0, 0.0); g.meshes.len()],
                });
                out.len() - 1
            }
        };
        f(&mut out[i]);
    };
    for u in &g.unbalances {
        let (Some(x), Some(y)) = (g.dofs.index(u.node, 0), g.dofs.index(u.node, 1)) else {
            continue;
        };
        // `f (cos, sin)(w t + phase)`, `w` signed: at the frequency `|w|` the phasors
        // `f e^{i s phase}` on x and `-i s` times it on y, `s` the whirl's sign.
        let (f, whirl) = g.unbalance_whirl(u, speed);
        let s = if whirl < 0.0 { -1.0 } else { 1.0 };
        let p = c64::new(u.phase.cos(), s * u.phase.sin()) * f;
        add(&mut out, whirl.abs(), &mut |x_: &mut Excitation| {
            x_.rhs[x] += p;
            x_.rhs[y] += p * c64::new(0.0, -s);
        });
    }
    // `amplitude cos(w t + phase)`: the phasor `amplitude e^{i phase}` at `w`.
    let phasor =
        |h: &crate::lower::HarmonicLoad| c64::new(h.phase.cos(), h.phase.sin()) * h.amplitude;
    for t in g.torques.iter().filter(|t| t.harmonic.amplitude != 0.0) {
        let Some(dof) = g.dofs.index(t.node, 5) else {
            continue;
        };
        let w = t.harmonic.frequency(g.nodes[t.node].speed_ratio * speed);
        let p = phasor(&t.harmonic);
        add(&mut out, w, &mut |x: &mut Excitation| x.rhs[dof] += p);
    }
    for fl in g.forces.iter().filter(|f| f.harmonic.amplitude != 0.0) {
        let Ok(parts) = fl.components(&g.dofs) else {
            continue;
        };
        let w = fl.harmonic.frequency(g.nodes[fl.node].speed_ratio * speed);
        let p = phasor(&fl.harmonic);
        add(&mut out, w, &mut |x: &mut Excitation| {
            for &(i, d) in &parts {
                x.rhs[i] += p * d;
            }
        });
    }
    for (i, (me, sm)) in g.meshes.iter().zip(&sys.meshes).enumerate() {
        let wm = me.mesh_frequency(speed);
        for (j, e) in errors[i].iter().enumerate() {
            if e.norm() == 0.0 {
                continue;
            }
            let w = (j + 1) as f64 * wm;
            add(&mut out, w, &mut |x: &mut Excitation| {
                x.mesh_error[i] += *e;
                let kc = c64::new(sm.k, w * sm.c) * *e;
                for (r, h) in x.rhs.iter_mut().zip(&sm.h) {
                    *r += kc * *h;
                }
                if let Some(t) = &sm.tilt {
                    for (r, gv) in x.rhs.iter_mut().zip(&t.g) {
                        *r += *e * (t.k_cross * gv);
                    }
                }
            });
        }
    }
    out.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    out
}

/// The probes' and meshes' harmonics at one speed from the solved responses.
fn speed_response(
    sys: &System,
    probes: &[Quantity],
    speed: f64,
    excitations: &[Excitation],
    solved: &[Vec<c64>],
) -> SpeedResponse {
    // An amplitude below 1e-12 of what its coefficients could give from the largest
    // response is round-off (a tilt of a symmetric rotor), reported as zero.
    let largest: Vec<f64> = solved
        .iter()
        .map(|q| q.iter().map(|v| v.norm()).fold(0.0, f64::max))
        .collect();
    let clean = |v: c64, scale: f64| {
        if v.norm() <= 1e-12 * scale {
            c64::new(0.0, 0.0)
        } else {
            v
        }
    };
    let harmonic = |x: &Excitation, v: c64, key: &'static str| Harmonic {
        order: x.order,
        frequency_hz: x.frequency / (2.0 * PI),
        amplitude: v.norm(),
        phase_deg: if v.norm() > 0.0 {
            v.im.atan2(v.re).to_degrees()
        } else {
            0.0
        },
        key,
    };
    let dte = |i: usize, x: &Excitation, q: &[c64]| -> c64 {
        let h = &sys.meshes[i].h;
        let u: c64 = h.iter().zip(q).map(|(a, b)| *b * *a).sum();
        u - x.mesh_error[i]
    };
    let probes = probes
        .iter()
        .map(|p| ProbeResponse {
            name: p.name.clone(),
            dof: p.dof.clone(),
            harmonics: excitations
                .iter()
                .zip(solved)
                .zip(&largest)
                .map(|((x, q), &big)| {
                    let v = match &p.reading {
                        Reading::Linear { q: a, v: b } => {
                            let disp: c64 = a.iter().map(|&(i, c)| q[i] * c).sum();
                            let vel: c64 = b.iter().map(|&(i, c)| q[i] * c).sum();
                            let scale = a.iter().map(|t| t.1.abs()).sum::<f64>()
                                + x.frequency * b.iter().map(|t| t.1.abs()).sum::<f64>();
                            clean(disp + vel * c64::new(0.0, x.frequency), scale * big)
                        }
                        Reading::MeshDte(i) => dte(*i, x, q),
                        Reading::MeshForce(i) => {
                            let m = &sys.meshes[*i];
                            dte(*i, x, q) * c64::new(m.k, x.frequency * m.c)
                        }
                    };
                    harmonic(x, v, amplitude_key(p.key_unit))
                })
                .collect(),
        })
        .collect();
    let meshes = sys
        .meshes
        .iter()
        .enumerate()
        .map(|(i, m)| MeshResponse {
            name: m.name.clone(),
            harmonics: excitations
                .iter()
                .zip(solved)
                .map(|(x, q)| harmonic(x, dte(i, x, q), "amplitude_dte_m"))
                .collect(),
        })
        .collect();
    SpeedResponse {
        speed_rpm: speed * 60.0 / (2.0 * PI),
        probes,
        meshes,
    }
}

fn amplitude_key(key_unit: &str) -> &'static str {
    match key_unit {
        "m" => "amplitude_m",
        "rad" => "amplitude_rad",
        "n" => "amplitude_n",
        _ => "amplitude_n_m",
    }
}

/// The sparse complex solver: the union pattern of `K`, `M`, `C`, `G` (symbolic LU once)
/// and, per frequency, the values `K - w^2 M + i w V` on it.
struct Solver {
    col_ptr: Vec<usize>,
    rows: Vec<usize>,
    symbolic: faer::sparse::linalg::solvers::SymbolicLu<usize>,
    values: Vec<c64>,
    n: usize,
}

impl Solver {
    fn new(sys: &System) -> Result<Solver, Vec<Diagnostic>> {
        let n = sys.n();
        let s = &sys.sparse;
        let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
        for a in [&s.k, &s.m, &s.c, &s.g_unit] {
            for (j, col) in cols.iter_mut().enumerate() {
                col.extend_from_slice(a.row_idx_of_col_raw(j));
            }
        }
        // The diagonal always (a DOF that only the mass holds still has a pivot).
        for (j, col) in cols.iter_mut().enumerate() {
            col.push(j);
            col.sort_unstable();
            col.dedup();
        }
        let mut col_ptr = vec![0usize; n + 1];
        let mut rows = Vec::new();
        for (j, col) in cols.iter().enumerate() {
            rows.extend_from_slice(col);
            col_ptr[j + 1] = rows.len();
        }
        let pattern =
            faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &rows);
        let symbolic =
            faer::sparse::linalg::solvers::SymbolicLu::try_new(pattern).map_err(|e| {
                vec![Diagnostic::error(
                    codes::SINGULAR_RESPONSE,
                    format!(
                        "the sparse factorisation of the dynamic stiffness cannot be set up: {e}"
                    ),
                )]
            })?;
        let values = vec![c64::new(0.0, 0.0); rows.len()];
        Ok(Solver {
            col_ptr,
            rows,
            symbolic,
            values,
            n,
        })
    }

    /// Adds `scale * a` into the values; `false` when `a` has an entry outside the
    /// pattern.
    fn add(&mut self, a: &SparseMat, scale: c64) -> bool {
        for j in 0..self.n {
            let (lo, hi) = (self.col_ptr[j], self.col_ptr[j + 1]);
            let pattern = &self.rows[lo..hi];
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                match pattern.binary_search(&i) {
                    Ok(p) => self.values[lo + p] += scale * v,
                    Err(_) => return false,
                }
            }
        }
        true
    }

    /// `X` of `(K - w^2 M + i w V) X = rhs`, or why there is none.
    fn solve(&mut self, mats: &LinearMatrices, w: f64, rhs: &[c64]) -> Result<Vec<c64>, String> {
        use faer::linalg::solvers::Solve;
        self.values.iter_mut().for_each(|v| *v = c64::new(0.0, 0.0));
        let in_pattern = self.add(&mats.k, c64::new(1.0, 0.0))
            & self.add(&mats.m, c64::new(-w * w, 0.0))
            & self.add(&mats.c, c64::new(0.0, w))
            & self.add(&mats.g, c64::new(0.0, w));
        if !in_pattern {
            return Err(
                "the matrices at this speed have entries outside the assembled pattern".into(),
            );
        }
        let pattern = faer::sparse::SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.rows,
        );
        let a = faer::sparse::SparseColMatRef::new(pattern, &self.values);
        let lu = faer::sparse::linalg::solvers::Lu::try_new_with_symbolic(self.symbolic.clone(), a)
            .map_err(|e| format!("{e:?}"))?;
        let mut x = faer::Mat::<c64>::from_fn(self.n, 1, |i, _| rhs[i]);
        lu.solve_in_place(x.as_mut());
        let out: Vec<c64> = (0..self.n).map(|i| x[(i, 0)]).collect();
        if out.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
            Ok(out)
        } else {
            Err("the solution is not finite".into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::ProbeName;

    /// A rigid disk of mass `m` on an isotropic bearing (`k`, `c`) with an unbalance
    /// `m e`, translations only: the Jeffcott rotor.
    const JEFFCOTT: &str = "
node a { }
disk d { at = a  mass = 10 kg  polar_inertia = 0.1 kg*m^2  diametral_inertia = 0.05 kg*m^2 }
bearing b { at = a  kx = 1e6 N/m  ky = 1e6 N/m  cx = 400 N*s/m  cy = 400 N*s/m }
unbalance u { at = d  amount = 1e-4 kg*m }
model j { dofs = [x, y]  reference = d  speed = 3000 rpm }
";

    fn system(text: &str) -> System {
        crate::assemble::compile_system(text).expect("test model compiles")
    }

    fn probes(sys: &System, names: &[&str]) -> Vec<Quantity> {
        let names: Vec<ProbeName> = names.iter().map(|n| ProbeName::flag(n)).collect();
        let t = crate::probe::resolve(&sys.graph, &names).expect("known probes");
        crate::probe::quantities(sys, &t)
    }

    fn rpm(v: f64) -> f64 {
        v * 2.0 * PI / 60.0
    }

    /// The Jeffcott rotor's unbalance response against the closed form
    /// `|X| = m e w^2 / sqrt((k - M w^2)^2 + (c w)^2)` (e.g. Genta, Dynamics of Rotating
    /// Systems, 2005, ch. 4), below, near and above the critical speed
    /// `sqrt(k / M) = 316.2 rad/s = 3020 rpm`; `y` lags `x` by 90 degrees (forward whirl).
    #[test]
    fn jeffcott_unbalance_response_is_the_closed_form() {
        let sys = system(JEFFCOTT);
        let p = probes(&sys, &["a"]);
        let speeds = [rpm(1000.0), rpm(2900.0), rpm(3020.0), rpm(6000.0)];
        let run = ResponseRun {
            speeds: &speeds,
            probes: &p,
            harmonics: 3,
        };
        let r = response(&sys, &run, &mut || {}).expect("solves");
        let (m, k, c, me) = (10.0, 1e6, 400.0, 1e-4);
        for (s, &w) in r.speeds.iter().zip(&speeds) {
            let exact = me * w * w / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
            let (x, y) = (&s.probes[0].harmonics[0], &s.probes[1].harmonics[0]);
            assert_eq!(x.order, Some(1.0));
            assert!(
                (x.amplitude - exact).abs() < 1e-9 * exact,
                "{} vs {exact}",
                x.amplitude
            );
            assert!((y.amplitude - exact).abs() < 1e-9 * exact);
            let lag = (x.phase_deg - y.phase_deg).rem_euclid(360.0);
            assert!((lag - 90.0).abs() < 1e-6, "y lags x by {lag} deg");
        }
    }

    /// A torsional gear pair with a harmonic transmission error `e` (the model of the
    /// library's front-page example): the DTE `H.q - e` is the relative response of a
    /// base-excited oscillator, `e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)` with `r` the mesh
    /// over the natural frequency `omega_n^2 = k (r_b1^2 / J_1 + r_b2^2 / J_2)`.
    #[test]
    fn mesh_transmission_error_is_the_base_excited_oscillator() {
        let sys = system(
            "
node a { }
node b { }
gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
mesh m { pinion = p  gear = w  stiffness = 3e8 N/m  damping = ratio(zeta = 0.1)  error = harmonic(amplitude = 5 um) }
model pair { dofs = torsional  reference = p  speed = 1000 rpm }
",
        );
        let (rb1, rb2) = (
            0.020 * 20f64.to_radians().cos(),
            0.040 * 20f64.to_radians().cos(),
        );
        let omega_n = (3e8 * (rb1 * rb1 / 1e-4 + rb2 * rb2 / 1.6e-3)).sqrt();
        let speeds = [rpm(1000.0), rpm(5000.0), rpm(9000.0), rpm(20000.0)];
        let run = ResponseRun {
            speeds: &speeds,
            probes: &[],
            harmonics: 3,
        };
        let r = response(&sys, &run, &mut || {}).expect("solves");
        for (s, &w) in r.speeds.iter().zip(&speeds) {
            let h = &s.meshes[0].harmonics;
            // One excitation frequency: the first harmonic of a pure cosine error.
            assert_eq!(h.len(), 1);
            assert_eq!(h[0].order, Some(20.0));
            let ratio = 20.0 * w / omega_n;
            let (r2, zr) = (ratio * ratio, 0.2 * ratio);
            let exact = 5e-6 * r2 / ((1.0 - r2).powi(2) + zr * zr).sqrt();
            assert!(
                (h[0].amplitude - exact).abs() < 1e-9 * exact,
                "{} vs {exact} at r = {ratio}",
                h[0].amplitude
            );
        }
    }

    /// `gear simulate` of the same linear model after its transient: the time response's
    /// steady amplitude (`sqrt(2)` times its RMS over whole revolutions) equals the
    /// frequency response to 1e-4 at the node, in `x` and `y`, and in the bearing force.
    /// Newmark at 400 points per revolution (its period error, `(w h)^2 / 12 = 2e-5`, is
    /// within the bound); 160 revolutions let the slowest mode (decay rate 20 /s) fall
    /// to 1e-8.
    #[test]
    fn simulate_after_its_transient_agrees_with_the_frequency_response() {
        let sys = system(JEFFCOTT);
        let p = probes(&sys, &["a", "b"]);
        let speed = rpm(3000.0);
        let run = ResponseRun {
            speeds: &[speed],
            probes: &p,
            harmonics: 3,
        };
        let fr = response(&sys, &run, &mut || {}).expect("solves");
        let dm = crate::simulate::dynamic_model(&sys, speed).expect("dynamic model");
        let opts = crate::simulate::SimulateOptions {
            cycles: 160,
            keep_cycles: 10,
            points_per_cycle: 400,
            ..Default::default()
        };
        let tr = crate::simulate::simulate_probed(&dm, None, &opts, &p).expect("runs");
        assert_eq!(tr.probes.len(), fr.speeds[0].probes.len());
        for (t, f) in tr.probes.iter().zip(&fr.speeds[0].probes) {
            let steady = t.rms * 2f64.sqrt();
            let a = f.harmonics[0].amplitude;
            assert!(
                (steady - a).abs() < 1e-4 * a,
                "{} {}: time response {steady}, frequency response {a}",
                t.name,
                t.dof
            );
        }
    }

    /// A mass on an isotropic bearing driven by a harmonic `force` of amplitude `F` along
    /// `[cos 30, sin 30, 0]`: each translation is a single-DOF oscillator, with the
    /// closed form `|X| = F d / sqrt((k - m w^2)^2 + (c w)^2)` and the phase lag
    /// `atan2(c w, k - m w^2)` behind the force (e.g. Thomson & Dahleh, Theory of
    /// Vibration with Applications, 1998, ch. 3). `order = 1`: the force turns with the
    /// disk's speed, so the speeds sweep the frequency through the resonance at 3020 rpm.
    const FORCED: &str = "
node a { }
disk d { at = a  mass = 10 kg  polar_inertia = 0.1 kg*m^2  diametral_inertia = 0.05 kg*m^2 }
bearing b { at = a  kx = 1e6 N/m  ky = 1e6 N/m  cx = 400 N*s/m  cy = 400 N*s/m }
force f { at = d  direction = [cos(30 deg), sin(30 deg), 0]  mean = 20 N  amplitude = 50 N  order = 1  phase = 10 deg }
model j { dofs = [x, y]  reference = d  speed = 3000 rpm }
";

    /// The force's share `d` on x and y, and the closed-form amplitude and phase (deg) of
    /// the steady response at `w`.
    fn forced_closed_form(w: f64, d: f64) -> (f64, f64) {
        let (m, k, c, f) = (10.0, 1e6, 400.0, 50.0);
        let amplitude = f * d / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
        let lag = (c * w).atan2(k - m * w * w).to_degrees();
        (amplitude, 10.0 - lag)
    }

    #[test]
    fn a_harmonic_force_on_a_mass_spring_damper_is_the_closed_form() {
        let sys = system(FORCED);
        let p = probes(&sys, &["a"]);
        let speeds = [rpm(1000.0), rpm(2900.0), rpm(3020.0), rpm(6000.0)];
        let run = ResponseRun {
            speeds: &speeds,
            probes: &p,
            harmonics: 3,
        };
        let r = response(&sys, &run, &mut || {}).expect("solves");
        let shares = [30f64.to_radians().cos(), 30f64.to_radians().sin()];
        for (s, &w) in r.speeds.iter().zip(&speeds) {
            for (probe, d) in s.probes.iter().zip(shares) {
                // One excitation: the force's harmonic at order 1 (its mean is static).
                assert_eq!(probe.harmonics.len(), 1);
                let h = &probe.harmonics[0];
                assert_eq!(h.order, Some(1.0));
                assert!((h.frequency_hz - w / (2.0 * PI)).abs() < 1e-12 * w);
                let (exact, phase) = forced_closed_form(w, d);
                assert!(
                    (h.amplitude - exact).abs() < 1e-9 * exact,
                    "{}: {} vs {exact}",
                    probe.dof,
                    h.amplitude
                );
                let dp = (h.phase_deg - phase + 180.0).rem_euclid(360.0) - 180.0;
                assert!(
                    dp.abs() < 1e-7,
                    "{}: phase {} vs {phase}",
                    probe.dof,
                    h.phase_deg
                );
            }
        }
        // The mean is the static load: `gear static` deflects the bearing by F_mean d / k.
        let st = crate::solve::static_::static_solve(&sys).expect("static");
        for (j, d) in shares.iter().enumerate() {
            let (got, want) = (st.nodes[0].translation_m[j], 20.0 * d / 1e6);
            assert!((got - want).abs() < 1e-12 * want, "{got} vs {want}");
        }
    }

    /// `gear simulate` of the forced oscillator after its transient: the steady amplitude
    /// about the static deflection (`sqrt(2)` times the RMS about the mean over whole
    /// revolutions) is the closed form to 1e-4, as the frequency response is
    /// (Newmark at 400 points per revolution, 160 revolutions: the transient's decay rate
    /// c / 2m = 20 /s leaves e^-64 of it at 3000 rpm).
    #[test]
    fn simulate_of_a_harmonic_force_reaches_the_closed_form() {
        let sys = system(FORCED);
        let p = probes(&sys, &["a"]);
        let speed = rpm(3000.0);
        let dm = crate::simulate::dynamic_model(&sys, speed).expect("dynamic model");
        let opts = crate::simulate::SimulateOptions {
            cycles: 160,
            keep_cycles: 10,
            points_per_cycle: 400,
            ..Default::default()
        };
        let tr = crate::simulate::simulate_probed(&dm, None, &opts, &p).expect("runs");
        let shares = [30f64.to_radians().cos(), 30f64.to_radians().sin()];
        for (t, d) in tr.probes.iter().zip(shares) {
            let (exact, _) = forced_closed_form(speed, d);
            // The RMS is about the mean (the static deflection): a / sqrt(2).
            let steady = t.rms * 2f64.sqrt();
            assert!(
                (steady - exact).abs() < 1e-4 * exact,
                "{}: time response {steady}, closed form {exact}",
                t.dof
            );
            let mean = 20.0 * d / 1e6;
            assert!(
                (t.mean - mean).abs() < 1e-4 * mean,
                "{}: mean {}",
                t.dof,
                t.mean
            );
        }
    }

    /// A bearing probe in the frequency response is the force the bearing transmits to its
    /// housing, `F = (K + i w C) X` (the rotor feels `-(K + i w C) X`), with the
    /// coefficients of its speed tables at each speed. A Jeffcott rotor on a bearing
    /// whose isotropic `k` and `c` are tables over the speed: at each speed the node's
    /// response is the closed form with the interpolated `k(W)`, `c(W)`, and the bearing's
    /// `fx` is `(k + i w c) X_x` by hand from the probed `X_x` (amplitude and phase).
    #[test]
    fn a_bearing_probe_is_its_reaction_with_the_coefficients_at_each_speed() {
        let sys = system(
            "
node a { }
disk d { at = a  mass = 10 kg  polar_inertia = 0.1 kg*m^2  diametral_inertia = 0.05 kg*m^2 }
bearing b {
  at = a
  kx = table(speed = [1000 rpm, 5000 rpm], value = [1e6 N/m, 3e6 N/m])
  ky = table(speed = [1000 rpm, 5000 rpm], value = [1e6 N/m, 3e6 N/m])
  cx = table(speed = [1000 rpm, 5000 rpm], value = [600 N*s/m, 200 N*s/m])
  cy = table(speed = [1000 rpm, 5000 rpm], value = [600 N*s/m, 200 N*s/m])
}
unbalance u { at = d  amount = 1e-4 kg*m }
model j { dofs = [x, y]  reference = d  speed = 3000 rpm }
",
        );
        assert!(sys.is_speed_dependent());
        let p = probes(&sys, &["a.x", "b"]);
        let rpms = [1000.0, 2500.0, 4000.0, 5000.0];
        let speeds = rpms.map(rpm);
        let run = ResponseRun {
            speeds: &speeds,
            probes: &p,
            harmonics: 3,
        };
        let r = response(&sys, &run, &mut || {}).expect("solves");
        let (m, me) = (10.0, 1e-4);
        for ((s, &w), n) in r.speeds.iter().zip(&speeds).zip(rpms) {
            let t = (n - 1000.0) / 4000.0;
            let (k, c) = (1e6 + t * 2e6, 600.0 - t * 400.0);
            let exact = me * w * w / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
            let x = &s.probes[0].harmonics[0];
            assert!(
                (x.amplitude - exact).abs() < 1e-9 * exact,
                "{n} rpm: {} vs {exact}",
                x.amplitude
            );
            let xc = c64::new(
                x.phase_deg.to_radians().cos(),
                x.phase_deg.to_radians().sin(),
            ) * x.amplitude;
            let f_hand = c64::new(k, w * c) * xc;
            let fx = s
                .probes
                .iter()
                .find(|q| q.name == "b" && q.dof == "fx")
                .expect("b fx");
            let h = &fx.harmonics[0];
            assert_eq!(h.key, "amplitude_n");
            assert!(
                (h.amplitude - f_hand.norm()).abs() < 1e-9 * f_hand.norm(),
                "{n} rpm: {} vs {}",
                h.amplitude,
                f_hand.norm()
            );
            let dp = (h.phase_deg - f_hand.im.atan2(f_hand.re).to_degrees() + 180.0)
                .rem_euclid(360.0)
                - 180.0;
            assert!(dp.abs() < 1e-7, "{n} rpm: phase off by {dp} deg");
        }
    }

    /// A planet's unbalance in the carrier frame (models/planetary_rotating_carrier.gear at
    /// 3000 rpm of the sun, by hand from its Willis kinematics): the planet spins at
    /// -1500 rpm (absolute), the carrier at 750 rpm, so the unbalance force `m e w_p^2` =
    /// 1e-4 kg m x (157.08 rad/s)^2 = 2.4674 N whirls at w_p - w_c = -2250 rpm in the
    /// carrier frame: 37.5 Hz, order 0.75 of the sun, backwards (y leads x by 90 deg). The
    /// sun's (3000 rpm) whirls at +2250 rpm there, forwards; the carrier's own is a
    /// constant force in its frame, no harmonic. The Campbell orders are the same relative
    /// speeds.
    #[test]
    fn a_planet_unbalance_whirls_at_its_speed_relative_to_the_carrier() {
        let text = include_str!("../models/planetary_rotating_carrier.gear").to_string()
            + "unbalance planet_u { at = planet1  amount = 1e-4 kg*m  phase = 30 deg }\n";
        let sys = system(&text);
        assert!(sys.graph.carrier_frame.is_some());
        let speed = rpm(3000.0);
        let x = excitations_at(&sys, speed, &vec![Vec::new(); sys.graph.meshes.len()]);
        assert_eq!(x.len(), 1, "only the unbalance: no mesh error given here");
        assert!((x[0].frequency - rpm(2250.0)).abs() < 1e-12 * rpm(2250.0));
        assert!((x[0].order.unwrap() - 0.75).abs() < 1e-12);
        let node = sys.graph.node_index("planet1_node").unwrap();
        let (ix, iy) = (
            sys.graph.dofs.index(node, 0).unwrap(),
            sys.graph.dofs.index(node, 1).unwrap(),
        );
        let f = 1e-4 * rpm(1500.0).powi(2);
        // Backwards at 30 deg: x = f cos(-w t + 30 deg) = Re(f e^{-i 30 deg} e^{i w t}),
        // y = f sin(-w t + 30 deg) = Re(i f e^{-i 30 deg} e^{i w t}).
        let p = c64::new(30f64.to_radians().cos(), -30f64.to_radians().sin()) * f;
        assert!((x[0].rhs[ix] - p).norm() < 1e-12 * f, "{}", x[0].rhs[ix]);
        assert!((x[0].rhs[iy] - p * c64::new(0.0, 1.0)).norm() < 1e-12 * f);
        // The time response's load is the same force: at t = 0 and a quarter period on.
        let dm = crate::simulate::dynamic_model(&sys, speed).expect("dynamic model");
        let w = rpm(2250.0);
        for t in [0.0, 0.25 * 2.0 * PI / w, 0.1] {
            let mut load = vec![0.0; sys.n()];
            dm.system.load.add_to(t, &mut load);
            let mean = &sys.f;
            let th = -w * t + 30f64.to_radians();
            assert!(
                (load[ix] - mean[ix] - f * th.cos()).abs() < 1e-9 * f,
                "x at {t}"
            );
            assert!(
                (load[iy] - mean[iy] - f * th.sin()).abs() < 1e-9 * f,
                "y at {t}"
            );
        }
        // The Campbell orders in the carrier frame: planets and sun 0.75, the ring 0.25 of
        // the sun's speed; none for the carrier.
        let orders = crate::solve::campbell::excitation_orders(&sys, 1);
        let shafts: Vec<(String, f64)> = orders
            .iter()
            .filter(|o| o.order.starts_with("1x shaft"))
            .map(|o| (o.order.clone(), o.hz_per_rpm * 60.0))
            .collect();
        assert_eq!(shafts.len(), 2, "{shafts:?}");
        let has = |r: f64, what: &str| {
            shafts.iter().any(|(o, v)| {
                (v - r).abs() < 1e-12 && o.contains(what) && o.contains("relative to the carrier")
            })
        };
        assert!(has(0.75, "planet1_node") && has(0.25, "ring"), "{shafts:?}");
    }

    /// The response is the same bytes whatever the thread count (faer's solves are
    /// sequential here; the check is that nothing of it depends on the pool): the
    /// split-torque model at 20 speeds with 3 harmonics, in rayon pools of 1 and 2 threads.
    #[test]
    fn the_response_is_the_same_bytes_on_one_or_two_threads() {
        let sys = system(include_str!("../models/split_torque_face_gear.gear"));
        let p = probes(&sys, &["left_input_upper"]);
        let speeds: Vec<f64> = (0..20).map(|i| rpm(1000.0 + 1000.0 * i as f64)).collect();
        let run = ResponseRun {
            speeds: &speeds,
            probes: &p,
            harmonics: 3,
        };
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| response(&sys, &run, &mut || {}).expect("solves").to_json())
        };
        let one = on(1);
        assert!(one.contains("amplitude_dte_m"));
        assert_eq!(one, on(2));
    }

    #[test]
    fn a_model_nothing_excites_is_e1072() {
        let sys = system(&JEFFCOTT.replace("unbalance u { at = d  amount = 1e-4 kg*m }", ""));
        let run = ResponseRun {
            speeds: &[rpm(1000.0)],
            probes: &[],
            harmonics: 3,
        };
        let e = response(&sys, &run, &mut || {}).unwrap_err();
        assert_eq!(e[0].code, codes::NO_EXCITATION);
    }
}
