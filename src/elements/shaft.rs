//! Timoshenko shaft (beam) element: 2 nodes, 12 DOF, circular solid or hollow section.
//!
//! # Frame and sign conventions
//! Local frame: `z` along the element from node 1 (`z = 0`) to node 2 (`z = L`); spin about `+z`.
//! Node DOFs `[x, y, z, rx, ry, rz]`, element DOFs node 1 then node 2.
//!
//! Rotations are rotation-vector components. A rigid rotation `theta` moves a point at offset
//! `r` by `theta x r`, so along the axis (`r = z e_z`):
//! * `ry = +dx/dz` (rotation about `+y` tips the axis towards `+x`);
//! * `rx = -dy/dz` (rotation about `+x` tips the axis towards `-y`).
//!
//! Shear strains are `gamma_xz = x' - ry` and `gamma_yz = y' + rx`, matching the potential
//! energy printed in paper 000 (`(x' - theta_y)^2 + (y' + theta_x)^2`) and ROSS's `alpha`
//! (about x, "bending in the yz plane") and `beta` (about y, "xz plane").
//!
//! The matrices are built from one planar Timoshenko element with DOFs `[w1, s1, w2, s2]`
//! (`s` = the bending rotation that equals `+w'` in Euler-Bernoulli theory). The x-z plane maps
//! `[x, ry]` to `[w, s]` directly; the y-z plane maps `[y, -rx]` to `[w, s]`, i.e. every entry
//! that couples an `rx` DOF with a translation picks up a minus sign. Writing the two planes
//! through one planar matrix and a sign vector keeps the sign flip in exactly one place.
//!
//! # Matrices
//! Bending (both planes), with `phi = 12 E I / (kappa G A L^2)`, the consistent Timoshenko
//! matrices of Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines* (2010),
//! section 5.4 (the same as ROSS's cylindrical element, which is Genta's conical element with the
//! taper terms zero): stiffness, translational mass, rotary-inertia mass. Axial bar and torsion
//! use linear shape functions (consistent mass `rho A L/6 [2 1; 1 2]`, `rho J L/6 [2 1; 1 2]`).
//!
//! Gyroscopic matrix per rad/s: the spinning section has polar inertia `rho J = 2 rho I` per unit
//! length and contributes `2 rho I Omega (rx_dot delta ry - ry_dot delta rx)`-type terms, so
//! `G = 2 rho I \int (d rx/dq)^T (d ry/dq) dz` minus its transpose: it is twice the rotary-inertia
//! matrix, placed in the x-z/y-z cross blocks with the `rx` sign flip. For a rigid rotor this
//! reduces to `G[rx, ry] = +J_p`, the same convention as [`crate::elements::rotor`], and gives
//! forward whirl (in the sense of the spin) for the higher-frequency branch.
//!
//! # Shear coefficient
//! ROSS (3.1) defaults to Cowper's (1966) hollow-circle formula; the peer reference in
//! `tests/data/ross_rotor.json` was computed with it (its `kappa = 0.88630636` is Cowper's
//! solid value at `nu = 0.29926`). Hutchinson's (2001) formula is available too; see
//! [`ShearModel`].

use nalgebra::Matrix4;
use std::f64::consts::PI;

use super::{non_negative, positive, ElementError, Mat12};

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub e: f64,
    /// Shear modulus G (Pa).
    pub g: f64,
    /// Density (kg/m^3).
    pub rho: f64,
}

impl Material {
    /// Checked constructor.
    pub fn new(e: f64, g: f64, rho: f64) -> Result<Self, ElementError> {
        Ok(Self {
            e: positive("Young's modulus", e)?,
            g: positive("shear modulus", g)?,
            rho: positive("density", rho)?,
        })
    }

    /// Poisson's ratio derived as `E / (2 G) - 1` (how ROSS derives it; the material is given by
    /// E and G, so the shear coefficient must use this value to match).
    pub fn poisson(&self) -> f64 {
        self.e / (2.0 * self.g) - 1.0
    }
}

/// Circular cross-section: solid (`id = 0`) or hollow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftSection {
    /// Outer diameter (m).
    pub od: f64,
    /// Inner diameter (m); 0 for a solid shaft.
    pub id: f64,
}

impl ShaftSection {
    /// Solid circular section.
    pub fn solid(od: f64) -> Result<Self, ElementError> {
        Self::hollow(od, 0.0)
    }

    /// Hollow circular section; needs `0 <= id < od`.
    pub fn hollow(od: f64, id: f64) -> Result<Self, ElementError> {
        let s = Self { od, id };
        s.validate()?;
        Ok(s)
    }

