//! Gear kinds and the kinds of the pairs they form.
//!
//! A gear's `kind` is a word of the schema (`schema::GEAR_KINDS`); the checker turns it into
//! a [`GearKind`] once ([`GearKind::parse`]) and everything after it compares enums. A mesh
//! gets a [`PairKind`] from its two gears ([`PairKind::of`]); the rules that depend on the
//! kind of a pair (which angle leads the teeth, how hands relate, the ratio sign of a lumped
//! pair, how the axes must lie, where the line of action takes its directions from) are
//! methods here, called by the checker (`check::geometry`, `check::items`) and by lowering
//! (`lower::mesh`) alike.
//!
//! Adding a gear kind: its word in `schema::GEAR_KINDS`, its variant and its arm in
//! [`GearKind::parse`], and its arms in the `PairKind` methods below (the compiler lists
//! every match that needs one).

use std::fmt;

use crate::schema::GEAR_KINDS;

/// What kind of teeth a gear has (the `kind` of a `gear` item).
///
/// The variants are in the order of `schema::GEAR_KINDS`, whose words they print as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GearKind {
    /// Straight teeth on a cylinder: the schema's default kind (a test keeps them agreed).
    #[default]
    Spur,
    /// Helical teeth on a cylinder (the helix angle is the mesh's).
    Helical,
    /// A ring gear: teeth inside a cylinder, straight or helical.
    Internal,
    /// Teeth on the face of a disk, meshing with a cylindrical pinion.
    Face,
    /// Straight teeth on a cone.
    Bevel,
    /// Curved teeth on a cone (the spiral angle is the mesh's).
    SpiralBevel,
}

impl GearKind {
    /// Every kind, in the order of `schema::GEAR_KINDS`.
    pub const ALL: [GearKind; 6] = [
        GearKind::Spur,
        GearKind::Helical,
        GearKind::Internal,
        GearKind::Face,
        GearKind::Bevel,
        GearKind::SpiralBevel,
    ];

    /// The kind a schema word names; `None` for a word that is not a gear kind (the
    /// checker has already refused it against the schema).
    pub fn parse(word: &str) -> Option<GearKind> {
        match word {
            "spur" => Some(GearKind::Spur),
            "helical" => Some(GearKind::Helical),
            "internal" => Some(GearKind::Internal),
            "face" => Some(GearKind::Face),
            "bevel" => Some(GearKind::Bevel),
            "spiral_bevel" => Some(GearKind::SpiralBevel),
            _ => None,
        }
    }

    /// The word the schema and the outputs use for the kind.
    pub fn as_str(self) -> &'static str {
        GEAR_KINDS[self as usize]
    }

    /// Internal teeth (a ring gear).
    pub fn is_internal(self) -> bool {
        self == GearKind::Internal
    }

    /// Teeth on a cylinder (spur, helical, internal): the member whose axis leads the
    /// teeth of a face pair.
    pub fn is_cylindrical(self) -> bool {
        matches!(
            self,
            GearKind::Spur | GearKind::Helical | GearKind::Internal
        )
    }

    /// Kinds whose teeth may follow a helix, so that their pitch diameter is the
    /// transverse one `m_n z / cos(beta)` in a helical mesh: helical gears and ring gears.
    pub fn may_be_helical(self) -> bool {
        matches!(self, GearKind::Helical | GearKind::Internal)
    }
}

impl fmt::Display for GearKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // `pad`, so that width and alignment (`{:<12}` in reports) apply.
        f.pad(self.as_str())
    }
}

/// How the axes of a pair must lie, which sets how the checker finds the contact point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisLayout {
    /// Parallel axes at the sum (external) or difference (internal) of the pitch radii.
    Parallel,
    /// The pinion's axis meets the face gear's axis at right angles to it.
    FaceGear,
    /// The axes meet at the cone apex (bevel pairs).
    Intersecting,
}

/// Which member of a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Member {
    Pinion,
    Gear,
}

/// Where the line of action of a pair takes its directions from at the pitch point `c`
/// (`lower::mesh`'s module documentation has the formula).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PitchDirections {
    /// Bevel pairs: `rho` is the normal of the pitch cones at `c`, away from the pinion
    /// axis; the lead is the cone element from the apex through `c`; the pinion's hand.
    Cone,
    /// `rho` is `sign` times the radial direction of `member` at `c` (out of the pinion's
    /// teeth into the gear); the lead is `member`'s axis, and the hand is `member`'s.
    Cylinder { member: Member, sign: f64 },
}

