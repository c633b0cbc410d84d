//! Assembly of the element graph into the system matrices `M`, `C`, `G`, `K` on the global DOF
//! numbering of [`crate::lower::DofMap`].
//!
//! Each element's global-frame matrix is projected onto the kept DOFs of its nodes' own frames:
//! for node `j` with frame `R_j`, the projection is `P_j = diag(R_j, R_j)[:, kept]`, and the
//! element contributes `P^T E P`. The equation is `M q'' + (C + speed G_unit) q' + K q = f`.
//!
//! # Sparse matrices and dense views
//! The projected element matrices are collected as triplets `(row, col, value)` (exact zeros
//! left out), compressed by column with a stable counting sort and summed per entry in element
//! order, then symmetrised on the union of the pattern and its transpose (`(A + A^T) / 2` for
//! `M`, `C`, `K`; `(A - A^T) / 2` for `G`, whose diagonal is then exactly zero) and stored as
//! compressed-column matrices ([`SparseMatrices`]; entries that cancel to an exact zero are
//! dropped). Summing in element order and symmetrising afterwards is the same
//! arithmetic, term for term, as accumulating into dense arrays, so the dense views
//! (`System::m`, `c`, `g_unit`, `k`, built once from the sparse ones) equal a dense assembly
//! bit for bit, and symmetry is exact. The one exception is the skew part of a
//! cross-coupled bearing's K and C (`kxy != kyx`, `lower::bearing_law`): it is assembled
//! apart and added back (`with_skew_part`), so those matrices are not symmetric; a model
//! without cross-coupled bearings assembles exactly as before.
//!
//! # Per speed
//! [`System::at_speed`] is the one place K, C and G are formed at a reference speed:
//! `G = speed G_unit`, and the speed-dependent contributions the element graph keeps
//! (bearing coefficient tables) rebuilt and assembled again (`graph_at_speed`). The dense views are what the eigen- and time solvers use
//! (the systems of the papers have at most a few hundred DOFs); the sparse form is used for
//! products with `M` (mode tracking) and the Matrix Market output.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::Mat;
use nalgebra::DMatrix;

use crate::diagnostics::{codes, Diagnostic};
use crate::elements::lift6;
use crate::lower::{ElementGraph, ElementKind, DOF_NAMES};
use crate::render::significant;

/// A mesh as the solvers see it: its coupling vector on the global DOFs.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemMesh {
    /// The mesh's name in the model.
    pub name: String,
    /// `delta = h . q`.
    pub h: Vec<f64>,
    /// Mean mesh stiffness (N/m).
    pub k: f64,
    /// Mesh damping (N s/m).
    pub c: f64,
    /// Half the backlash (m); zero for a mesh without clearance.
    pub half_backlash: f64,
    /// Paper 003's tilt part (`helical_analytic` on placed gears).
    pub tilt: Option<SystemTilt>,
}

/// The tilt part of a mesh on the global DOFs: coordinate `w = g . q` (a length, see
/// [`crate::lower::HelicalParts`]) with mean cross and tilt stiffness (N/m): the mesh's
/// stiffness is `k h h^T + k_x (h g^T + g h^T) + k_g g g^T`.
#[derive(Debug, Clone, PartialEq)]
pub struct SystemTilt {
    /// The tilt coordinate's vector on the global DOFs.
    pub g: Vec<f64>,
    /// Mean cross stiffness `k_x` (N/m).
    pub k_cross: f64,
    /// Mean tilt stiffness `k_g` (N/m).
    pub k_tilt: f64,
}

impl SystemMesh {
    /// Entry `(i, j)` of the mesh's mean stiffness matrix (with its tilt part).
    #[inline]
    pub fn stiffness_entry(&self, i: usize, j: usize) -> f64 {
        let mut v = self.k * self.h[i] * self.h[j];
        if let Some(t) = &self.tilt {
            v += t.k_cross * (self.h[i] * t.g[j] + t.g[i] * self.h[j]) + t.k_tilt * t.g[i] * t.g[j];
        }
        v
    }

    /// Whether DOF `i` takes part in the mesh (`h` or the tilt coupling).
    #[inline]
    pub fn touches(&self, i: usize) -> bool {
        self.h[i] != 0.0 || self.tilt.as_ref().is_some_and(|t| t.g[i] != 0.0)
    }