    /// Checks `od > 0` and `0 <= id < od`.
    pub fn validate(&self) -> Result<(), ElementError> {
        positive("outer diameter", self.od)?;
        non_negative("inner diameter", self.id)?;
        if self.id >= self.od {
            return Err(ElementError::BadBore {
                od: self.od,
                id: self.id,
            });
        }
        Ok(())
    }

    /// Area `pi (od^2 - id^2) / 4`.
    pub fn area(&self) -> f64 {
        PI * (self.od.powi(2) - self.id.powi(2)) / 4.0
    }

    /// Second moment of area about a diameter, `pi (od^4 - id^4) / 64`.
    pub fn second_moment(&self) -> f64 {
        PI * (self.od.powi(4) - self.id.powi(4)) / 64.0
    }

    /// Polar moment of area `J = 2 I` (exact torsion constant for a circular tube).
    pub fn polar_moment(&self) -> f64 {
        2.0 * self.second_moment()
    }

    /// Bore ratio `m = id / od`.
    pub fn bore_ratio(&self) -> f64 {
        self.id / self.od
    }
}

/// How the shear deformation of the element is modelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShearModel {
    /// No shear deformation (`phi = 0`): Euler-Bernoulli bending (Rayleigh beam if
    /// `rotary_inertia` is on).
    #[cfg(test)]
    Rigid,
    /// Cowper (1966) for a circular tube, with `m = id/od`:
    /// `kappa = 6 (1+nu) (1+m^2)^2 / ((7+6nu)(1+m^2)^2 + (20+12nu) m^2)`.
    /// ROSS's default, so the one the ROSS reference needs. Solid: `6(1+nu)/(7+6nu)`.
    Cowper,
    /// Hutchinson (2001) for a circular tube:
    /// `kappa = 6 (1+nu)^2 (1+m^2)^2 / ((7+12nu+4nu^2)(1+m^2)^2 + 4(5+6nu+2nu^2) m^2)`.
    /// Solid: `6(1+nu)^2/(7+12nu+4nu^2)` (0.925 at nu = 0.3, against Cowper's 0.886).
    /// Note: ROSS 3.1's `shear_method_calc="hutchinson"` has `(1+nu)` to the first power in the
    /// numerator (0.71 for a solid steel shaft); this is Hutchinson's published form.
    #[cfg(test)]
    Hutchinson,
}

impl ShearModel {
    /// Shear coefficient for `section` at Poisson's ratio `nu`; `None` for [`ShearModel::Rigid`].
    pub fn kappa(&self, section: &ShaftSection, nu: f64) -> Option<f64> {
        let m2 = section.bore_ratio().powi(2);
        let s = (1.0 + m2).powi(2);
        match *self {
            #[cfg(test)]
            ShearModel::Rigid => None,
            ShearModel::Cowper => {
                Some(6.0 * (1.0 + nu) * s / ((7.0 + 6.0 * nu) * s + (20.0 + 12.0 * nu) * m2))
            }
            #[cfg(test)]
            ShearModel::Hutchinson => Some(
                6.0 * (1.0 + nu).powi(2) * s
                    / ((7.0 + 12.0 * nu + 4.0 * nu * nu) * s
                        + 4.0 * (5.0 + 6.0 * nu + 2.0 * nu * nu) * m2),
            ),
        }
    }
}

/// DOF indices of the x-z bending plane in planar order `[w1, s1, w2, s2]` = `[x1, ry1, x2, ry2]`.
const XZ: [usize; 4] = [0, 4, 6, 10];
/// Planar-to-element signs for the x-z plane: `s = +ry`.
const XZ_SIGN: [f64; 4] = [1.0, 1.0, 1.0, 1.0];
/// DOF indices of the y-z bending plane in planar order: `[y1, rx1, y2, rx2]`.
const YZ: [usize; 4] = [1, 3, 7, 9];
/// Planar-to-element signs for the y-z plane: `s = -rx`.
const YZ_SIGN: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
/// Axial DOFs.
const AXIAL: [usize; 2] = [2, 8];
/// Torsional DOFs.
const TORSION: [usize; 2] = [5, 11];

/// Uniform Timoshenko shaft element. Build with [`ShaftElement::new`] (Timoshenko with Cowper's
/// shear coefficient and rotary inertia, as ROSS), then change `shear` / `rotary_inertia` for the
/// simpler theories. The fields are public so a model can be inspected; [`ShaftElement::validate`]
/// re-checks them after an edit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftElement {
    /// Element length L (m).
    pub length: f64,
    /// Cross-section.
    pub section: ShaftSection,
    /// Material.
    pub material: Material,
    /// Shear-deformation model.
    pub shear: ShearModel,
    /// Whether the mass matrix carries the rotary inertia of the sections in bending.
    /// (The gyroscopic matrix always uses the polar inertia: spinning sections have it whether
    /// or not their tilting inertia is kept.)
    pub rotary_inertia: bool,
}

