//! Bearing and spline clearances, built in lowering from each element's own frame: the
//! [`ClearanceElement`]s of the element graph, which the time response turns into
//! `dynamics::Clearance`s (their linear stiffness leaves `K` there).
//!
//! A bearing's stiffness is diagonal in its frame (the frame of its `at` node; the
//! language has no cross-coupling coefficients), so its assembled stiffness is exactly
//! `sum_i k_i w_i w_i^T`, `w_i` being row `i` of its deformation map (`d = B q`, see
//! `elements::bearing`) projected onto the system DOFs the way the assembler projects
//! the element. A component with a clearance has `k_i w_i w_i^T` taken out of `K` and
//! put back as a clearance on `w_i` with the dead zone `b` and the stiffness ratio
//! `alpha` inside it (paper 001, eq. 11); the other components, the tilting and
//! torsional stiffnesses stay linear. Components:
//! - `clearance_form = per_axis`: `clearance` on the bearing's `x` and `y`, each its own
//!   dead zone of half-width `clearance` (paper 001's `b_ij`: the free travel from the
//!   centre to either side);
//! - `axial_clearance` on `z`, same law;
//! - `clearance_form = radial` (a circular gap) is a two-dimensional law that is not
//!   rank one: `gear check` refuses it where it would act (E0750, `check::items`), and
//!   the lowering leaves it out.
//!
//! A spline (or a coupling) with a flank `clearance` has its torsional spring on the
//! relative twist `rz_from - rz_to` replaced by the same law with half the total
//! clearance on each side. With a clearance given as a length at `radius` the coordinate
//! is the relative displacement at the pitch radius, `r (rz_from - rz_to)`, with the
//! stiffness `k_t / r^2` (deflections in metres); with an angle it is the twist itself
//! (radians). Paper 002's multi-tooth flank-clearance function (its eq. 1: teeth with
//! larger clearance engage later, so fewer teeth carry the load) is lost from the text
//! we have, and the language gives no distribution of the tooth clearances: the spline
//! enters with all its teeth engaging at the minimum clearance; `teeth` is not used.
//!
//! Damping: the bearing's and the spline's damping stay in the linear `C`, acting at all
//! times, as paper 001 eq. 12 (`c_xp X_p'`) and the meshes' default `gap_damping` do.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::{GraphNode, Lowerer};
use crate::elements::{lift12, lift6, Bearing, RZ};
use crate::model::{ModelItem, Value};
use crate::syntax::ast::Span;

/// One clearance of the element graph: the coordinate `row . q`, its linear stiffness,
/// half clearance and the stiffness ratio inside it.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceElement {
    /// `item.x`, `item.y`, `item.z` for a bearing, the item name for a spline.
    pub name: String,
    /// The model item.
    pub item: String,
    /// Span of the item's name.
    pub span: Span,
    /// Unit of the coordinate: `m` or `rad`.
    pub unit: &'static str,
    /// Half clearance (the dead zone is `|row . q| <= half_clearance`).
    pub half_clearance: f64,
    /// Stiffness outside the dead zone (N/m or N m/rad), the part that leaves `K`.
    pub stiffness: f64,
    /// Stiffness ratio inside the dead zone.
    pub inside_ratio: f64,
    /// The row of the element's deformation map, dense on the system DOFs.
    pub row: Vec<f64>,
}

/// 6 x nk projection of a node with frame `frame`: its kept DOFs (node frame) to its 6
/// global DOFs.
pub(super) fn projection(frame: &Matrix3<f64>, kept: &[usize]) -> DMatrix<f64> {
    let t = lift6(frame);
    DMatrix::from_fn(6, kept.len(), |r, j| t[(r, kept[j])])
}

/// Rows of a local deformation map `g` (rows x 6 per node, global frame) as dense
/// vectors on the system DOFs.
fn to_system(
    all: &[GraphNode],
    kept: &[usize],
    nodes: &[usize],
    g: &DMatrix<f64>,
) -> Vec<Vec<f64>> {
    let nk = kept.len();
    let n = all.len() * nk;
    (0..g.nrows())
        .map(|i| {
            let mut w = vec![0.0; n];
            for (a, &node) in nodes.iter().enumerate() {
                let p = projection(&all[node].frame, kept);
                for j in 0..nk {
                    let v: f64 = (0..6).map(|r| g[(i, 6 * a + r)] * p[(r, j)]).sum();
                    w[node * nk + j] += v;
                }
            }
            w
        })
        .collect()
}

/// The deformation map of a bearing element (global frame, 6 rows): `lift6(R)^T` to
/// ground, `B lift12(R)^T` between two nodes (bearing point at `at`, as the lowering
/// builds the element).
fn bearing_rows(all: &[GraphNode], nodes: &[usize]) -> DMatrix<f64> {
    let r = all[nodes[0]].frame;
    match nodes {
        [_] => {
            let l = lift6(&r).transpose();
            DMatrix::from_fn(6, 6, |i, j| l[(i, j)])
        }
        _ => {
            let v = |p: [f64; 3]| r.transpose() * Vector3::new(p[0], p[1], p[2]);
            let (p1, p2) = (v(all[nodes[0]].position), v(all[nodes[1]].position));
            let b = Bearing::offset_transform(&p1, &p2, &p1) * lift12(&r).transpose();
            DMatrix::from_fn(6, 12, |i, j| b[(i, j)])
        }
    }
}