    /// `delta = h . q`.
    pub fn deflection(&self, q: &[f64]) -> f64 {
        self.h.iter().zip(q).map(|(a, b)| a * b).sum()
    }

    /// Tilt coordinate `w = g . q` (0 without a tilt part).
    pub fn tilt_coordinate(&self, q: &[f64]) -> f64 {
        self.tilt
            .as_ref()
            .map_or(0.0, |t| t.g.iter().zip(q).map(|(a, b)| a * b).sum())
    }

    /// The generalized force of a deflection offset `d0` (e.g. the half backlash) in
    /// contact: `k d0 h + k_x d0 g` (what moves to the right-hand side of `K q = f`).
    pub fn offset_load(&self, d0: f64, out: &mut [f64]) {
        for (o, h) in out.iter_mut().zip(&self.h) {
            *o += self.k * d0 * h;
        }
        if let Some(t) = &self.tilt {
            for (o, g) in out.iter_mut().zip(&t.g) {
                *o += t.k_cross * d0 * g;
            }
        }
    }

    /// The force along the line of action at deflection `d` (less any offset) and tilt
    /// coordinate `w`: `k d + k_x w`.
    pub fn line_force(&self, d: f64, w: f64) -> f64 {
        self.k * d + self.tilt.as_ref().map_or(0.0, |t| t.k_cross * w)
    }
}

/// An element's DOFs in the system and its projected stiffness, for strain-energy shares.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementDofs {
    /// The element's global DOF indices.
    pub idx: Vec<usize>,
    /// Its stiffness projected on those DOFs.
    pub k: DMatrix<f64>,
}

/// A sparse system matrix (compressed columns, sorted row indices, no explicit zeros).
pub type SparseMat = SparseColMat<usize, f64>;

/// The system matrices in sparse form (the assembly's result; module docs).
#[derive(Debug, Clone)]
pub struct SparseMatrices {
    /// Mass matrix.
    pub m: SparseMat,
    /// Damping matrix.
    pub c: SparseMat,
    /// Gyroscopic matrix per rad/s of the reference speed.
    pub g_unit: SparseMat,
    /// Stiffness with every mesh at its mean stiffness.
    pub k: SparseMat,
}

impl SparseMatrices {
    /// Stored entries of `[M, C, G_unit, K]`.
    pub fn nnz(&self) -> [usize; 4] {
        [&self.m, &self.c, &self.g_unit, &self.k].map(|a| a.compute_nnz())
    }
}

/// The assembled linear system: the sparse matrices and their dense views.
#[derive(Debug, Clone)]
pub struct System {
    /// The element graph the system was assembled from.
    pub graph: ElementGraph,
    /// The assembled matrices (`m`, `c`, `g_unit`, `k` below are their dense views).
    pub sparse: SparseMatrices,
    /// Dense view of `sparse.m`.
    pub m: Mat<f64>,
    /// Dense view of `sparse.c`.
    pub c: Mat<f64>,
    /// Gyroscopic matrix per rad/s of the reference speed (dense view of `sparse.g_unit`).
    pub g_unit: Mat<f64>,
    /// Stiffness with every mesh at its mean stiffness (dense view of `sparse.k`).
    pub k: Mat<f64>,
    /// Reference speed (rad/s) the system is taken at.
    pub speed: f64,
    /// A rotating carrier's frame: the stiffness at rest and the centripetal stiffness
    /// (`k` and `sparse.k` hold their sum at `speed`); `None` without one.
    pub carrier_frame: Option<CarrierFrameStiffness>,
    /// Mean external load.
    pub f: Vec<f64>,
    /// The meshes on the global DOFs, in model order.
    pub meshes: Vec<SystemMesh>,
    /// Every element's DOFs and projected stiffness, for strain-energy shares.
    pub element_dofs: Vec<ElementDofs>,
}