impl ShaftElement {
    /// Timoshenko element: Cowper shear coefficient, rotary inertia on.
    pub fn new(
        length: f64,
        section: ShaftSection,
        material: Material,
    ) -> Result<Self, ElementError> {
        let s = Self {
            length,
            section,
            material,
            shear: ShearModel::Cowper,
            rotary_inertia: true,
        };
        s.validate()?;
        Ok(s)
    }

    #[cfg(test)]
    /// Euler-Bernoulli element (no shear, no rotary inertia), for slender-beam checks.
    pub fn euler_bernoulli(
        length: f64,
        section: ShaftSection,
        material: Material,
    ) -> Result<Self, ElementError> {
        let mut s = Self::new(length, section, material)?;
        s.shear = ShearModel::Rigid;
        s.rotary_inertia = false;
        Ok(s)
    }

    /// Checks geometry, material and shear coefficient.
    pub fn validate(&self) -> Result<(), ElementError> {
        positive("element length", self.length)?;
        self.section.validate()?;
        Material::new(self.material.e, self.material.g, self.material.rho)?;
        if let Some(k) = self.kappa() {
            positive("shear coefficient", k)?;
        }
        Ok(())
    }

    /// Shear coefficient in use (`None` without shear deformation).
    pub fn kappa(&self) -> Option<f64> {
        self.shear.kappa(&self.section, self.material.poisson())
    }

    /// Shear parameter `phi = 12 E I / (kappa G A L^2)`; 0 without shear deformation.
    pub fn phi(&self) -> f64 {
        match self.kappa() {
            None => 0.0,
            Some(k) => {
                12.0 * self.material.e * self.section.second_moment()
                    / (k * self.material.g * self.section.area() * self.length.powi(2))
            }
        }
    }

    /// Consistent mass matrix: translational + (optional) rotary inertia in bending, axial and
    /// torsional consistent bar matrices.
    pub fn mass(&self) -> Mat12 {
        let (l, phi) = (self.length, self.phi());
        let rho = self.material.rho;
        let a = self.section.area();
        let i = self.section.second_moment();
        let mut planar = planar_translational_mass(rho * a, l, phi);
        if self.rotary_inertia {
            planar += planar_rotary_mass(rho * i, l, phi);
        }
        let mut m = bending(&planar);
        add_bar(&mut m, AXIAL, rho * a * l / 6.0 * 2.0, rho * a * l / 6.0);
        let jt = rho * self.section.polar_moment() * l / 6.0;
        add_bar(&mut m, TORSION, 2.0 * jt, jt);
        m
    }

    /// Stiffness matrix: Timoshenko bending in both planes, `EA/L` bar, `GJ/L` torsion.
    pub fn stiffness(&self) -> Mat12 {
        let (l, phi) = (self.length, self.phi());
        let (e, g) = (self.material.e, self.material.g);
        let mut k = bending(&planar_stiffness(e * self.section.second_moment(), l, phi));
        let ka = e * self.section.area() / l;
        add_bar(&mut k, AXIAL, ka, -ka);
        let kt = g * self.section.polar_moment() / l;
        add_bar(&mut k, TORSION, kt, -kt);
        k
    }

    /// Gyroscopic matrix per rad/s of spin about local `+z` (skew-symmetric). Enters as
    /// `Omega G q'` on the left-hand side.
    pub fn gyroscopic(&self) -> Mat12 {
        let r = planar_rotary_mass(
            self.material.rho * self.section.second_moment(),
            self.length,
            self.phi(),
        );
        let mut g = Mat12::zeros();
        for (a, (&xa, &ya)) in XZ.iter().zip(YZ.iter()).enumerate() {
            for (b, (&xb, &yb)) in XZ.iter().zip(YZ.iter()).enumerate() {
                // ry-type (x-z) rows against rx-type (y-z) columns, and the transpose with a
                // minus sign: G_{xz,yz} = 2 R S_yz, G_{yz,xz} = -2 S_yz R.
                g[(xa, yb)] = 2.0 * r[(a, b)] * YZ_SIGN[b];
                g[(ya, xb)] = -2.0 * YZ_SIGN[a] * r[(a, b)];
            }
        }
        g
    }

