//! Gear mesh element: a spring (and dashpot) along the line of action between two rigid gear
//! bodies, each represented by its node.
//!
//! # Coupling vector
//! Paper 000's printed `H` is garbled; this follows general rigid-body kinematics instead (see
//! the reading note on paper 000 in docs/papers.md). With unit line of action `n`, contact point
//! `c`, and body `i` at node position `p_i` with DOFs `[u_i, theta_i]` (global frame), the
//! material point of body `i` at `c` moves by `u_i + theta_i x (c - p_i)`. The mesh deflection
//! (approach of body 1 towards body 2 along `n`) is
//!
//! `delta = n.(u_1 + theta_1 x r_1) - n.(u_2 + theta_2 x r_2) = H . q`, `r_i = c - p_i`,
//!
//! and since `n.(theta x r) = theta.(r x n)`,
//!
//! `H = [n, r_1 x n, -n, -(r_2 x n)]` (12 entries, node 1 then node 2).
//!
//! `n` is the direction of the force body 1 exerts on body 2 when the teeth are in contact, so
//! `delta > 0` is compression. The elastic energy `k delta^2 / 2` gives the stiffness
//! `k H H^T` (rank one) and the generalised mesh force `-k delta H`, which is a force `-k delta n`
//! at `c` on body 1 and `+k delta n` at `c` on body 2: equal and opposite, with no net moment.
//! A transmission-error excitation `e(t)` enters as `k H e` on the right-hand side (paper 000's
//! mesh equation). Time-varying stiffness and backlash scale the same `H H^T`.
//!
//! # Torsional projection
//! A purely torsional model keeps only each gear's rotation about its own axis `a_i`. Then
//! `delta = t_1 theta_1 + t_2 theta_2` with `t_1 = a_1.(r_1 x n)` and `t_2 = -a_2.(r_2 x n)`.
//! For an external spur pair with both axes along `+z` and `n` the common tangent to the base
//! circles, `t_1 = r_b1` and `t_2 = +r_b2` (gears turning in opposite senses have opposite-sign
//! rotations: `r_b1 theta_1 + r_b2 theta_2 = 0` is conjugate action); for an internal (ring)
//! mesh `t_2 = -r_b2`.

#[cfg(test)]
use nalgebra::Matrix2;
use nalgebra::{Vector2, Vector3};

use super::transform::unit;
#[cfg(test)]
use super::Mat12;
use super::{ElementError, Vec12};

/// Geometry of one gear contact (all vectors in the global frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearMesh {
    n: Vector3<f64>,
    contact: Vector3<f64>,
    p1: Vector3<f64>,
    p2: Vector3<f64>,
}