impl System {
    /// Number of DOFs.
    pub fn n(&self) -> usize {
        self.graph.dofs.len()
    }
    /// `speed * G_unit`.
    pub fn g(&self) -> Mat<f64> {
        &self.g_unit * faer::Scale(self.speed)
    }
    /// `speed * G_unit`, sparse (the same products entry by entry as [`System::g`]).
    pub fn g_sparse(&self) -> SparseMat {
        let mut g = self.sparse.g_unit.clone();
        for v in g.val_mut() {
            *v *= self.speed;
        }
        g
    }
    /// The same system at another reference speed (rad/s): the one place every solver
    /// takes K, C and G at a speed from. `G = speed G_unit`; the speed-dependent
    /// contributions the graph keeps (`ElementGraph::bearing_laws` with tables: their
    /// coefficients read at the bearing's shaft speed) are rebuilt, so K and C are those
    /// of the model assembled at that speed. A system without them is only re-labelled.
    /// With a rotating carrier the stiffness takes the carrier frame's centripetal term at
    /// that speed (`CarrierFrameStiffness::at`).
    pub fn at_speed(&self, speed: f64) -> System {
        if self.is_speed_dependent() {
            return build(&graph_at_speed(&self.graph, speed), speed);
        }
        let mut at = System {
            speed,
            ..self.clone()
        };
        if let Some(cf) = &self.carrier_frame {
            (at.k, at.sparse.k) = cf.at(speed);
        }
        at
    }
    /// The stiffness at rest: without a rotating carrier's centripetal term.
    pub fn k_rest(&self) -> &Mat<f64> {
        self.carrier_frame.as_ref().map_or(&self.k, |cf| &cf.k_rest)
    }

    /// Whether K or C depend on the speed (bearing coefficient tables).
    pub fn is_speed_dependent(&self) -> bool {
        self.graph
            .bearing_laws
            .iter()
            .any(|l| l.coefficients.is_speed_dependent())
    }

    /// Whether K or C have a non-symmetric part (cross-coupled bearings).
    pub fn is_cross_coupled(&self) -> bool {
        self.graph
            .bearing_laws
            .iter()
            .any(|l| l.coefficients.is_cross_coupled())
    }

    /// The diagnostic for reference speed `speed` (rad/s) outside a bearing's coefficient
    /// table (E1101), naming the bearing and the table's range.
    pub fn speed_outside_tables(&self, speed: f64) -> Option<Diagnostic> {
        self.graph.bearing_laws.iter().find_map(|law| {
            let (coefficient, table, shaft) = law.outside_table(speed)?;
            Some(crate::lower::bearing_law::outside_table_diagnostic(
                &law.name,
                coefficient,
                table,
                shaft,
                table.span,
            ))
        })
    }
    /// Label of DOF `i`, `node.dof`.
    pub fn dof_label(&self, i: usize) -> String {
        self.graph.dof_label(i)
    }

