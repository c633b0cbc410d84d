//! Linear bearings (6 independent stiffness/damping coefficients), with or without a rigid
//! offset between the bearing point and the nodes it connects, and a torsional spline /
//! coupling element.
//!
//! # Rigid offset
//! A node at `p` with DOFs `[u, theta]` moves a point rigidly attached to it at `s = p + r` by
//! `u + theta x r = u - [r]x theta`, and turns it by `theta`. So the point's DOFs are
//! `T(r) q` with the 6x6 [`rigid_offset`] `T(r) = [[I, -[r]x], [0, I]]`, where `[r]x` is the
//! cross-product matrix (`[r]x v = r x v`).
//!
//! A bearing at point `s` between node 1 (at `p1`) and node 2 (at `p2`) deforms by
//! `d = B [q1; q2]` with the 6x12 `B = [T(s - p1), -T(s - p2)]`, stores `d^T K d / 2`, and so
//! contributes `B^T K B` to the 12x12 stiffness (same for damping). When `s = p1 = p2`,
//! `B = [I, -I]` and this is the usual `[K -K; -K K]`. Because `T` is exactly rigid-body
//! kinematics, any rigid motion of the two nodes together gives `d = 0`: the offset bearing adds
//! no spurious stiffness to rigid-body modes. `K` and `C` are diagonal in the frame the
//! coefficients are given in; for a bearing whose axes are not the global ones, rotate the
//! result with [`crate::elements::to_global12`] (the offset vectors are then local too).

#[cfg(test)]
use nalgebra::Matrix2;
use nalgebra::{SMatrix, Vector3};

use super::{non_negative, ElementError, Mat12, Mat6, RZ};

/// The 6x6 map from a node's DOFs to those of a point rigidly attached at offset `r`
/// (see the module docs): `[[I, -[r]x], [0, I]]`.
pub fn rigid_offset(r: &Vector3<f64>) -> Mat6 {
    let mut t = Mat6::identity();
    t.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-r.cross_matrix()));
    t
}

/// Bearing with direct stiffness and damping on `[x, y, z, rx, ry, rz]` and the radial
/// cross-coupled terms of rotordynamics: the force on the journal is
/// `-[kxx kxy; kyx kyy] [x; y] - [cxx cxy; cyx cyy] [x'; y']` in the bearing's own lateral
/// axes (the node frame's x and y). With `kxy != kyx` (a fluid film's circulatory term) the
/// stiffness is not symmetric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bearing {
    /// `k_xx, k_yy, k_zz` (N/m) and `k_rx, k_ry, k_rz` (N m/rad).
    pub k: [f64; 6],
    /// `c_xx, c_yy, c_zz` (N s/m) and `c_rx, c_ry, c_rz` (N m s/rad).
    pub c: [f64; 6],
    /// Cross-coupled stiffness `[k_xy, k_yx]` (N/m): force along x per unit y, and along y
    /// per unit x.
    pub k_cross: [f64; 2],
    /// Cross-coupled damping `[c_xy, c_yx]` (N s/m).
    pub c_cross: [f64; 2],
}

impl Bearing {
    /// Checked constructor: every coefficient finite and >= 0 (a zero leaves that DOF free).
    pub fn new(k: [f64; 6], c: [f64; 6]) -> Result<Self, ElementError> {
        for v in k {
            non_negative("bearing stiffness", v)?;
        }
        for v in c {
            non_negative("bearing damping", v)?;
        }
        Ok(Self {
            k,
            c,
            k_cross: [0.0; 2],
            c_cross: [0.0; 2],
        })
    }

    /// The same bearing with cross-coupled stiffness `[k_xy, k_yx]` and damping
    /// `[c_xy, c_yx]` (any sign, finite).
    pub fn with_cross(self, k_cross: [f64; 2], c_cross: [f64; 2]) -> Result<Self, ElementError> {
        for v in k_cross.into_iter().chain(c_cross) {
            if !v.is_finite() {
                return Err(ElementError::NotFinite {
                    what: "bearing cross-coupled coefficient",
                    value: v,
                });
            }
        }
        Ok(Self {
            k_cross,
            c_cross,
            ..self
        })
    }