impl Lowerer<'_> {
    /// The clearances of bearing `it` on `nodes` (per axis and axial), appended to the graph's.
    pub(super) fn bearing_clearances(&mut self, it: &ModelItem, nodes: &[usize]) {
        let per_axis = it.word("clearance_form") == Some("per_axis");
        // A circular gap is refused by `gear check` where it would act (E0750).
        let radial = if per_axis {
            it.si("clearance").unwrap_or(0.0)
        } else {
            0.0
        };
        let axial = it.si("axial_clearance").unwrap_or(0.0);
        if radial <= 0.0 && axial <= 0.0 {
            return;
        }
        let alpha = it.si("clearance_ratio").unwrap_or(0.0);
        let kept = self.model.dofs();
        let rows = to_system(&self.nodes, &kept, nodes, &bearing_rows(&self.nodes, nodes));
        let k = |p: &str| it.si(p).unwrap_or(0.0);
        for (i, (axis, half)) in [("x", radial), ("y", radial), ("z", axial)]
            .into_iter()
            .enumerate()
        {
            let stiff = k(["kx", "ky", "kz"][i]);
            // No stiffness along this axis (or the DOF is not kept): nothing to clear.
            if half <= 0.0 || stiff <= 0.0 || rows[i].iter().all(|v| *v == 0.0) {
                continue;
            }
            self.clearances.push(ClearanceElement {
                name: format!("{}.{axis}", it.name),
                item: it.name.clone(),
                span: it.name_span,
                unit: "m",
                half_clearance: half,
                stiffness: stiff,
                inside_ratio: alpha,
                row: rows[i].clone(),
            });
        }
    }

    /// The flank clearance of coupling or spline `it` from node `from` to `to`, appended to
    /// the graph's.
    pub(super) fn coupling_clearance(&mut self, it: &ModelItem, from: usize, to: usize) {
        let Some(Value::Num(total)) = it.get("clearance").map(|c| &c.value) else {
            return;
        };
        let kt = it.si("torsional_stiffness").unwrap_or(0.0);
        if total.si <= 0.0 || kt <= 0.0 {
            return;
        }
        let r = self.nodes[from].frame;
        let mut local = DMatrix::<f64>::zeros(1, 12);
        local[(0, RZ)] = 1.0;
        local[(0, 6 + RZ)] = -1.0;
        let l12 = lift12(&r).transpose();
        let g = &local * DMatrix::from_fn(12, 12, |i, j| l12[(i, j)]);
        let kept = self.model.dofs();
        let mut w = to_system(&self.nodes, &kept, &[from, to], &g).remove(0);
        if w.iter().all(|v| *v == 0.0) {
            return;
        }
        let length = total.dim == crate::units::Dim::LENGTH;
        let (k, unit) = match (length, it.si("radius")) {
            (true, Some(rad)) => {
                w.iter_mut().for_each(|v| *v *= rad);
                (kt / (rad * rad), "m")
            }
            _ => (kt, "rad"),
        };
        self.clearances.push(ClearanceElement {
            name: it.name.clone(),
            item: it.name.clone(),
            span: it.name_span,
            unit,
            half_clearance: total.si / 2.0,
            stiffness: k,
            inside_ratio: 0.0,
            row: w,
        });
    }
}

#[cfg(test)]
mod tests {
    use crate::assemble::{assemble, System};

    fn system(src: &str) -> System {
        let model = crate::compile(src).unwrap_or_else(|d| panic!("{d:?}"));
        let graph = crate::lower::lower(&model).unwrap_or_else(|d| panic!("{d:?}"));
        assemble(&graph, None).unwrap_or_else(|d| panic!("{d:?}"))
    }