    /// Stable text form: DOF map, nodes, elements, meshes, loads and the nonzero entries of
    /// M, C, G (at the system's speed) and K, sorted, 9 significant digits, entries below
    /// `1e-12` of the matrix's largest one printed as absent (near zero is 0).
    pub fn snapshot(&self) -> String {
        use std::fmt::Write;
        let g = &self.graph;
        let num = |v: f64| significant(v, 9);
        let mut s = String::new();
        let kept: Vec<&str> = g.dofs.kept.iter().map(|&d| DOF_NAMES[d]).collect();
        let _ = writeln!(s, "system {}", g.title.as_deref().unwrap_or(""));
        let _ = writeln!(
            s,
            "dofs {} ({} per node: {})",
            self.n(),
            kept.len(),
            kept.join(" ")
        );
        let _ = writeln!(
            s,
            "speed_rpm {}",
            num(self.speed * 60.0 / (2.0 * std::f64::consts::PI))
        );
        let _ = writeln!(s, "nodes {}", g.nodes.len());
        for (i, n) in g.nodes.iter().enumerate() {
            let p: Vec<String> = n.position.iter().map(|v| num(*v)).collect();
            let a: Vec<String> = n.axis.iter().map(|v| num(*v)).collect();
            let _ = writeln!(
                s,
                "  {i} {} owner={} at=[{}] axis=[{}] speed_ratio={}",
                n.name,
                n.owner,
                p.join(", "),
                a.join(", "),
                num(n.speed_ratio)
            );
        }
        let _ = writeln!(s, "elements {}", g.elements.len());
        for e in &g.elements {
            let nodes: Vec<&str> = e.nodes.iter().map(|&i| g.nodes[i].name.as_str()).collect();
            let _ = writeln!(
                s,
                "  {} {} from={} nodes={}",
                e.kind.name(),
                e.name,
                e.source,
                nodes.join(",")
            );
        }
        let _ = writeln!(s, "meshes {}", g.meshes.len());
        for m in &g.meshes {
            let n = m
                .line_of_action
                .map(|n| {
                    format!(
                        "[{}]",
                        n.iter().map(|v| num(*v)).collect::<Vec<_>>().join(", ")
                    )
                })
                .unwrap_or("none".into());
            let _ = writeln!(
                s,
                "  {} {} {}-{} k_mean={} c={} n={} arms=[{}, {}] ratio={} half_backlash={}",
                m.name,
                m.kind,
                m.pinion,
                m.gear,
                num(m.k_mean),
                num(m.damping),
                n,
                num(m.arms[0]),
                num(m.arms[1]),
                num(m.ratio),
                num(m.half_backlash)
            );
            if let Some(hp) = &m.helical {
                let range = |v: &[f64]| {
                    let (lo, hi) = v
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                            (a.min(x), b.max(x))
                        });
                    format!("{}..{}", num(lo), num(hi))
                };
                let e =
                    hp.g.map(|g| {
                        let r = hp.rho;
                        format!("[{}, {}, {}]", num(g[3] / r), num(g[4] / r), num(g[5] / r))
                    })
                    .unwrap_or("none".into());
                let _ = writeln!(
                    s,
                    "    helical samples={} k_l={} k_a={} k_t={} rho={} e={} k_cross_mean={} k_tilt_mean={}",
                    hp.k_l.len(),
                    range(&hp.k_l),
                    range(&hp.k_a),
                    range(&hp.k_t),
                    num(hp.rho),
                    e,
                    num(hp.k_cross_mean()),
                    num(hp.k_tilt_mean())
                );
            }
        }
        let _ = writeln!(s, "loads");
        for (i, v) in self.f.iter().enumerate() {
            if *v != 0.0 {
                let _ = writeln!(s, "  {} {}", self.dof_label(i), num(*v));
            }
        }
        let gm = self.g();
        for (name, m, sym) in [
            ("M", &self.m, true),
            ("C", &self.c, true),
            ("G", &gm, false),
            ("K", &self.k, true),
        ] {
            let max = (0..m.nrows())
                .flat_map(|i| (0..m.ncols()).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)].abs())
                .fold(0.0, f64::max);
            let _ = writeln!(s, "{name}{}", if sym { " (upper triangle)" } else { "" });
            for i in 0..m.nrows() {
                for j in (if sym { i } else { 0 })..m.ncols() {
                    let v = m[(i, j)];
                    if v.abs() > 1e-12 * max && v != 0.0 {
                        let _ = writeln!(
                            s,
                            "  {} {} {}",
                            self.dof_label(i),
                            self.dof_label(j),
                            num(v)
                        );
                    }
                }
            }
        }
        s
    }

    /// `dofs.csv`: `index,node,dof`.
    pub fn dofs_csv(&self) -> String {
        let mut s = String::from("index,node,dof\n");
        for (i, (n, d)) in self.graph.dofs.labels.iter().enumerate() {
            s.push_str(&format!(
                "{i},{},{}\n",
                self.graph.nodes[*n].name, DOF_NAMES[*d]
            ));
        }
        s
    }
}

/// Matrix Market `coordinate real general` text of a sparse matrix: its stored nonzero entries
/// in column-major order (1-based, full precision, exact zeros left out).
pub fn matrix_market(m: &SparseMat) -> String {
    let mut entries = Vec::new();
    for j in 0..m.ncols() {
        for (&i, &v) in m.row_idx_of_col_raw(j).iter().zip(m.val_of_col(j)) {
            if v != 0.0 {
                entries.push(format!("{} {} {:e}", i + 1, j + 1, v));
            }
        }
    }
    format!(
        "%%MatrixMarket matrix coordinate real general\n{} {} {}\n{}\n",
        m.nrows(),
        m.ncols(),
        entries.len(),
        entries.join("\n")
    )
}

/// Which symmetry an assembled matrix is given.
#[derive(Clone, Copy, PartialEq)]
enum Symmetry {
    Symmetric,
    Skew,
}