    /// Whether any cross-coupled coefficient is nonzero (the matrices may then be
    /// non-symmetric).
    pub fn is_cross_coupled(&self) -> bool {
        self.k_cross.iter().chain(&self.c_cross).any(|&v| v != 0.0)
    }

    /// Radial-only bearing (x and y), free axially, in tilt and in torsion.
    pub fn radial(kxx: f64, kyy: f64, cxx: f64, cyy: f64) -> Result<Self, ElementError> {
        Self::new(
            [kxx, kyy, 0.0, 0.0, 0.0, 0.0],
            [cxx, cyy, 0.0, 0.0, 0.0, 0.0],
        )
    }

    /// 6x6 stiffness to ground at the node (`K[x][y] = k_xy`, `K[y][x] = k_yx`).
    pub fn stiffness(&self) -> Mat6 {
        with_cross(Mat6::from_diagonal(&self.k.into()), self.k_cross)
    }

    /// 6x6 damping to ground at the node (`C[x][y] = c_xy`, `C[y][x] = c_yx`).
    pub fn damping(&self) -> Mat6 {
        with_cross(Mat6::from_diagonal(&self.c.into()), self.c_cross)
    }

    /// 12x12 `[K -K; -K K]` between two coincident nodes (e.g. shaft and housing).
    pub fn stiffness_between(&self) -> Mat12 {
        between(&self.stiffness())
    }

    #[cfg(test)]
    /// 12x12 `[C -C; -C C]` between two coincident nodes.
    pub fn damping_between(&self) -> Mat12 {
        between(&self.damping())
    }

    /// The 6x12 deformation map `B = [T(s - p1), -T(s - p2)]` of a bearing at point `s`
    /// between nodes at `p1` and `p2` (module docs).
    pub fn offset_transform(
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        s: &Vector3<f64>,
    ) -> SMatrix<f64, 6, 12> {
        let mut b = SMatrix::<f64, 6, 12>::zeros();
        b.fixed_view_mut::<6, 6>(0, 0)
            .copy_from(&rigid_offset(&(s - p1)));
        b.fixed_view_mut::<6, 6>(0, 6)
            .copy_from(&(-rigid_offset(&(s - p2))));
        b
    }

    /// 12x12 stiffness `B^T K B` of the bearing at `s` between nodes at `p1`, `p2`.
    pub fn stiffness_between_offset(
        &self,
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        s: &Vector3<f64>,
    ) -> Mat12 {
        let b = Self::offset_transform(p1, p2, s);
        b.transpose() * self.stiffness() * b
    }

    /// 12x12 damping `B^T C B` of the bearing at `s` between nodes at `p1`, `p2`.
    pub fn damping_between_offset(
        &self,
        p1: &Vector3<f64>,
        p2: &Vector3<f64>,
        s: &Vector3<f64>,
    ) -> Mat12 {
        let b = Self::offset_transform(p1, p2, s);
        b.transpose() * self.damping() * b
    }

    #[cfg(test)]
    /// 6x6 stiffness `T^T K T` of a bearing to ground at `s`, for a node at `p`.
    pub fn stiffness_to_ground_offset(&self, p: &Vector3<f64>, s: &Vector3<f64>) -> Mat6 {
        let t = rigid_offset(&(s - p));
        t.transpose() * self.stiffness() * t
    }

    #[cfg(test)]
    /// 6x6 damping `T^T C T` of a bearing to ground at `s`, for a node at `p`.
    pub fn damping_to_ground_offset(&self, p: &Vector3<f64>, s: &Vector3<f64>) -> Mat6 {
        let t = rigid_offset(&(s - p));
        t.transpose() * self.damping() * t
    }
}

/// `a` with the lateral cross terms `a[x][y] = xy`, `a[y][x] = yx`.
fn with_cross(mut a: Mat6, [xy, yx]: [f64; 2]) -> Mat6 {
    a[(0, 1)] = xy;
    a[(1, 0)] = yx;
    a
}