impl GearMesh {
    /// Mesh with line of action `line_of_action` (normalised here; it points along the force of
    /// body 1 on body 2), contact point `contact`, and node positions `p1`, `p2`.
    pub fn new(
        line_of_action: Vector3<f64>,
        contact: Vector3<f64>,
        p1: Vector3<f64>,
        p2: Vector3<f64>,
    ) -> Result<Self, ElementError> {
        let n = unit(&line_of_action, "line of action")?;
        for (what, v) in [("contact point", contact), ("node 1", p1), ("node 2", p2)] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(ElementError::NonFinite { what });
            }
        }
        Ok(Self { n, contact, p1, p2 })
    }

    /// Unit line of action.
    pub fn line_of_action(&self) -> Vector3<f64> {
        self.n
    }

    #[cfg(test)]
    /// Contact point.
    pub fn contact(&self) -> Vector3<f64> {
        self.contact
    }

    /// `H = [n, (c - p1) x n, -n, -(c - p2) x n]`.
    pub fn coupling_vector(&self) -> Vec12 {
        let m1 = (self.contact - self.p1).cross(&self.n);
        let m2 = -(self.contact - self.p2).cross(&self.n);
        let mut h = Vec12::zeros();
        h.fixed_rows_mut::<3>(0).copy_from(&self.n);
        h.fixed_rows_mut::<3>(3).copy_from(&m1);
        h.fixed_rows_mut::<3>(6).copy_from(&(-self.n));
        h.fixed_rows_mut::<3>(9).copy_from(&m2);
        h
    }

    #[cfg(test)]
    /// Mesh deflection `delta = H . q` (positive: compression).
    pub fn deflection(&self, q: &Vec12) -> f64 {
        self.coupling_vector().dot(q)
    }

    #[cfg(test)]
    /// Mesh stiffness matrix `k H H^T`.
    pub fn stiffness(&self, k: f64) -> Mat12 {
        let h = self.coupling_vector();
        h * h.transpose() * k
    }

    #[cfg(test)]
    /// Mesh damping matrix `c H H^T`.
    pub fn damping(&self, c: f64) -> Mat12 {
        self.stiffness(c)
    }

    /// Torsional coefficients `[t_1, t_2]` with `delta = t_1 theta_1 + t_2 theta_2` for
    /// rotations `theta_i` about the gear axes `a_i` (normalised here).
    pub fn torsional_coupling(
        &self,
        axis1: &Vector3<f64>,
        axis2: &Vector3<f64>,
    ) -> Result<Vector2<f64>, ElementError> {
        let a1 = unit(axis1, "gear 1 axis")?;
        let a2 = unit(axis2, "gear 2 axis")?;
        let h = self.coupling_vector();
        Ok(Vector2::new(
            a1.dot(&h.fixed_rows::<3>(3)),
            a2.dot(&h.fixed_rows::<3>(9)),
        ))
    }

    #[cfg(test)]
    /// Torsional mesh stiffness `k t t^T` for [`GearMesh::torsional_coupling`]'s `t`.
    pub fn torsional_stiffness(
        &self,
        k: f64,
        axis1: &Vector3<f64>,
        axis2: &Vector3<f64>,
    ) -> Result<Matrix2<f64>, ElementError> {
        let t = self.torsional_coupling(axis1, axis2)?;
        Ok(t * t.transpose() * k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::{RZ, X, Y};
    use approx::assert_relative_eq;
    use nalgebra::SymmetricEigen;

    const ALPHA: f64 = 20.0 * std::f64::consts::PI / 180.0;

    /// External spur pair, axes along +z: pinion (r1) at the origin, gear (r2) at (r1 + r2, 0, 0),
    /// contact at the pitch point, pinion turning +z pushes the gear along the line of action
    /// tangent to both base circles.
    fn spur(r1: f64, r2: f64) -> GearMesh {
        let n = Vector3::new(-ALPHA.sin(), ALPHA.cos(), 0.0);
        GearMesh::new(
            n,
            Vector3::new(r1, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::new(r1 + r2, 0.0, 0.0),
        )
        .unwrap()
    }

    fn rigid(p: &Vector3<f64>, o: &Vector3<f64>, u: &Vector3<f64>, th: &Vector3<f64>) -> [f64; 6] {
        let d = u + th.cross(&(p - o));
        [d.x, d.y, d.z, th.x, th.y, th.z]
    }

    #[test]
    fn spur_torsional_projection_gives_base_radii() {
        // Reference: the classical torsional spur-pair model delta = r_b1 th_1 + r_b2 th_2 with
        // r_b = r cos(alpha) (e.g. Kahraman & Singh 1990; paper 004's benchmark).
        let (r1, r2) = (0.03, 0.075);
        let m = spur(r1, r2);
        let h = m.coupling_vector();
        let z = Vector3::z();
        let t = m.torsional_coupling(&z, &z).unwrap();
        assert_relative_eq!(t[0], r1 * ALPHA.cos(), max_relative = 1e-14);
        assert_relative_eq!(t[1], r2 * ALPHA.cos(), max_relative = 1e-14);
        // With z axes the projection is H restricted to the rz DOFs.
        assert_eq!(t[0], h[RZ]);
        assert_eq!(t[1], h[6 + RZ]);
        // Translational part: n on the pinion, -n on the gear.
        assert_relative_eq!(h[X], -ALPHA.sin());
        assert_relative_eq!(h[Y], ALPHA.cos());
        assert_relative_eq!(h[6 + Y], -ALPHA.cos());
        // Conjugate action: th_2 = -(r_b1 / r_b2) th_1 gives no deflection.
        let mut q = Vec12::zeros();
        q[RZ] = 1e-3;
        q[6 + RZ] = -1e-3 * r1 / r2;
        assert!(m.deflection(&q).abs() < 1e-18);
        // Moving the contact point along the line of action changes nothing.
        let moved = GearMesh::new(
            m.line_of_action(),
            m.contact() + 0.01 * m.line_of_action(),
            Vector3::zeros(),
            Vector3::new(r1 + r2, 0.0, 0.0),
        )
        .unwrap();
        assert_relative_eq!(moved.coupling_vector(), h, epsilon = 1e-15);
        let kt = m.torsional_stiffness(2e8, &z, &z).unwrap();
        assert_relative_eq!(kt[(0, 1)], 2e8 * t[0] * t[1], max_relative = 1e-14);
    }

    #[test]
    fn internal_mesh_has_negative_ring_radius() {
        // Planet (r1) inside a ring (r2) centred at the origin; contact on the planet's outer
        // side. Reference: delta = r_bp th_p - r_br th_r (e.g. Lin & Parker 1999 sign pattern).
        let (r1, r2) = (0.04, 0.15);
        let n = Vector3::new(-ALPHA.sin(), ALPHA.cos(), 0.0);
        let m = GearMesh::new(
            n,
            Vector3::new(r2, 0.0, 0.0),
            Vector3::new(r2 - r1, 0.0, 0.0),
            Vector3::zeros(),
        )
        .unwrap();
        let z = Vector3::z();
        let t = m.torsional_coupling(&z, &z).unwrap();
        assert_relative_eq!(t[0], r1 * ALPHA.cos(), max_relative = 1e-14);
        assert_relative_eq!(t[1], -r2 * ALPHA.cos(), max_relative = 1e-14);
    }

    #[test]
    fn stiffness_is_rank_one_psd_and_blind_to_rigid_motion() {
        // A face-gear-like skew geometry: pinion axis along x, face gear axis along z.
        let m = GearMesh::new(
            Vector3::new(0.2, -0.9, 0.4),
            Vector3::new(0.12, 0.02, 0.03),
            Vector3::new(0.12, 0.0, 0.05),
            Vector3::new(0.0, 0.0, 0.0),
        )
        .unwrap();
        let k = 3e8;
        let km = m.stiffness(k);
        let h = m.coupling_vector();
        assert_relative_eq!(km, km.transpose());
        let ev = SymmetricEigen::new(km).eigenvalues;
        let big: Vec<f64> = ev.iter().copied().filter(|v| v.abs() > 1e-9 * k).collect();
        assert_eq!(big.len(), 1, "rank one: {ev}");
        assert_relative_eq!(big[0], k * h.norm_squared(), max_relative = 1e-12);
        assert!(ev.iter().all(|&v| v > -1e-9 * k));
        assert_relative_eq!(m.damping(1200.0), h * h.transpose() * 1200.0);

        // Rigid motion of both bodies as one (translation + rotation about any point o):
        // no deflection, no mesh force.
        let o = Vector3::new(-0.3, 0.7, 0.2);
        let u = Vector3::new(1e-4, -2e-4, 3e-4);
        let th = Vector3::new(2e-3, 1e-3, -3e-3);
        let (p1, p2) = (Vector3::new(0.12, 0.0, 0.05), Vector3::zeros());
        let q = Vec12::from_iterator(
            rigid(&p1, &o, &u, &th)
                .into_iter()
                .chain(rigid(&p2, &o, &u, &th)),
        );
        assert!(m.deflection(&q).abs() < 1e-15, "{}", m.deflection(&q));
        assert!((km * q).amax() < 1e-6);
        // Pure translation alone, too.
        let qt = Vec12::from_iterator(
            rigid(&p1, &o, &u, &Vector3::zeros())
                .into_iter()
                .chain(rigid(&p2, &o, &u, &Vector3::zeros())),
        );
        assert!(m.deflection(&qt).abs() < 1e-18);

        // For an arbitrary q the generalised force -K q is a pair of equal and opposite point
        // forces at c: zero net force and zero net moment about the origin.
        let q = Vec12::from_fn(|i, _| ((i as f64) * 0.7).sin() * 1e-4);
        let f = -km * q;
        let (f1, m1) = (
            f.fixed_rows::<3>(0).into_owned(),
            f.fixed_rows::<3>(3).into_owned(),
        );
        let (f2, m2) = (
            f.fixed_rows::<3>(6).into_owned(),
            f.fixed_rows::<3>(9).into_owned(),
        );
        let scale = f.amax();
        assert!((f1 + f2).amax() < 1e-12 * scale);
        assert!((m1 + p1.cross(&f1) + m2 + p2.cross(&f2)).amax() < 1e-12 * scale);
        // Body 2 is pushed along +n when delta > 0.
        let delta = m.deflection(&q);
        assert_relative_eq!(f2, m.line_of_action() * (k * delta), max_relative = 1e-12);

        // The torsional projection on the bodies' own axes equals H applied to a pure spin.
        let (a1, a2) = (Vector3::x(), Vector3::z());
        let t = m.torsional_coupling(&a1, &a2).unwrap();
        let mut spin = Vec12::zeros();
        spin.fixed_rows_mut::<3>(3).copy_from(&(a1 * 1e-3));
        spin.fixed_rows_mut::<3>(9).copy_from(&(a2 * 2e-3));
        assert_relative_eq!(
            m.deflection(&spin),
            t[0] * 1e-3 + t[1] * 2e-3,
            max_relative = 1e-12
        );
        assert!(GearMesh::new(Vector3::zeros(), o, p1, p2).is_err());
    }
}