/// Compressed columns of `n x n` triplets, duplicates summed in the order given: a stable
/// counting sort by column, then a stable sort by row within each column.
fn compress(n: usize, t: &[(usize, usize, f64)]) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
    let mut start = vec![0usize; n + 1];
    for &(_, j, _) in t {
        start[j + 1] += 1;
    }
    for j in 0..n {
        start[j + 1] += start[j];
    }
    let mut next = start.clone();
    let mut bucket = vec![(0usize, 0.0f64); t.len()];
    for &(i, j, v) in t {
        bucket[next[j]] = (i, v);
        next[j] += 1;
    }
    let mut col_ptr = vec![0usize; n + 1];
    let (mut rows, mut vals) = (Vec::with_capacity(t.len()), Vec::with_capacity(t.len()));
    for j in 0..n {
        let col = &mut bucket[start[j]..start[j + 1]];
        col.sort_by_key(|&(i, _)| i);
        for &(i, v) in col.iter() {
            match (rows.last(), vals.last_mut()) {
                (Some(&last), Some(acc)) if rows.len() > col_ptr[j] && last == i => *acc += v,
                _ => {
                    rows.push(i);
                    vals.push(v);
                }
            }
        }
        col_ptr[j + 1] = rows.len();
    }
    (col_ptr, rows, vals)
}

/// Sum triplets per entry in the order given, symmetrise (`(A + A^T) / 2` or `(A - A^T) / 2`)
/// and build the compressed-column matrix. Entries that come out exactly zero are left out.
fn build_sparse(n: usize, t: &[(usize, usize, f64)], sym: Symmetry) -> SparseMat {
    let (ap, ai, ax) = compress(n, t);
    // A^T in compressed columns (the rows of A): bucket A's entries by row; columns are
    // visited in ascending order, so every bucket comes out sorted.
    let mut tp = vec![0usize; n + 1];
    for &i in &ai {
        tp[i + 1] += 1;
    }
    for i in 0..n {
        tp[i + 1] += tp[i];
    }
    let mut next = tp.clone();
    let (mut ti, mut tx) = (vec![0usize; ai.len()], vec![0.0f64; ai.len()]);
    for j in 0..n {
        for k in ap[j]..ap[j + 1] {
            let i = ai[k];
            ti[next[i]] = j;
            tx[next[i]] = ax[k];
            next[i] += 1;
        }
    }
    // Merge column j of A (a = A[i][j]) with column j of A^T (b = A[j][i]). The lower
    // triangle's value is computed and the upper one is its mirror, exactly as
    // `(A + A^T) / 2` (or the skew part, with a zero diagonal) on dense arrays.
    let mut col_ptr = vec![0usize; n + 1];
    let (mut rows, mut vals) = (
        Vec::with_capacity(2 * ai.len()),
        Vec::with_capacity(2 * ai.len()),
    );
    for j in 0..n {
        let (mut p, mut q) = (ap[j], tp[j]);
        while p < ap[j + 1] || q < tp[j + 1] {
            let ra = if p < ap[j + 1] { ai[p] } else { usize::MAX };
            let rb = if q < tp[j + 1] { ti[q] } else { usize::MAX };
            let i = ra.min(rb);
            let a = if ra == i {
                p += 1;
                ax[p - 1]
            } else {
                0.0
            };
            let b = if rb == i {
                q += 1;
                tx[q - 1]
            } else {
                0.0
            };
            let v = if i == j {
                match sym {
                    Symmetry::Symmetric => a,
                    Symmetry::Skew => 0.0,
                }
            } else {
                let (lo, hi) = if i > j { (a, b) } else { (b, a) };
                match sym {
                    Symmetry::Symmetric => 0.5 * (lo + hi),
                    Symmetry::Skew if i > j => 0.5 * (lo - hi),
                    Symmetry::Skew => -(0.5 * (lo - hi)),
                }
            };
            if v != 0.0 {
                rows.push(i);
                vals.push(v);
            }
        }
        col_ptr[j + 1] = rows.len();
    }
    // Sorted, in range, no duplicates by construction.
    SparseColMat::new(
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, rows),
        vals,
    )
}