/// The kind of a mesh, from the kinds of its two gears ([`PairKind::of`]). A pair is
/// named after the gear kind that sets its geometry (a spur pinion in a ring is an
/// `internal` pair, in a face gear a `face` pair), and prints as that kind's word.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairKind {
    Spur,
    Helical,
    Internal,
    Face,
    Bevel,
    SpiralBevel,
}

impl PairKind {
    /// The pair two gears form, or why they cannot mesh.
    pub fn of(pinion: GearKind, gear: GearKind) -> Result<PairKind, &'static str> {
        use GearKind as G;
        let bevel = |k: GearKind| matches!(k, G::Bevel | G::SpiralBevel);
        Ok(match (pinion, gear) {
            (G::Internal, G::Internal) => return Err("both have internal teeth"),
            (G::Face, G::Face) => {
                return Err("a face gear meshes with a cylindrical pinion, not another face gear")
            }
            (G::Spur, G::Spur) => PairKind::Spur,
            (G::Helical, G::Helical) => PairKind::Helical,
            (G::Spur | G::Helical, G::Internal) | (G::Internal, G::Spur | G::Helical) => {
                PairKind::Internal
            }
            (G::Spur | G::Helical, G::Face) => PairKind::Face,
            // The placement rules (contact point at the pinion's pitch radius off the face
            // gear's axis, the pinion at the face gear's pitch radius) read the face gear
            // as the mesh's `gear`; the other order was checked against the wrong radius.
            (G::Face, G::Spur | G::Helical) => return Err("the face gear is given as the pinion"),
            (a, b) if bevel(a) && bevel(b) => {
                if a != b {
                    return Err("a straight bevel gear cannot mesh with a spiral bevel gear");
                }
                if a == G::Bevel {
                    PairKind::Bevel
                } else {
                    PairKind::SpiralBevel
                }
            }
            (G::Spur, G::Helical) | (G::Helical, G::Spur) => {
                return Err("straight spur teeth do not mesh with helical teeth")
            }
            (a, b) if bevel(a) || bevel(b) => {
                return Err("a bevel gear meshes only with a bevel gear")
            }
            _ => return Err("these kinds do not mesh"),
        })
    }

    /// What to do about two gears that [`PairKind::of`] refuses.
    pub fn pairing_help(pinion: GearKind, gear: GearKind) -> &'static str {
        use GearKind as G;
        match (pinion, gear) {
            (G::Internal, G::Internal) => {
                "a ring gear meshes with an external spur or helical pinion"
            }
            (G::Face, G::Face) => "mesh each face gear with a spur or helical pinion",
            (G::Face, G::Spur | G::Helical) => {
                "swap `pinion` and `gear`: the pinion is the spur or helical gear, the `gear` the face gear"
            }
            (G::Spur, G::Helical) | (G::Helical, G::Spur) => {
                "make both gears `kind = helical` (with a `helix_angle` on the mesh), or both spur"
            }
            _ => "check the `kind` of both gears",
        }
    }

    /// The gear kind the pair is named after.
    pub fn gear_kind(self) -> GearKind {
        match self {
            PairKind::Spur => GearKind::Spur,
            PairKind::Helical => GearKind::Helical,
            PairKind::Internal => GearKind::Internal,
            PairKind::Face => GearKind::Face,
            PairKind::Bevel => GearKind::Bevel,
            PairKind::SpiralBevel => GearKind::SpiralBevel,
        }
    }

    /// The word the outputs use for the pair.
    pub fn as_str(self) -> &'static str {
        self.gear_kind().as_str()
    }

    /// Bevel and spiral bevel pairs (conical members, virtual spur gears `z / cos(delta)`).
    pub fn is_bevel(self) -> bool {
        matches!(self, PairKind::Bevel | PairKind::SpiralBevel)
    }

    /// The mesh property that gives the angle of the teeth to the lead direction: the
    /// spiral angle of a spiral bevel pair, the helix angle of a helical, internal or face
    /// pair; none for straight spur and bevel teeth.
    pub fn lead_angle_property(self) -> Option<&'static str> {
        match self {
            PairKind::SpiralBevel => Some("spiral_angle"),
            PairKind::Bevel | PairKind::Spur => None,
            PairKind::Helical | PairKind::Internal | PairKind::Face => Some("helix_angle"),
        }
    }

    /// Whether the helix angle turns the normal pressure angle into a transverse one for
    /// the base radius (helical and internal pairs; a face pair's gear has no transverse
    /// section of its own).
    pub fn has_transverse_helix(self) -> bool {
        matches!(self, PairKind::Helical | PairKind::Internal)
    }

    /// How the hands of a pair with leading teeth relate: `+1` the same hand (internal
    /// pairs), `-1` opposite hands (external, face and spiral bevel pairs).
    pub fn hand_relation(self) -> i8 {
        if self == PairKind::Internal {
            1
        } else {
            -1
        }
    }

    /// Sign of the speed ratio of a pair whose gears are not placed in space: an external
    /// pair turns the other way, an internal pair and a face gear below its pinion
    /// (`lower_side`) the same way.
    pub fn unplaced_ratio_sign(self, lower_side: bool) -> f64 {
        match self {
            PairKind::Internal => 1.0,
            PairKind::Face if lower_side => 1.0,
            _ => -1.0,
        }
    }

    /// How the axes of the pair must lie.
    pub fn axis_layout(self) -> AxisLayout {
        match self {
            PairKind::Spur | PairKind::Helical | PairKind::Internal => AxisLayout::Parallel,
            PairKind::Face => AxisLayout::FaceGear,
            PairKind::Bevel | PairKind::SpiralBevel => AxisLayout::Intersecting,
        }
    }

    /// Where the line of action takes its directions from, given the pinion's kind: the
    /// cylindrical member leads (the pinion, unless a face gear is the pinion), and `rho`
    /// points out of the pinion's teeth, i.e. inward on a ring pinion or on the gear.
    pub fn pitch_directions(self, pinion: GearKind) -> PitchDirections {
        match self {
            PairKind::Bevel | PairKind::SpiralBevel => PitchDirections::Cone,
            PairKind::Face if !pinion.is_cylindrical() => PitchDirections::Cylinder {
                member: Member::Gear,
                sign: -1.0,
            },
            _ => PitchDirections::Cylinder {
                member: Member::Pinion,
                sign: if pinion.is_internal() { -1.0 } else { 1.0 },
            },
        }
    }
}

