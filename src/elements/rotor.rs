//! Rigid rotor (disk or gear body) at one node: 6x6 mass and gyroscopic matrices.
//!
//! The body spins about the node's local `+z` at `Omega`; its centre of mass is at the node.
//! Kinetic energy (paper 000, rotor element, and Friswell et al. 2010 eq. 5.7):
//! `T = m (x'^2 + y'^2 + z'^2)/2 + J_d (rx'^2 + ry'^2)/2 + J_p (Omega + rz')^2/2 - J_p Omega ry' rx`.
//! Lagrange's equations give `M q'' + Omega G q' = f` with
//! `M = diag(m, m, m, J_d, J_d, J_p)` and the only nonzero gyroscopic entries
//! `G[rx, ry] = +J_p`, `G[ry, rx] = -J_p` (the same as ROSS's disk). With these signs the
//! tilt whirl of a free spinning disk, `omega = J_p Omega / J_d`, is forward (in the sense of
//! the spin), which the tests check on the eigenvector.

#[cfg(test)]
use std::f64::consts::PI;

#[cfg(test)]
use super::{non_negative, positive, ElementError};
use super::{Mat6, RX, RY, RZ, X, Y, Z};

#[cfg(test)]
/// Annular disk (ring) geometry for [`RigidRotor::from_disk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskGeometry {
    /// Outer diameter (m).
    pub od: f64,
    /// Bore diameter (m); 0 for a solid disk.
    pub id: f64,
    /// Axial width (m).
    pub width: f64,
}

/// Rigid body with mass, diametral and polar moments of inertia about its centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidRotor {
    /// Mass m (kg).
    pub mass: f64,
    /// Diametral moment of inertia J_d (kg m^2), about any axis through the centre
    /// perpendicular to the spin axis.
    pub jd: f64,
    /// Polar moment of inertia J_p (kg m^2), about the spin axis.
    pub jp: f64,
}

impl RigidRotor {
    #[cfg(test)]
    /// Checked constructor (mass > 0; inertias >= 0, so a point mass is allowed).
    pub fn new(mass: f64, jd: f64, jp: f64) -> Result<Self, ElementError> {
        Ok(Self {
            mass: positive("rotor mass", mass)?,
            jd: non_negative("diametral inertia", jd)?,
            jp: non_negative("polar inertia", jp)?,
        })
    }

    #[cfg(test)]
    /// Homogeneous annular disk (a cylinder with a bore) of density `rho`:
    /// * `m = rho pi (od^2 - id^2) w / 4`
    /// * `J_p = m (od^2 + id^2) / 8` (i.e. `m (R^2 + r^2)/2`)
    /// * `J_d = m (od^2 + id^2) / 16 + m w^2 / 12` (i.e. `m (3(R^2 + r^2) + w^2)/12`), about the
    ///   mid-plane diameter. The `w^2` term is what makes `J_d` differ from `J_p / 2`.
    pub fn from_disk(geom: DiskGeometry, rho: f64) -> Result<Self, ElementError> {
        let od = positive("disk outer diameter", geom.od)?;
        let id = non_negative("disk bore", geom.id)?;
        let w = positive("disk width", geom.width)?;
        let rho = positive("disk density", rho)?;
        if id >= od {
            return Err(ElementError::BadBore { od, id });
        }
        let sq = od * od + id * id;
        let m = rho * PI * (od * od - id * id) * w / 4.0;
        Self::new(m, m * sq / 16.0 + m * w * w / 12.0, m * sq / 8.0)
    }

    /// `diag(m, m, m, J_d, J_d, J_p)`.
    pub fn mass_matrix(&self) -> Mat6 {
        let mut m = Mat6::zeros();
        for d in [X, Y, Z] {
            m[(d, d)] = self.mass;
        }
        m[(RX, RX)] = self.jd;
        m[(RY, RY)] = self.jd;
        m[(RZ, RZ)] = self.jp;
        m
    }

    /// Gyroscopic matrix per rad/s of spin about local `+z`: `G[rx, ry] = J_p = -G[ry, rx]`.
    pub fn gyroscopic(&self) -> Mat6 {
        let mut g = Mat6::zeros();
        g[(RX, RY)] = self.jp;
        g[(RY, RX)] = -self.jp;
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Complex, Matrix4};

    #[test]
    fn disk_matches_ross_reference() {
        // tests/data/ross_rotor.json, disks at nodes 2 and 4: steel ring width 0.07 m,
        // bore 0.05 m, od 0.28 m, rho 7810 -> m 32.58972765304033, Jd 0.17808928257067666,
        // Jp 0.32956362089137037.
        let geom = DiskGeometry {
            od: 0.28,
            id: 0.05,
            width: 0.07,
        };
        let d = RigidRotor::from_disk(geom, 7810.0).unwrap();
        assert_relative_eq!(d.mass, 32.58972765304033, max_relative = 1e-13);
        assert_relative_eq!(d.jd, 0.17808928257067666, max_relative = 1e-13);
        assert_relative_eq!(d.jp, 0.32956362089137037, max_relative = 1e-13);
        // Thin disk: J_d -> J_p / 2.
        let thin = RigidRotor::from_disk(
            DiskGeometry {
                width: 1e-6,
                ..geom
            },
            7810.0,
        )
        .unwrap();
        assert_relative_eq!(thin.jd, thin.jp / 2.0, max_relative = 1e-9);
        assert!(RigidRotor::from_disk(DiskGeometry { id: 0.3, ..geom }, 7810.0).is_err());
        assert!(RigidRotor::new(-1.0, 0.0, 0.0).is_err());
    }

    #[test]
    fn matrices_and_forward_whirl() {
        let d = RigidRotor::new(10.0, 0.2, 0.3).unwrap();
        let (m, g) = (d.mass_matrix(), d.gyroscopic());
        assert_relative_eq!(m, m.transpose());
        assert_relative_eq!(g, -g.transpose());
        assert_relative_eq!(
            m.trace(),
            3.0 * 10.0 + 2.0 * 0.2 + 0.3,
            max_relative = 1e-15
        );

        // Free tilt of a spinning disk: state [rx, ry, rx', ry'], J_d q'' + Omega G q' = 0.
        // Eigenvalues 0, 0, +-i J_p Omega / J_d (Friswell et al. 2010, section 3.5).
        let omega = 100.0;
        let (jd, jp) = (d.jd, d.jp);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, 0.0, -omega * g[(RX, RY)] / jd,
            0.0, 0.0, -omega * g[(RY, RX)] / jd, 0.0,
        );
        let w = a
            .complex_eigenvalues()
            .iter()
            .map(|l| l.im)
            .fold(f64::MIN, f64::max);
        assert_relative_eq!(w, jp * omega / jd, max_relative = 1e-12);
        // Eigenvector of lambda = +i w is (rx, ry) = (1, -i), i.e. rx = cos wt, ry = sin wt:
        // the tilt vector turns counter-clockwise about +z, the sense of the spin (forward).
        // Check (lambda^2 J_d + lambda Omega G) v = 0 with the code's G.
        let lam = Complex::new(0.0, w);
        let v = [Complex::new(1.0, 0.0), Complex::new(0.0, -1.0)];
        for (row, dof) in [RX, RY].into_iter().enumerate() {
            let mut r = lam * lam * jd * v[row];
            for (col, dof2) in [RX, RY].into_iter().enumerate() {
                r += lam * omega * g[(dof, dof2)] * v[col];
            }
            assert!(r.norm() < 1e-9 * (w * w * jd), "residual {r}");
        }
    }
}