/// Assemble at reference speed `speed` (rad/s; the model's own speed when `None`, else 0).
/// A DOF without mass is a diagnostic naming its node.
pub fn assemble(graph: &ElementGraph, speed: Option<f64>) -> Result<System, Vec<Diagnostic>> {
    let speed = speed.or(graph.reference_speed).unwrap_or(0.0);
    let sys = build(&graph_at_speed(graph, speed), speed);
    let errors = massless_dofs(graph, &sys.m);
    if errors.is_empty() {
        Ok(sys)
    } else {
        Err(errors)
    }
}

/// An element coupling at most this fraction of the largest entry of its 3 x 3 block is
/// round-off of the frame round trip, not physics ([`without_roundoff_couplings`]).
const ROUNDOFF_COUPLING: f64 = 1e-12;

/// An element matrix on node-frame DOFs with the couplings that are zero in exact
/// arithmetic set to zero. `group[a]` is the 3-DOF group of row `a` (its node in the
/// element and translation or rotation): entry `(a, b)` is zero when `|r_ab| <= 1e-12 m`,
/// `m` the largest entry of the block of groups `(group[a], group[b])`.
///
/// Why: elements are built in the global frame and projected back onto their nodes'
/// frames (`T^T (T K_l T^T) T`, `T` block-diagonal in 3 x 3 rotations). Where the node's
/// frame is the element's (a shaft on an angled axis), the round trip gives back `K_l`
/// up to round-off, and every 3 x 3 block is turned on its own, so the couplings `K_l`
/// has as exact zeros (axial to bending, torsion to bending, the spin row of `G`) come
/// back as about 1e-16 of the largest entry of their block. Those fill in the pattern
/// the integrator splits into independent parts (`dynamics::linalg::Blocks`): each
/// angled shaft stayed one part instead of its bending, axial and torsional sets. The
/// round trip itself perturbs every entry of a block by about that much; dropping entries
/// up to 1e-12 of the block's largest is a perturbation of the same kind, which moves no
/// eigenvalue by more than its size (Weyl), far below anything physical at 1e-12.
fn without_roundoff_couplings(mut r: DMatrix<f64>, group: &[usize]) -> DMatrix<f64> {
    let g = group.iter().max().map_or(0, |m| m + 1);
    let mut largest = vec![0.0f64; g * g];
    for (b, &gb) in group.iter().enumerate() {
        for (a, &ga) in group.iter().enumerate() {
            let m = &mut largest[ga * g + gb];
            *m = m.max(r[(a, b)].abs());
        }
    }
    for (b, &gb) in group.iter().enumerate() {
        for (a, &ga) in group.iter().enumerate() {
            if r[(a, b)].abs() <= ROUNDOFF_COUPLING * largest[ga * g + gb] {
                r[(a, b)] = 0.0;
            }
        }
    }
    r
}