impl fmt::Display for PairKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_reads_and_prints_as_its_schema_word() {
        assert_eq!(GearKind::ALL.len(), GEAR_KINDS.len());
        for (k, word) in GearKind::ALL.iter().zip(GEAR_KINDS) {
            assert_eq!(k.as_str(), *word);
            assert_eq!(GearKind::parse(word), Some(*k));
        }
        assert_eq!(GearKind::parse("hypoid"), None);
        assert_eq!(format!("[{:<9}]", GearKind::SpiralBevel), "[spiral_bevel]");
        assert_eq!(format!("[{:<9}]", PairKind::Face), "[face     ]");
    }

    #[test]
    fn the_default_kind_is_the_schema_default() {
        let gear = crate::schema::kind("gear").expect("the schema has gears");
        let kind = gear.props.iter().find(|p| p.name == "kind");
        let default = kind.and_then(|p| p.default).and_then(GearKind::parse);
        assert_eq!(default, Some(GearKind::default()));
    }

    #[test]
    fn pairs_are_named_after_the_kind_that_sets_their_geometry() {
        use GearKind as G;
        assert_eq!(PairKind::of(G::Spur, G::Internal), Ok(PairKind::Internal));
        assert_eq!(
            PairKind::of(G::Internal, G::Helical),
            Ok(PairKind::Internal)
        );
        assert_eq!(PairKind::of(G::Spur, G::Face), Ok(PairKind::Face));
        // The face gear as the pinion was placed against the spur pinion's pitch radius.
        assert!(PairKind::of(G::Face, G::Spur).is_err());
        assert_eq!(
            PairKind::of(G::SpiralBevel, G::SpiralBevel),
            Ok(PairKind::SpiralBevel)
        );
        assert!(PairKind::of(G::Bevel, G::SpiralBevel).is_err());
        assert!(PairKind::of(G::Spur, G::Bevel).is_err());
        assert!(PairKind::of(G::Internal, G::Face).is_err());
        for k in GearKind::ALL {
            if let Ok(p) = PairKind::of(k, k) {
                assert_eq!(p.gear_kind(), k);
            }
        }
    }
}