    /// A bearing between two shafts with different axes, offset from the second node: the
    /// rank-one terms `k_i w_i w_i^T` of its six components add up to exactly what the
    /// assembler put into K for it (`P^T B^T K B P`, assembled independently through
    /// `element_dofs`), and a clearance on x, y, z takes out the first three of them.
    #[test]
    fn bearing_rows_rebuild_the_assembled_stiffness() {
        let src = r#"
node a { position = [0 mm, 0 mm, 0 mm]  axis = z }
node b { position = [10 mm, 20 mm, 30 mm]  axis = x }
disk da { at = a  mass = 2 kg  polar_inertia = 0.01 kg*m^2  diametral_inertia = 0.005 kg*m^2 }
disk db { at = b  mass = 3 kg  polar_inertia = 0.02 kg*m^2  diametral_inertia = 0.01 kg*m^2 }
bearing g { at = a  kx = 1e8 N/m  ky = 2e8 N/m  kz = 3e8 N/m  krx = 1e4 N*m/rad  kry = 2e4 N*m/rad  krz = 3e4 N*m/rad }
bearing ab { at = a  to = b  kx = 4e8 N/m  ky = 5e8 N/m  kz = 6e8 N/m  krx = 4e4 N*m/rad  kry = 5e4 N*m/rad  krz = 6e4 N*m/rad
  clearance = 10 um  clearance_form = per_axis  axial_clearance = 5 um  clearance_ratio = 0.1 }
"#;
        let sys = system(src);
        let g = &sys.graph;
        let e = g.elements.iter().position(|e| e.name == "ab").unwrap();
        let el = &g.elements[e];
        let rows = super::to_system(
            &g.nodes,
            &g.dofs.kept,
            &el.nodes,
            &super::bearing_rows(&g.nodes, &el.nodes),
        );
        let k = [4e8, 5e8, 6e8, 4e4, 5e4, 6e4];
        let ed = &sys.element_dofs[e];
        let mut max = 0.0f64;
        let mut err = 0.0f64;
        for (a, &ia) in ed.idx.iter().enumerate() {
            for (b, &ib) in ed.idx.iter().enumerate() {
                let sum: f64 = (0..6).map(|i| k[i] * rows[i][ia] * rows[i][ib]).sum();
                max = max.max(ed.k[(a, b)].abs());
                err = err.max((sum - ed.k[(a, b)]).abs());
            }
        }
        assert!(
            err <= 1e-12 * max,
            "rank-one sum differs by {err:e} (max {max:e})"
        );
        let cl = &g.clearances;
        let names: Vec<&str> = cl.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["ab.x", "ab.y", "ab.z"]);
        for (i, c) in cl.iter().enumerate() {
            assert_eq!(c.stiffness, k[i]);
            assert_eq!(c.row, rows[i]);
            assert_eq!(c.inside_ratio, 0.1);
            assert_eq!((c.item.as_str(), c.unit), ("ab", "m"));
        }
        assert!(
            (cl[0].half_clearance - 10e-6).abs() < 1e-18
                && (cl[2].half_clearance - 5e-6).abs() < 1e-18
        );
    }

    /// A spline clearance given as a length at its radius: the coordinate is the relative
    /// twist times the radius (`r (rz_from - rz_to)`), with `k_t / r^2` and half the total
    /// clearance; given as an angle, the twist itself with `k_t`.
    #[test]
    fn spline_clearance_on_the_relative_twist() {
        let model = |clearance: &str| {
            format!(
                r#"
model m {{ dofs = torsional }}
node a {{}}
node b {{}}
disk da {{ at = a  mass = 2 kg  polar_inertia = 0.01 kg*m^2 }}
disk db {{ at = b  mass = 2 kg  polar_inertia = 0.02 kg*m^2 }}
spline s {{ from = a  to = b  torsional_stiffness = 1e5 N*m/rad  {clearance} }}
"#
            )
        };
        let sys = system(&model("clearance = 40 um  radius = 50 mm"));
        let c = &sys.graph.clearances[0];
        assert_eq!((c.name.as_str(), c.unit), ("s", "m"));
        assert!((c.half_clearance - 20e-6).abs() < 1e-18);
        assert!((c.stiffness - 1e5 / (0.05 * 0.05)).abs() < 1e-6);
        assert_eq!(c.row, [0.05, -0.05]);
        let sys = system(&model("clearance = 0.002 rad"));
        let c = &sys.graph.clearances[0];
        assert_eq!((c.unit, c.stiffness), ("rad", 1e5));
        assert_eq!(c.row, [1.0, -1.0]);
    }

    /// `gear check` refuses a circular clearance where it would act (E0750), and only there:
    /// not `per_axis`, not without radial stiffness, not in a model without `x` and `y`.
    #[test]
    fn circular_clearance_is_refused_by_check_where_it_acts() {
        let codes = |bearing: &str, dofs: &str| -> Vec<&'static str> {
            let src = format!(
                "model m {{ dofs = {dofs} }}\nnode a {{}}\ndisk d {{ at = a  mass = 2 kg  polar_inertia = 0.01 kg*m^2 }}\nbearing g {{ at = a  {bearing} }}\n"
            );
            match crate::compile(&src) {
                Ok(_) => Vec::new(),
                Err(d) => d.iter().map(|d| d.code.0).collect(),
            }
        };
        let radial = "kx = 1e8 N/m  ky = 1e8 N/m  krz = 1e4 N*m/rad  clearance = 10 um";
        assert_eq!(codes(radial, "[x, y, rz]"), ["E0750"]);
        assert_eq!(
            codes(&format!("{radial}  clearance_form = radial"), "[x, y, rz]"),
            ["E0750"]
        );
        assert!(codes(
            &format!("{radial}  clearance_form = per_axis"),
            "[x, y, rz]"
        )
        .is_empty());
        assert!(codes(radial, "torsional").is_empty());
        assert!(codes("krz = 1e4 N*m/rad  clearance = 10 um", "[x, y, rz]").is_empty());
    }
}