    /// Stiffness-proportional (material) damping `beta K`: hysteretic-like damping whose modal
    /// ratio grows with frequency, `zeta = beta omega / 2`. Rotating internal damping, which
    /// would add a skew circulatory term, is not modelled.
    pub fn damping(&self, beta: f64) -> Mat12 {
        self.stiffness() * beta
    }
}

/// Planar Timoshenko stiffness on `[w1, s1, w2, s2]` (Friswell et al. eq. 5.105 /
/// Przemieniecki): `EI / (L^3 (1+phi))` times the usual pattern with `(4+phi)`, `(2-phi)`.
fn planar_stiffness(ei: f64, l: f64, phi: f64) -> Matrix4<f64> {
    let c = ei / (l.powi(3) * (1.0 + phi));
    let (l2, a, b) = (l * l, 4.0 + phi, 2.0 - phi);
    #[rustfmt::skip]
    let k = Matrix4::new(
        12.0,    6.0 * l, -12.0,    6.0 * l,
        6.0 * l, a * l2,  -6.0 * l, b * l2,
        -12.0,  -6.0 * l,  12.0,   -6.0 * l,
        6.0 * l, b * l2,  -6.0 * l, a * l2,
    );
    k * c
}

/// Planar consistent translational mass of the Timoshenko element (Friswell et al. eq. 5.101,
/// `rho A L / (840 (1+phi)^2)` times polynomials in `phi`; `phi = 0` gives the classical
/// `rho A L/420 [156 22L 54 -13L; ...]`).
fn planar_translational_mass(rho_a: f64, l: f64, phi: f64) -> Matrix4<f64> {
    let p2 = phi * phi;
    let m1 = 312.0 + 588.0 * phi + 280.0 * p2;
    let m2 = (44.0 + 77.0 * phi + 35.0 * p2) * l;
    let m3 = 108.0 + 252.0 * phi + 140.0 * p2;
    let m4 = -(26.0 + 63.0 * phi + 35.0 * p2) * l;
    let m5 = (8.0 + 14.0 * phi + 7.0 * p2) * l * l;
    let m6 = -(6.0 + 14.0 * phi + 7.0 * p2) * l * l;
    #[rustfmt::skip]
    let m = Matrix4::new(
        m1,  m2,  m3,  m4,
        m2,  m5, -m4,  m6,
        m3, -m4,  m1, -m2,
        m4,  m6, -m2,  m5,
    );
    m * (rho_a * l / (840.0 * (1.0 + phi).powi(2)))
}

/// Planar consistent rotary-inertia mass of the Timoshenko element (Friswell et al. eq. 5.102,
/// `rho I / (30 L (1+phi)^2)` times polynomials in `phi`).
fn planar_rotary_mass(rho_i: f64, l: f64, phi: f64) -> Matrix4<f64> {
    let p2 = phi * phi;
    let r1 = 36.0;
    let r2 = (3.0 - 15.0 * phi) * l;
    let r3 = (4.0 + 5.0 * phi + 10.0 * p2) * l * l;
    let r4 = (-1.0 - 5.0 * phi + 5.0 * p2) * l * l;
    #[rustfmt::skip]
    let m = Matrix4::new(
        r1,   r2, -r1,  r2,
        r2,   r3, -r2,  r4,
        -r1, -r2,  r1, -r2,
        r2,   r4, -r2,  r3,
    );
    m * (rho_i / (30.0 * l * (1.0 + phi).powi(2)))
}

/// Places a planar bending matrix in both planes of a 12x12 element matrix.
fn bending(planar: &Matrix4<f64>) -> Mat12 {
    let mut out = Mat12::zeros();
    for (idx, sign) in [(XZ, XZ_SIGN), (YZ, YZ_SIGN)] {
        for (a, (&ia, &sa)) in idx.iter().zip(sign.iter()).enumerate() {
            for (b, (&ib, &sb)) in idx.iter().zip(sign.iter()).enumerate() {
                out[(ia, ib)] += sa * sb * planar[(a, b)];
            }
        }
    }
    out
}