/// The system of `graph` at reference speed `speed` (rad/s), its element matrices as the
/// graph holds them.
fn build(graph: &ElementGraph, speed: f64) -> System {
    let n = graph.dofs.len();
    let kept = &graph.dofs.kept;
    let nk = kept.len();
    // Triplets of M, C, G, K.
    let mut trip: [Vec<(usize, usize, f64)>; 4] = Default::default();
    let mut element_dofs = Vec::with_capacity(graph.elements.len());
    // Projection of one node: 6 x nk.
    let proj: Vec<DMatrix<f64>> = graph
        .nodes
        .iter()
        .map(|node| {
            let t = lift6(&node.frame);
            DMatrix::from_fn(6, nk, |r, j| t[(r, kept[j])])
        })
        .collect();
    // The triplets of the cross-coupled elements' K and C, whose skew part the
    // symmetrisation would drop (module `lower::bearing_law`).
    let (mut skew_k, mut skew_c) = (Vec::new(), Vec::new());
    let mut cross_coupled = graph
        .bearing_laws
        .iter()
        .filter(|b| b.coefficients.is_cross_coupled())
        .map(|b| b.element)
        .peekable();
    for (ei, e) in graph.elements.iter().enumerate() {
        let ne = e.nodes.len();
        let mut p = DMatrix::<f64>::zeros(6 * ne, nk * ne);
        let mut idx = Vec::with_capacity(nk * ne);
        // The 3-DOF group of each row: the node within the element, then translation or
        // rotation (`without_roundoff_couplings`).
        let mut group = Vec::with_capacity(nk * ne);
        for (a, &node) in e.nodes.iter().enumerate() {
            p.view_mut((6 * a, nk * a), (6, nk)).copy_from(&proj[node]);
            idx.extend((0..nk).map(|j| node * nk + j));
            group.extend(kept.iter().map(|&d| 2 * a + d / 3));
        }
        let add = |target: &mut Vec<(usize, usize, f64)>,
                   mat: &Option<DMatrix<f64>>|
         -> Option<DMatrix<f64>> {
            let mat = mat.as_ref()?;
            let r = without_roundoff_couplings(p.transpose() * mat * &p, &group);
            for (b, &ib) in idx.iter().enumerate() {
                for (a, &ia) in idx.iter().enumerate() {
                    let v = r[(a, b)];
                    if v != 0.0 {
                        target.push((ia, ib, v));
                    }
                }
            }
            Some(r)
        };
        let [tm, tc, tg, tk] = &mut trip;
        add(tm, &e.m);
        add(tc, &e.c);
        add(tg, &e.g);
        let kr = add(tk, &e.k);
        if cross_coupled.next_if_eq(&ei).is_some() {
            add(&mut skew_c, &e.c);
            add(&mut skew_k, &e.k);
        }
        element_dofs.push(ElementDofs {
            idx: idx.clone(),
            k: kr.unwrap_or_else(|| DMatrix::zeros(idx.len(), idx.len())),
        });
    }
    let [tm, tc, mut tg, tk] = trip;
    let sparse_m = build_sparse(n, &tm, Symmetry::Symmetric);
    let m = sparse_m.to_dense();
    let sparse_k = with_skew_part(build_sparse(n, &tk, Symmetry::Symmetric), &skew_k);
    // A rotating carrier's frame (module `carrier_frame`): Coriolis into G, the
    // centripetal stiffness into K at the system's speed.
    let carrier_frame = carrier_frame::carrier_frame_terms(graph, &m, &sparse_k.to_dense()).map(
        |(g_carrier, stiffness)| {
            tg.extend(g_carrier);
            stiffness
        },
    );
    let (k, sparse_k) = match &carrier_frame {
        Some(cf) => cf.at(speed),
        None => (sparse_k.to_dense(), sparse_k),
    };
    let sparse = SparseMatrices {
        m: sparse_m,
        c: with_skew_part(build_sparse(n, &tc, Symmetry::Symmetric), &skew_c),
        g_unit: build_sparse(n, &tg, Symmetry::Skew),
        k: sparse_k,
    };
    let mut f = vec![0.0; n];
    for t in &graph.torques {
        if let Some(i) = graph.dofs.index(t.node, 5) {
            f[i] += t.harmonic.mean;
        }
    }
    // A force's mean along its direction (lowering refused a component on a DOF the
    // model leaves out).
    for fl in graph.forces.iter().filter(|fl| fl.harmonic.mean != 0.0) {
        for (i, d) in fl.components(&graph.dofs).unwrap_or_default() {
            f[i] += fl.harmonic.mean * d;
        }
    }
    let meshes = graph
        .meshes
        .iter()
        .map(|me| {
            let project = |v12: &[f64; 12]| {
                let mut h = vec![0.0; n];
                for (a, &node) in me.nodes.iter().enumerate() {
                    for j in 0..nk {
                        let col = proj[node].column(j);
                        let v: f64 = (0..6).map(|r| col[r] * v12[6 * a + r]).sum();
                        h[node * nk + j] += v;
                    }
                }
                h
            };
            let tilt = me.helical.as_ref().and_then(|hp| {
                hp.g.as_ref().map(|g| SystemTilt {
                    g: project(g),
                    k_cross: hp.k_cross_mean(),
                    k_tilt: hp.k_tilt_mean(),
                })
            });
            SystemMesh {
                name: me.name.clone(),
                h: project(&me.h),
                k: me.k_mean,
                c: me.damping,
                half_backlash: me.half_backlash,
                tilt,
            }
        })
        .collect();
    let _ = ElementKind::Mesh;
    System {
        graph: graph.clone(),
        c: sparse.c.to_dense(),
        g_unit: sparse.g_unit.to_dense(),
        k,
        m,
        sparse,
        speed,
        carrier_frame,
        f,
        meshes,
        element_dofs,
    }
}