/// `[A -A; -A A]`.
fn between(a: &Mat6) -> Mat12 {
    let mut out = Mat12::zeros();
    out.fixed_view_mut::<6, 6>(0, 0).copy_from(a);
    out.fixed_view_mut::<6, 6>(6, 6).copy_from(a);
    out.fixed_view_mut::<6, 6>(0, 6).copy_from(&(-a));
    out.fixed_view_mut::<6, 6>(6, 0).copy_from(&(-a));
    out
}

/// Torsional spline joint / flexible coupling between two coaxial nodes: a spring and dashpot
/// on the relative twist `rz1 - rz2` only (the lateral and axial DOFs are left to other
/// elements; a spline with flank clearance is a nonlinear version of this spring).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsionalCoupling {
    /// Torsional stiffness (N m/rad).
    pub k: f64,
    /// Torsional damping (N m s/rad).
    pub c: f64,
}

impl TorsionalCoupling {
    /// Checked constructor.
    pub fn new(k: f64, c: f64) -> Result<Self, ElementError> {
        Ok(Self {
            k: non_negative("coupling stiffness", k)?,
            c: non_negative("coupling damping", c)?,
        })
    }

    /// 12x12 stiffness on the two nodes' `rz` DOFs.
    pub fn stiffness(&self) -> Mat12 {
        on_rz(self.k)
    }

    /// 12x12 damping on the two nodes' `rz` DOFs.
    pub fn damping(&self) -> Mat12 {
        on_rz(self.c)
    }

    #[cfg(test)]
    /// 2x2 stiffness `k [1 -1; -1 1]` for a purely torsional model.
    pub fn torsional_stiffness(&self) -> Matrix2<f64> {
        Matrix2::new(1.0, -1.0, -1.0, 1.0) * self.k
    }

    #[cfg(test)]
    /// 2x2 damping `c [1 -1; -1 1]` for a purely torsional model.
    pub fn torsional_damping(&self) -> Matrix2<f64> {
        Matrix2::new(1.0, -1.0, -1.0, 1.0) * self.c
    }
}