/// Adds the 2x2 `[d o; o d]` bar pattern on DOFs `idx`.
fn add_bar(m: &mut Mat12, idx: [usize; 2], diag: f64, off: f64) {
    m[(idx[0], idx[0])] += diag;
    m[(idx[1], idx[1])] += diag;
    m[(idx[0], idx[1])] += off;
    m[(idx[1], idx[0])] += off;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::elements::test_support::{chain, generalized_eigenvalues, select, solve_static};
    use crate::elements::{Vec12, RX, RY, RZ, X, Y, Z};
    use approx::assert_relative_eq;
    use nalgebra::{DVector, SymmetricEigen};

    /// The ROSS steel of `tests/data/ross_rotor.json`.
    fn steel() -> Material {
        Material::new(211e9, 81.2e9, 7810.0).unwrap()
    }

    fn element() -> ShaftElement {
        ShaftElement::new(0.25, ShaftSection::hollow(0.05, 0.02).unwrap(), steel()).unwrap()
    }

    /// Rigid-body motions of an element along local z from 0 to L, about the point z = L/2:
    /// translations x, y, z and rotations about x, y, z (u = theta x (p - o)).
    fn rigid_modes(l: f64) -> [Vec12; 6] {
        let mut modes = [Vec12::zeros(); 6];
        for (k, mode) in modes.iter_mut().enumerate() {
            for (node, z) in [(0usize, -l / 2.0), (1, l / 2.0)] {
                let o = 6 * node;
                match k {
                    0..=2 => mode[o + k] = 1.0,
                    3 => {
                        // theta = e_x: u = e_x x (0,0,z) = (0, -z, 0)
                        mode[o + Y] = -z;
                        mode[o + RX] = 1.0;
                    }
                    4 => {
                        // theta = e_y: u = e_y x (0,0,z) = (z, 0, 0)
                        mode[o + X] = z;
                        mode[o + RY] = 1.0;
                    }
                    _ => mode[o + RZ] = 1.0,
                }
            }
        }
        modes
    }

    #[test]
    fn shear_coefficients_match_ross_reference_and_formulas() {
        // ross_rotor.json: shear_coefficient_derived 0.8863063567628116, phi_derived
        // 0.08795566502463055 for od 0.05, L 0.25 (Cowper, nu = E/2G - 1 = 0.2992610837).
        let e = ShaftElement::new(0.25, ShaftSection::solid(0.05).unwrap(), steel()).unwrap();
        assert_relative_eq!(
            e.material.poisson(),
            0.2992610837438423,
            max_relative = 1e-14
        );
        assert_relative_eq!(e.kappa().unwrap(), 0.8863063567628116, max_relative = 1e-13);
        assert_relative_eq!(e.phi(), 0.08795566502463055, max_relative = 1e-13);
        // Textbook solid-circle values at nu = 0.3: Cowper 6(1.3)/(8.8) = 0.886364,
        // Hutchinson 6(1.69)/(10.96) = 0.925182.
        let s = ShaftSection::solid(1.0).unwrap();
        assert_relative_eq!(
            ShearModel::Cowper.kappa(&s, 0.3).unwrap(),
            7.8 / 8.8,
            max_relative = 1e-14
        );
        assert_relative_eq!(
            ShearModel::Hutchinson.kappa(&s, 0.3).unwrap(),
            10.14 / 10.96,
            max_relative = 1e-14
        );
        // Thin-walled tube limit (m -> 1): Cowper 2(1+nu)/(4+3nu) (Cowper 1966, table 1).
        let t = ShaftSection::hollow(1.0, 0.999999).unwrap();
        assert_relative_eq!(
            ShearModel::Cowper.kappa(&t, 0.3).unwrap(),
            2.6 / 4.9,
            max_relative = 1e-6
        );
        assert!(ShaftSection::hollow(0.05, 0.05).is_err());
        assert!(ShaftElement::new(-1.0, s, steel()).is_err());
    }

    #[test]
    fn symmetry_definiteness_and_rigid_body_modes() {
        for el in [element(), {
            let mut e = element();
            e.shear = ShearModel::Rigid;
            e
        }] {
            let (m, k, g) = (el.mass(), el.stiffness(), el.gyroscopic());
            assert_relative_eq!(m, m.transpose(), max_relative = 1e-14);
            assert_relative_eq!(k, k.transpose(), max_relative = 1e-14);
            assert_relative_eq!(g, -g.transpose(), max_relative = 1e-14);
            assert!(m.cholesky().is_some(), "M must be positive definite");

            // Free-free K: exactly 6 zero eigenvalues, the rest positive.
            let ev = SymmetricEigen::new(k).eigenvalues;
            let kmax = ev.amax();
            let zeros = ev.iter().filter(|v| v.abs() < 1e-10 * kmax).count();
            assert_eq!(zeros, 6, "eigenvalues {ev}");
            assert!(ev.iter().all(|&v| v > -1e-10 * kmax));

            // ... and they are the rigid-body motions (this pins the rx/ry sign convention).
            let l = el.length;
            for r in rigid_modes(l) {
                assert!((k * r).amax() < 1e-9 * kmax, "K r = {}", k * r);
            }
            // A consistent mass matrix gives the exact rigid-body inertia: mass, and
            // rho A L^3/12 + rho I L (+ rotary) about the centre, rho J L in torsion.
            let r = rigid_modes(l);
            let (rho, a, i) = (
                el.material.rho,
                el.section.area(),
                el.section.second_moment(),
            );
            let tilt =
                rho * a * l.powi(3) / 12.0 + if el.rotary_inertia { rho * i * l } else { 0.0 };
            let expect = [
                rho * a * l,
                rho * a * l,
                rho * a * l,
                tilt,
                tilt,
                2.0 * rho * i * l,
            ];
            for (rk, e) in r.iter().zip(expect) {
                assert_relative_eq!(rk.dot(&(m * rk)), e, max_relative = 1e-12);
            }
            // Gyroscopic coupling of the rigid tilts equals the polar inertia, sign as a disk:
            // G[rx, ry] = +J_p.
            assert_relative_eq!(
                r[3].dot(&(g * r[4])),
                2.0 * rho * i * l,
                max_relative = 1e-12
            );
            // Material damping is beta K.
            assert_relative_eq!(el.damping(1e-4), k * 1e-4, max_relative = 1e-14);
        }
    }

    #[test]
    fn planes_are_mirror_images() {
        // Mapping (x, ry) -> (y, -rx) takes the x-z plane onto the y-z plane; K and M must be
        // invariant under that map (the rotation of the section by +90 deg about z).
        let el = element();
        let mut p = Mat12::zeros();
        for n in 0..2 {
            let o = 6 * n;
            // rotation by +90 deg about z: x -> y, y -> -x, rx -> ry, ry -> -rx
            p[(o + Y, o + X)] = 1.0;
            p[(o + X, o + Y)] = -1.0;
            p[(o + Z, o + Z)] = 1.0;
            p[(o + RY, o + RX)] = 1.0;
            p[(o + RX, o + RY)] = -1.0;
            p[(o + RZ, o + RZ)] = 1.0;
        }
        for mat in [el.mass(), el.stiffness(), el.gyroscopic()] {
            assert_relative_eq!(p * mat * p.transpose(), mat, epsilon = 1e-9 * mat.amax());
        }
    }

    /// Cantilever along z, `n` equal elements, node 0 clamped; returns tip DOFs under `load`
    /// applied at the tip DOF `dof`.
    fn cantilever_tip(el: &ShaftElement, n: usize, dof: usize, load: f64) -> DVector<f64> {
        let (k, _, _) = chain(&vec![*el; n]);
        let free: Vec<usize> = (6..6 * (n + 1)).collect();
        let mut f = DVector::zeros(6 * (n + 1));
        f[6 * n + dof] = load;
        let u = solve_static(&k, &f, &free);
        u.rows(6 * n, 6).into_owned()
    }

    #[test]
    fn cantilever_static_deflections() {
        // Reference: Timoshenko cantilever with tip load, P L^3/(3EI) + P L/(kappa G A),
        // tip rotation P L^2/(2EI) (shear adds none at a clamped-free tip); torsion T L/(GJ);
        // axial P L/(EA). The interdependent-interpolation element is exact for nodal loads,
        // so 5 elements must give these to rounding.
        let sec = ShaftSection::hollow(0.1, 0.06).unwrap();
        let total = 0.4;
        let n = 5;
        let el = ShaftElement::new(total / n as f64, sec, steel()).unwrap();
        let (e, g) = (el.material.e, el.material.g);
        let (a, i, j) = (sec.area(), sec.second_moment(), sec.polar_moment());
        let kappa = el.kappa().unwrap();
        let p = 1000.0;
        let bend = p * total.powi(3) / (3.0 * e * i);
        let shear = p * total / (kappa * g * a);
        assert!(
            shear / bend > 0.05,
            "thick beam: shear is {} of bending",
            shear / bend
        );
        let slope = p * total.powi(2) / (2.0 * e * i);

        let tip = cantilever_tip(&el, n, X, p);
        assert_relative_eq!(tip[X], bend + shear, max_relative = 1e-10);
        // +x load tips the axis towards +x: ry = +dx/dz.
        assert_relative_eq!(tip[RY], slope, max_relative = 1e-10);
        assert!(tip[RX].abs() < 1e-12 && tip[Y].abs() < 1e-12);

        let tip = cantilever_tip(&el, n, Y, p);
        assert_relative_eq!(tip[Y], bend + shear, max_relative = 1e-10);
        // +y load: rx = -dy/dz is negative.
        assert_relative_eq!(tip[RX], -slope, max_relative = 1e-10);

        let tip = cantilever_tip(&el, n, RZ, p);
        assert_relative_eq!(tip[RZ], p * total / (g * j), max_relative = 1e-10);
        let tip = cantilever_tip(&el, n, Z, p);
        assert_relative_eq!(tip[Z], p * total / (e * a), max_relative = 1e-10);

        // Euler-Bernoulli element: no shear term.
        let eb = ShaftElement::euler_bernoulli(total / n as f64, sec, steel()).unwrap();
        let tip = cantilever_tip(&eb, n, X, p);
        assert_relative_eq!(tip[X], bend, max_relative = 1e-10);
    }

    /// Pinned-pinned natural frequencies (rad/s) of `n` elements in the x-z plane: DOFs
    /// (x, ry) of every node, x removed at both ends.
    fn pinned_pinned_xz(el: &ShaftElement, n: usize) -> Vec<f64> {
        let (k, m, _) = chain(&vec![*el; n]);
        let dofs: Vec<usize> = (0..=n)
            .flat_map(|node| {
                let mut d = vec![6 * node + RY];
                if node != 0 && node != n {
                    d.push(6 * node + X);
                }
                d
            })
            .collect();
        generalized_eigenvalues(&select(&k, &dofs), &select(&m, &dofs))
            .into_iter()
            .map(f64::sqrt)
            .collect()
    }

    #[test]
    fn slender_pinned_pinned_matches_euler_bernoulli() {
        // Reference: omega_n = (n pi)^2 sqrt(EI / (rho A L^4)) (Euler-Bernoulli, pinned-pinned).
        let sec = ShaftSection::solid(0.02).unwrap();
        let total = 1.0; // L/d = 50
        let ne = 20;
        let el = ShaftElement::euler_bernoulli(total / ne as f64, sec, steel()).unwrap();
        let c = (el.material.e * sec.second_moment()
            / (el.material.rho * sec.area() * total.powi(4)))
        .sqrt();
        let w = pinned_pinned_xz(&el, ne);
        let w10 = pinned_pinned_xz(
            &ShaftElement::euler_bernoulli(total / 10.0, sec, steel()).unwrap(),
            10,
        );
        for (k, tol) in [1e-6, 1e-5, 5e-5, 2e-4].into_iter().enumerate() {
            let exact = ((k + 1) as f64 * PI).powi(2) * c;
            // Consistent-mass FE converges from above with error ~ h^4: 20 elements give
            // < 1e-6 on mode 1 and about 1.1e-4 on mode 4; halving h divides it by ~16.
            let rel = (w[k] - exact) / exact;
            eprintln!(
                "EB pinned-pinned mode {}: rel error {rel:.2e} (20 el)",
                k + 1
            );
            assert!(
                rel > 0.0 && rel < tol,
                "mode {}: {} vs {exact} ({rel:e})",
                k + 1,
                w[k]
            );
            let ratio = (w10[k] - exact) / (w[k] - exact);
            assert!(
                (14.0..18.0).contains(&ratio),
                "mode {}: ratio {ratio}",
                k + 1
            );
        }
        // The y-z plane (with its rx sign flip) gives the same spectrum.
        let (k, m, _) = chain(&vec![el; ne]);
        let dofs: Vec<usize> = (0..=ne)
            .flat_map(|node| {
                let mut d = vec![6 * node + RX];
                if node != 0 && node != ne {
                    d.push(6 * node + Y);
                }
                d
            })
            .collect();
        let wy: Vec<f64> = generalized_eigenvalues(&select(&k, &dofs), &select(&m, &dofs))
            .into_iter()
            .map(f64::sqrt)
            .collect();
        for (a, b) in w.iter().zip(&wy).take(6) {
            assert_relative_eq!(a, b, max_relative = 1e-10);
        }
    }

    /// Exact bending frequency (lower root) of a simply supported Timoshenko beam, mode `n`:
    /// `(rho^2 I/(kappa G)) w^4 - (rho A + rho I k^2 (1 + E/(kappa G))) w^2 + E I k^4 = 0`,
    /// `k = n pi / L` (Timoshenko 1921; e.g. Han, Benaroya & Wei, J. Sound Vib. 225 (1999)).
    fn timoshenko_ss(el: &ShaftElement, total: f64, n: usize) -> f64 {
        let (e, g, rho) = (el.material.e, el.material.g, el.material.rho);
        let (a, i) = (el.section.area(), el.section.second_moment());
        let kg = el.kappa().unwrap() * g;
        let k = n as f64 * PI / total;
        let qa = rho * rho * i / kg;
        let qb = rho * a + rho * i * k * k * (1.0 + e / kg);
        let qc = e * i * k.powi(4);
        ((qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)).sqrt()
    }

    #[test]
    fn thick_pinned_pinned_matches_exact_timoshenko() {
        // L/d = 4: shear and rotary inertia matter. Reference: exact simply supported
        // Timoshenko frequency (above), itself well below Euler-Bernoulli.
        let sec = ShaftSection::solid(0.1).unwrap();
        let total: f64 = 0.4;
        let c =
            (steel().e * sec.second_moment() / (steel().rho * sec.area() * total.powi(4))).sqrt();
        let errors = |ne: usize| -> Vec<f64> {
            let el = ShaftElement::new(total / ne as f64, sec, steel()).unwrap();
            let w = pinned_pinned_xz(&el, ne);
            (0..3)
                .map(|k| {
                    let exact = timoshenko_ss(&el, total, k + 1);
                    let euler = ((k + 1) as f64 * PI).powi(2) * c;
                    assert!(
                        exact < 0.95 * euler,
                        "mode {}: Timoshenko not below EB",
                        k + 1
                    );
                    (w[k] - exact) / exact
                })
                .collect()
        };
        let (e40, e80) = (errors(40), errors(80));
        eprintln!("Timoshenko pinned-pinned rel errors: 40 el {e40:?}, 80 el {e80:?}");
        // 80 elements: mode 1, 2, 3 within 1e-5, 1e-4, 3e-4 (measured 6.2e-6, 7.1e-5, 2.5e-4),
        // all from above. Convergence here is O(h^2), not the O(h^4) of the slender case: once
        // the element is much shorter than the beam is thick (phi >> 1) the interdependent
        // shape functions tend to linear ones. Halving h divides the error by ~4.
        for (k, tol) in [1e-5, 1e-4, 3e-4].into_iter().enumerate() {
            assert!(e80[k] > 0.0 && e80[k] < tol, "mode {}: {:e}", k + 1, e80[k]);
            let ratio = e40[k] / e80[k];
            assert!((3.5..4.5).contains(&ratio), "mode {}: ratio {ratio}", k + 1);
        }
        let ne = 20;
        let el = ShaftElement::new(total / ne as f64, sec, steel()).unwrap();
        let w = pinned_pinned_xz(&el, ne);
        // Euler-Bernoulli elements on the same thick beam overestimate.
        let eb = pinned_pinned_xz(
            &ShaftElement::euler_bernoulli(total / ne as f64, sec, steel()).unwrap(),
            ne,
        );
        assert!(eb[0] > 1.04 * w[0]);
        // Shear alone and rotary inertia alone each lower the frequency.
        let mut shear_only = el;
        shear_only.rotary_inertia = false;
        let mut rot_only = el;
        rot_only.shear = ShearModel::Rigid;
        let ws = pinned_pinned_xz(&shear_only, ne)[0];
        let wr = pinned_pinned_xz(&rot_only, ne)[0];
        assert!(w[0] < ws && ws < eb[0] && w[0] < wr && wr < eb[0]);
    }

    #[test]
    fn gyroscopic_matches_ross_pattern() {
        // Spot-check the signs against the layout of ROSS's 12-DOF cylindrical G (x row, y
        // column positive; x row, alpha column negative (3 - 15 phi); alpha-beta positive).
        let el = element();
        let g = el.gyroscopic();
        let c = 2.0 * el.material.rho * el.section.second_moment()
            / (210.0 * el.length * (1.0 + el.phi()).powi(2));
        let phi = el.phi();
        let l = el.length;
        assert_relative_eq!(g[(X, Y)], 252.0 * c, max_relative = 1e-13);
        assert_relative_eq!(
            g[(X, RX)],
            -(21.0 - 105.0 * phi) * l * c,
            max_relative = 1e-13
        );
        assert_relative_eq!(
            g[(RX, RY)],
            (28.0 + 35.0 * phi + 70.0 * phi * phi) * l * l * c,
            max_relative = 1e-13
        );
        assert_relative_eq!(g[(X, 6 + Y)], -252.0 * c, max_relative = 1e-13);
        assert_relative_eq!(
            g[(RX, 6 + RY)],
            -(7.0 + 35.0 * phi - 35.0 * phi * phi) * l * l * c,
            max_relative = 1e-13
        );
        // No gyroscopic action on axial or torsional DOFs.
        for d in [Z, RZ, 6 + Z, 6 + RZ] {
            assert_eq!(g.row(d).amax(), 0.0);
        }
    }
}