/// `graph` with the elements of its speed-dependent bearings at reference speed `speed`
/// (rad/s); `graph` itself when it has none.
fn graph_at_speed(graph: &ElementGraph, speed: f64) -> std::borrow::Cow<'_, ElementGraph> {
    let mut laws = graph
        .bearing_laws
        .iter()
        .filter(|l| l.coefficients.is_speed_dependent())
        .peekable();
    if laws.peek().is_none() {
        return std::borrow::Cow::Borrowed(graph);
    }
    let mut at = graph.clone();
    for law in laws {
        // Lowering built the element from the same coefficients: at another speed they
        // only change value, so it still builds.
        if let Ok((k, c)) = law.matrices_at(speed) {
            let e = &mut at.elements[law.element];
            e.k = Some(k);
            e.c = c;
        }
    }
    std::borrow::Cow::Owned(at)
}

/// A diagnostic per node with a DOF that has no mass.
fn massless_dofs(graph: &ElementGraph, m: &Mat<f64>) -> Vec<Diagnostic> {
    let n = m.nrows();
    let maxdiag = (0..n).map(|i| m[(i, i)].abs()).fold(0.0, f64::max);
    let mut errors = Vec::new();
    let mut by_node: Vec<Vec<&str>> = vec![Vec::new(); graph.nodes.len()];
    for i in 0..n {
        if m[(i, i)] <= 1e-14 * maxdiag || !m[(i, i)].is_finite() {
            let (node, d) = graph.dofs.labels[i];
            by_node[node].push(DOF_NAMES[d]);
        }
    }
    for (node, dofs) in by_node.iter().enumerate() {
        if !dofs.is_empty() {
            let nd = &graph.nodes[node];
            errors.push(
                Diagnostic::error(
                    codes::MASSLESS_DOF,
                    format!(
                        "node `{}` has no mass or inertia in {}",
                        nd.name,
                        dofs.join(", ")
                    ),
                )
                .primary(nd.span, "this node")
                .help("put a gear, disk or shaft at the node, or leave these DOFs out with `dofs`"),
            );
        }
    }
    errors
}

/// `sym` (the symmetrised sum) plus the skew part `(A - A^T) / 2` of the triplets `skew`
/// of the cross-coupled elements: their matrices come out whole, every other element's
/// as before (its skew part is round-off). Without cross-coupled elements `sym` itself.
fn with_skew_part(sym: SparseMat, skew: &[(usize, usize, f64)]) -> SparseMat {
    if skew.is_empty() {
        return sym;
    }
    let n = sym.nrows();
    let part = build_sparse(n, skew, Symmetry::Skew);
    let mut t = triplets_of(&sym);
    t.extend(triplets_of(&part));
    let (ap, ai, ax) = compress(n, &t);
    let (mut col_ptr, mut rows, mut vals) = (vec![0usize; n + 1], Vec::new(), Vec::new());
    for j in 0..n {
        for p in ap[j]..ap[j + 1] {
            if ax[p] != 0.0 {
                rows.push(ai[p]);
                vals.push(ax[p]);
            }
        }
        col_ptr[j + 1] = rows.len();
    }
    SparseColMat::new(
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, rows),
        vals,
    )
}

/// The stored entries of `a` as `(row, col, value)`, column by column.
fn triplets_of(a: &SparseMat) -> Vec<(usize, usize, f64)> {
    let mut t = Vec::with_capacity(a.compute_nnz());
    for j in 0..a.ncols() {
        let rows = a.row_idx_of_col_raw(j);
        let vals = a.val_of_col(j);
        t.extend(rows.iter().zip(vals).map(|(&i, &v)| (i, j, v)));
    }
    t
}

/// Parse, check, lower and assemble at the model's speed.
#[cfg(test)]
pub(crate) fn compile_system(source: &str) -> Result<System, Vec<Diagnostic>> {
    let model = crate::compile(source)?;
    let graph = crate::lower::lower(&model)?;
    assemble(&graph, None)
}

mod carrier_frame;
pub use carrier_frame::CarrierFrameStiffness;

#[cfg(test)]
mod tests;