fn on_rz(v: f64) -> Mat12 {
    let mut m = Mat12::zeros();
    let (a, b) = (RZ, 6 + RZ);
    m[(a, a)] = v;
    m[(b, b)] = v;
    m[(a, b)] = -v;
    m[(b, a)] = -v;
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::{Vec12, RX, RY, X, Y, Z};
    use approx::assert_relative_eq;
    use nalgebra::SymmetricEigen;

    fn bearing() -> Bearing {
        Bearing::new(
            [1.59e8, 2.02e8, 3.11e6, 7.72e3, 4.43e3, 0.0],
            [1000.0, 1000.0, 1000.0, 1000.0, 1000.0, 0.0],
        )
        .unwrap()
    }

    /// Rigid motion of a body: node at p moves by u + theta x (p - o), turns by theta.
    fn rigid(p: &Vector3<f64>, u: &Vector3<f64>, th: &Vector3<f64>) -> [f64; 6] {
        let d = u + th.cross(p);
        [d.x, d.y, d.z, th.x, th.y, th.z]
    }

    #[test]
    fn coincident_forms() {
        // Paper 000 "face gear supports" row: kxx 1.59e8, kyy 2.02e8, kzz 3.11e6,
        // k_thx 7.72e3, k_thy 4.43e3; damping 1000 on each.
        let b = bearing();
        let k = b.stiffness();
        assert_eq!(k[(X, X)], 1.59e8);
        assert_eq!(k[(RY, RY)], 4.43e3);
        assert_eq!(k[(X, Y)], 0.0);
        let kb = b.stiffness_between();
        assert_relative_eq!(kb.fixed_view::<6, 6>(0, 6).into_owned(), -k);
        assert_relative_eq!(kb, kb.transpose());
        // [K -K; -K K] is the offset form with s = p1 = p2.
        let p = Vector3::new(0.1, -0.2, 0.3);
        assert_relative_eq!(b.stiffness_between_offset(&p, &p, &p), kb, epsilon = 1e-6);
        assert_relative_eq!(b.damping_between_offset(&p, &p, &p), b.damping_between());
        assert!(Bearing::new([-1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 6]).is_err());
    }

    #[test]
    fn offset_kinematics_and_rigid_invariance() {
        // T(r) reproduces u + theta x r for the translation of the attached point.
        let r = Vector3::new(0.3, -0.1, 0.05);
        let t = rigid_offset(&r);
        let u = Vector3::new(1e-3, 2e-3, -1e-3);
        let th = Vector3::new(0.01, -0.02, 0.03);
        let q = nalgebra::Vector6::new(u.x, u.y, u.z, th.x, th.y, th.z);
        let at = t * q;
        let expect = u + th.cross(&r);
        assert_relative_eq!(at.fixed_rows::<3>(0).into_owned(), expect, epsilon = 1e-15);
        assert_relative_eq!(at.fixed_rows::<3>(3).into_owned(), th, epsilon = 1e-15);

        // Any rigid motion of both nodes together strains the offset bearing by nothing.
        let b = bearing();
        let p1 = Vector3::new(0.0, 0.0, 0.0);
        let p2 = Vector3::new(0.0, 0.05, 0.2);
        let s = Vector3::new(0.02, 0.0, 0.15);
        let k = b.stiffness_between_offset(&p1, &p2, &s);
        assert_relative_eq!(k, k.transpose(), epsilon = 1e-6);
        let o = Vector3::new(0.5, -0.3, 0.1);
        let (q1, q2) = (rigid(&(p1 - o), &u, &th), rigid(&(p2 - o), &u, &th));
        let q = Vec12::from_iterator(q1.into_iter().chain(q2));
        assert!(
            (k * q).amax() < 1e-9 * k.amax() * q.amax(),
            "K q = {}",
            k * q
        );
        // 6 rigid-body zero modes, 6 - (number of zero coefficients) positive ones.
        let ev = SymmetricEigen::new(k).eigenvalues;
        let nz = ev.iter().filter(|v| v.abs() > 1e-9 * k.amax()).count();
        assert_eq!(nz, 5, "{ev}");
        assert!(ev.iter().all(|&v| v > -1e-9 * k.amax()));
    }

    #[test]
    fn offset_to_ground_couples_tilt_and_translation() {
        // A radial bearing of stiffness k at axial offset a from the node: the node sees
        // k in translation, k a^2 in tilt and a coupling -+k a (Friswell et al. 2010, sec. 5.8:
        // a support away from the node is a spring on the point u + theta x r).
        let kr = 1e7;
        let b = Bearing::radial(kr, kr, 0.0, 0.0).unwrap();
        let a = 0.1;
        let k = b.stiffness_to_ground_offset(&Vector3::zeros(), &Vector3::new(0.0, 0.0, a));
        assert_relative_eq!(k[(X, X)], kr);
        assert_relative_eq!(k[(RY, RY)], kr * a * a, max_relative = 1e-14);
        assert_relative_eq!(k[(RX, RX)], kr * a * a, max_relative = 1e-14);
        // x at the bearing = x + a ry, y at the bearing = y - a rx.
        assert_relative_eq!(k[(X, RY)], kr * a, max_relative = 1e-14);
        assert_relative_eq!(k[(Y, RX)], -kr * a, max_relative = 1e-14);
        assert_eq!(k[(Z, Z)], 0.0);
        let c = b.damping_to_ground_offset(&Vector3::zeros(), &Vector3::new(0.0, 0.0, a));
        assert_eq!(c.amax(), 0.0);
    }

    #[test]
    fn torsional_coupling() {
        let s = TorsionalCoupling::new(5e5, 20.0).unwrap();
        let k = s.stiffness();
        assert_eq!(k[(RZ, RZ)], 5e5);
        assert_eq!(k[(RZ, 6 + RZ)], -5e5);
        assert_eq!(k.iter().filter(|v| **v != 0.0).count(), 4);
        assert_eq!(s.damping()[(6 + RZ, RZ)], -20.0);
        assert_eq!(s.torsional_stiffness(), Matrix2::new(5e5, -5e5, -5e5, 5e5));
        assert_eq!(s.torsional_damping()[(0, 0)], 20.0);
        // Equal twists: no torque.
        let mut q = Vec12::zeros();
        q[RZ] = 0.3;
        q[6 + RZ] = 0.3;
        assert_eq!((k * q).amax(), 0.0);
        assert!(TorsionalCoupling::new(f64::NAN, 0.0).is_err());
    }
}
