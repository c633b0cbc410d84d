//! What each item kind may say: its properties, their types, dimensions, ranges,
//! defaults and documentation. The checker validates against this table and
//! `docs/language.md`'s property tables are written from it (a test keeps them in step).
//!
//! Architecture invariant: the schema is data. Cross-property rules (alternatives,
//! geometry, kinematics) live in `check`, not here.

use crate::units::Dim;

/// The form a property's value must take.
#[derive(Debug, Clone, Copy)]
pub enum Ty {
    /// A quantity of this dimension (`Dim::NONE` for a plain number).
    Qty(Dim),
    /// A whole number.
    Int,
    /// One of these words.
    Word(&'static [&'static str]),
    /// The name of an item of one of these kinds (`"node"` also matches shaft stations).
    Ref(&'static [&'static str]),
    /// A point or vector `[x, y, z]` of this dimension.
    Vec3(Dim),
    /// An axis: `x`, `y`, `z`, `-x`, ... or a vector `[a, b, c]` (normalised).
    Direction,
    /// A call to one of these constructors.
    Ctor(&'static [Ctor]),
    /// A list of values of one type.
    List(&'static Ty),
    /// A list of named entries `[name = value, ...]`; the names declare nodes.
    NamedList(&'static Ty),
    /// A string, such as a file name.
    Str,
    /// The first alternative whose form fits.
    Either(&'static [Ty]),
}

/// Admissible values, in SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    Any,
    /// > 0
    Positive,
    /// >= 0
    NonNegative,
    /// (lo, hi), both exclusive
    Open(f64, f64),
    /// [lo, hi)
    HalfOpen(f64, f64),
    /// >= lo
    AtLeast(f64),
}

impl Range {
    pub fn admits(self, v: f64) -> bool {
        match self {
            Range::Any => v.is_finite(),
            Range::Positive => v > 0.0,
            Range::NonNegative => v >= 0.0,
            Range::Open(lo, hi) => v > lo && v < hi,
            Range::HalfOpen(lo, hi) => v >= lo && v < hi,
            Range::AtLeast(lo) => v >= lo,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Req {
    Required,
    Optional,
}

#[derive(Debug, Clone, Copy)]
pub struct Prop {
    pub name: &'static str,
    pub ty: Ty,
    pub req: Req,
    pub range: Range,
    /// Text of the default, as it would be written (`"20 deg"`), if any.
    pub default: Option<&'static str>,
    pub doc: &'static str,
}

#[derive(Debug, Clone, Copy)]
pub struct Ctor {
    pub name: &'static str,
    pub args: &'static [Prop],
    pub doc: &'static str,
}

#[derive(Debug, Clone, Copy)]
pub struct Kind {
    pub name: &'static str,
    pub props: &'static [Prop],
    pub doc: &'static str,
}

/// The magnitudes a machine's properties have, by dimension (inclusive bounds): a value
/// outside is admitted (a rigid link may be modelled as a very stiff one) but warned about
/// (`W1006`), since a typo of a few orders of magnitude otherwise shows only as a solver
/// failing far downstream. `None`: no bounds for this dimension.
pub fn plausible(dim: Dim) -> Option<(f64, f64)> {
    if dim == Dim::DENSITY {
        // Solids: from foams (~10 kg/m^3) down to 1, up to osmium (22.6e3) with margin.
        Some((1.0, 1e5))
    } else if dim == Dim::STIFFNESS || dim == Dim::TORSIONAL_STIFFNESS {
        // Gear meshes ~1e8-1e10 N/m, bearings up to ~1e10; 1e14 is four decades stiffer.
        Some((0.0, 1e14))
    } else if dim == Dim::MASS || dim == Dim::INERTIA {
        // 10000 t, or 1e7 kg*m^2: beyond the largest turbine trains.
        Some((0.0, 1e7))
    } else {
        None
    }
}

const fn p(name: &'static str, ty: Ty, doc: &'static str) -> Prop {
    Prop {
        name,
        ty,
        req: Req::Optional,
        range: Range::Any,
        default: None,
        doc,
    }
}
const fn req(name: &'static str, ty: Ty, range: Range, doc: &'static str) -> Prop {
    Prop {
        name,
        ty,
        req: Req::Required,
        range,
        default: None,
        doc,
    }
}
const fn opt(name: &'static str, ty: Ty, range: Range, doc: &'static str) -> Prop {
    Prop {
        name,
        ty,
        req: Req::Optional,
        range,
        default: None,
        doc,
    }
}
const fn def(
    name: &'static str,
    ty: Ty,
    range: Range,
    default: &'static str,
    doc: &'static str,
) -> Prop {
    Prop {
        name,
        ty,
        req: Req::Optional,
        range,
        default: Some(default),
        doc,
    }
}

/// Defaults that the code reads as numbers and the schema shows as text, each written
/// once: `NAME` is the value (in the unit of the text), `NAME_TEXT` the schema's default
/// (what `docs/language.md` prints and the checker fills in). A reader that falls back on
/// a default uses `NAME`, never its own literal.
pub mod defaults {
    /// `NAME: TYPE, NAME_TEXT = VALUE "UNIT"`: the constant and its schema text from one
    /// literal.
    macro_rules! shared {
        ($(#[$doc:meta])* $name:ident: $ty:ty, $text:ident = $value:literal $unit:literal) => {
            $(#[$doc])*
            pub const $name: $ty = $value as $ty;
            #[doc = concat!("The schema's text of [`", stringify!($name), "`].")]
            pub const $text: &str = concat!($value, $unit);
        };
    }
    shared!(
        /// Normal pressure angle of a mesh, in degrees.
        PRESSURE_ANGLE_DEG: f64, PRESSURE_ANGLE_TEXT = 20 " deg"
    );
    shared!(
        /// Angle between the axes of a face or bevel pair, in degrees.
        SHAFT_ANGLE_DEG: f64, SHAFT_ANGLE_TEXT = 90 " deg"
    );
    shared!(
        /// Profile shift coefficient of a gear.
        PROFILE_SHIFT: f64, PROFILE_SHIFT_TEXT = 0 ""
    );
    shared!(
        /// Addendum coefficient of a gear (times the module).
        ADDENDUM: f64, ADDENDUM_TEXT = 1 ""
    );
    shared!(
        /// Dedendum coefficient of a gear (times the module).
        DEDENDUM: f64, DEDENDUM_TEXT = 1.25 ""
    );
    shared!(
        /// ISO 6336-1 correction factor C_M of `iso6336()`, also used for the single
        /// stiffness c' that `helical_analytic` starts from.
        ISO_C_M: f64, ISO_C_M_TEXT = 0.8 ""
    );
    shared!(
        /// ISO 6336-1 gear blank factor C_R of `iso6336()` (and of `helical_analytic`'s c').
        ISO_C_R: f64, ISO_C_R_TEXT = 1 ""
    );
    shared!(
        /// Fluctuation coefficient alpha_k of `helical_analytic`.
        ALPHA_K: f64, ALPHA_K_TEXT = 0.8 ""
    );
    shared!(
        /// Samples per mesh period of `helical_analytic`.
        HELICAL_SAMPLES: u32, HELICAL_SAMPLES_TEXT = 256 ""
    );
    shared!(
        /// Timoshenko elements per shaft segment.
        ELEMENTS_PER_SEGMENT: usize, ELEMENTS_PER_SEGMENT_TEXT = 1 ""
    );
}

const DEG: f64 = std::f64::consts::PI / 180.0;
const NUMBER: Ty = Ty::Qty(Dim::NONE);
const LENGTH: Ty = Ty::Qty(Dim::LENGTH);
const ANGLE: Ty = Ty::Qty(Dim::ANGLE);
const NODE: Ty = Ty::Ref(&["node"]);
const BODY: Ty = Ty::Ref(&["gear", "disk"]);
const NUMBERS: Ty = Ty::List(&NUMBER);
const LENGTHS: Ty = Ty::List(&LENGTH);
const ANGLES: Ty = Ty::List(&ANGLE);

pub const DOF_WORDS: &[&str] = &["x", "y", "z", "rx", "ry", "rz"];

const MODEL: &[Prop] = &[
    p("title", Ty::Str, "A title for reports."),
    def("dofs", Ty::Either(&[Ty::Word(&["all", "torsional"]), Ty::List(&Ty::Word(DOF_WORDS))]), Range::Any, "all",
        "Degrees of freedom kept at every node: `all` (6), `torsional` (rz only) or a list such as `[x, y, z, rz]` (the 8-DOF model of paper 001)."),
    opt("reference", BODY, Range::Any, "The body whose speed is `speed`; every other speed follows through the meshes."),
    opt("speed", Ty::Qty(Dim::SPEED), Range::Any, "Reference speed of `reference`, signed about its axis."),
    def("reference_frame", Ty::Word(&["absolute", "relative"]), Range::Any, "absolute",
        "`relative` writes torsional coordinates relative to the rigid-body rotation (paper 002)."),
    def("reduction", Ty::Either(&[Ty::Word(&["none"]), Ty::Ctor(REDUCTIONS)]), Range::Any, "none",
        "Reduction of the linear part in the time response (simulate, sweep, map, continue): `none`, `craig_bampton(modes = N)` (every DOF a mesh, clearance or load touches kept, the interior by its static shapes and `N` fixed-interface modes) or `modal(count = N)` (the `N` lowest modes of the whole system). `--reduction` overrides it."),
    opt("carrier", BODY, Range::Any, "The rotating carrier of a planetary: its planets are the gears on bearings from their node (`at`) to the carrier's node (`to`). Speeds follow from the meshes in the carrier frame, and every member's translations are described in the frame turning with the carrier (Coriolis and centripetal terms; docs/language.md, Planetary gears)."),
    opt("fixed", Ty::List(&BODY), Range::Any, "Bodies the housing holds still (the fixed ring of a planetary): their speed is zero. Needs `carrier`."),
];

/// The reductions of `model { reduction = ... }` (`crate::reduction`).
const REDUCTIONS: &[Ctor] = &[
    Ctor {
        name: "craig_bampton",
        args: &[req("modes", Ty::Int, Range::NonNegative, "Fixed-interface modes of the interior kept (lowest first, over every shaft).")],
        doc: "Craig-Bampton reduction: the boundary DOFs (every DOF a mesh, clearance or load touches) kept, the interior by its static shapes and its lowest fixed-interface modes.",
    },
    Ctor {
        name: "modal",
        args: &[req("count", Ty::Int, Range::Positive, "Modes of the whole system kept (lowest first).")],
        doc: "Modal truncation: the lowest modes of the whole system, meshes at their mean stiffness.",
    },
];

const MATERIAL: &[Prop] = &[
    req(
        "E",
        Ty::Qty(Dim::PRESSURE),
        Range::Positive,
        "Young's modulus.",
    ),
    opt(
        "nu",
        NUMBER,
        Range::Open(-1.0, 0.5),
        "Poisson's ratio, in (-1, 0.5). Give `nu` or `G`.",
    ),
    opt(
        "G",
        Ty::Qty(Dim::PRESSURE),
        Range::Positive,
        "Shear modulus; derived as E / (2 (1 + nu)) when omitted.",
    ),
    req("rho", Ty::Qty(Dim::DENSITY), Range::Positive, "Density."),
    def(
        "damping",
        Ty::Qty(Dim::TIME),
        Range::NonNegative,
        "0 s",
        "Stiffness-proportional material damping coefficient beta (C = beta K).",
    ),
];

const NODE_PROPS: &[Prop] = &[
    def(
        "position",
        Ty::Vec3(Dim::LENGTH),
        Range::Any,
        "[0 m, 0 m, 0 m]",
        "Position in the global frame.",
    ),
    def(
        "axis",
        Ty::Direction,
        Range::Any,
        "z",
        "Spin axis of whatever sits at the node.",
    ),
];

const SECTIONS: &[Ctor] = &[
    Ctor {
        name: "solid",
        args: &[req("d", LENGTH, Range::Positive, "Diameter.")],
        doc: "Solid circular section.",
    },
    Ctor {
        name: "tube",
        args: &[
            req("od", LENGTH, Range::Positive, "Outer diameter."),
            req(
                "id",
                LENGTH,
                Range::NonNegative,
                "Inner diameter, less than `od`.",
            ),
        ],
        doc: "Hollow circular section.",
    },
];
const SECTION: Ty = Ty::Ctor(SECTIONS);

const SHAFT: &[Prop] = &[
    req("material", Ty::Ref(&["material"]), Range::Any, "Material of the shaft."),
    def("position", Ty::Vec3(Dim::LENGTH), Range::Any, "[0 m, 0 m, 0 m]", "Global position of the station at 0."),
    def("axis", Ty::Direction, Range::Any, "z", "Direction of the shaft axis (stations are measured along it)."),
    opt("section", SECTION, Range::Any, "Section of every segment: `solid(d = ...)` or `tube(od = ..., id = ...)`."),
    opt("sections", Ty::List(&SECTION), Range::Any, "One section per segment (stations - 1 of them), instead of `section`."),
    req("stations", Ty::NamedList(&LENGTH), Range::Any,
        "Named stations along the axis, strictly increasing: `[a = 0 mm, b = 40 mm]`. Each name declares a node."),
    def("elements_per_segment", Ty::Int, Range::AtLeast(1.0), defaults::ELEMENTS_PER_SEGMENT_TEXT, "Timoshenko elements per segment between stations."),
];

const BODY_MASS: [Prop; 7] = [
    opt(
        "mass",
        Ty::Qty(Dim::MASS),
        Range::Positive,
        "Mass; derived from geometry and `material` when omitted.",
    ),
    opt(
        "polar_inertia",
        Ty::Qty(Dim::INERTIA),
        Range::Positive,
        "Polar moment of inertia about the spin axis.",
    ),
    opt(
        "diametral_inertia",
        Ty::Qty(Dim::INERTIA),
        Range::NonNegative,
        "Diametral moment of inertia about a diameter.",
    ),
    opt(
        "material",
        Ty::Ref(&["material"]),
        Range::Any,
        "Material, to derive mass and inertias from geometry.",
    ),
    opt(
        "od",
        LENGTH,
        Range::Positive,
        "Outer diameter of the body (for derived inertias).",
    ),
    def(
        "id",
        LENGTH,
        Range::NonNegative,
        "0 m",
        "Bore diameter (for derived inertias).",
    ),
    opt(
        "width",
        LENGTH,
        Range::Positive,
        "Axial width of the body (for derived inertias).",
    ),
];

const DISK: &[Prop] = &[
    req("at", NODE, Range::Any, "Node the rigid rotor sits at."),
    BODY_MASS[0],
    BODY_MASS[1],
    BODY_MASS[2],
    BODY_MASS[3],
    BODY_MASS[4],
    BODY_MASS[5],
    BODY_MASS[6],
];

pub const GEAR_KINDS: &[&str] = &[
    "spur",
    "helical",
    "internal",
    "face",
    "bevel",
    "spiral_bevel",
];

const GEAR: &[Prop] = &[
    req("at", NODE, Range::Any, "Node the gear body sits at (its center)."),
    def("kind", Ty::Word(GEAR_KINDS), Range::Any, "spur", "Gear kind."),
    req("teeth", Ty::Int, Range::AtLeast(3.0), "Number of teeth (at least 3)."),
    req("module", LENGTH, Range::Positive, "Module (normal module for helical gears)."),
    req("face_width", LENGTH, Range::Positive, "Face width."),
    opt("pitch_radius", LENGTH, Range::Positive,
        "Pitch radius, where the gear is placed against its mate; defaults to m z / 2 (transverse m_n z / (2 cos beta) in a helical mesh)."),
    opt("force_arm", LENGTH, Range::Positive,
        "Base radius: the lever arm of the mesh force about the gear axis (paper 000's force arm; times cos beta_b for helical gears). Defaults to pitch radius x cos(transverse pressure angle) of each mesh and is checked against it within 1%. Lumped models use it as the lever arm; placed models take the arm from the geometry."),
    def("profile_shift", NUMBER, Range::Open(-1.5, 1.5), defaults::PROFILE_SHIFT_TEXT, "Profile shift coefficient x."),
    def("addendum", NUMBER, Range::Positive, defaults::ADDENDUM_TEXT, "Addendum coefficient (times the module)."),
    def("dedendum", NUMBER, Range::Positive, defaults::DEDENDUM_TEXT, "Dedendum coefficient (times the module)."),
    opt("hand", Ty::Word(&["left", "right"]), Range::Any, "Helix or spiral hand. External pairs (also face and spiral bevel) have opposite hands, internal pairs the same; omitted, it follows from the mating gear (required when the model keeps z, rx or ry)."),
    opt("pitch_angle", ANGLE, Range::Open(0.0, 90.0 * DEG), "Pitch cone angle of a bevel gear; derived from the tooth counts when omitted."),
    opt("inner_radius", LENGTH, Range::Positive, "Inner radius of a face gear's toothed annulus."),
    opt("outer_radius", LENGTH, Range::Positive, "Outer radius of a face gear's toothed annulus."),
    BODY_MASS[0], BODY_MASS[1], BODY_MASS[2], BODY_MASS[3], BODY_MASS[4], BODY_MASS[5], BODY_MASS[6],
];

const ST: Ty = Ty::Qty(Dim::STIFFNESS);
const TST: Ty = Ty::Qty(Dim::TORSIONAL_STIFFNESS);
const DA: Ty = Ty::Qty(Dim::DAMPING);
const TDA: Ty = Ty::Qty(Dim::TORSIONAL_DAMPING);

const SPEEDS: Ty = Ty::List(&Ty::Qty(Dim::SPEED));

/// The `table(speed, value)` form of one bearing coefficient's dimension and range.
macro_rules! speed_table_ctor {
    ($value:expr, $range:expr) => {
        &[Ctor {
            name: "table",
            args: &[
                req("speed", SPEEDS, Range::NonNegative,
                    "Speeds of the shaft at `at` (magnitude; e.g. `[1000 rpm, 2000 rpm]`), strictly increasing, at least two."),
                req("value", Ty::List(&$value), $range,
                    "The coefficient at each speed, as many as `speed`; linear interpolation between them, outside their range a diagnostic."),
            ],
            doc: "A bearing coefficient over the speed of its shaft, interpolated linearly (fluid-film bearing data).",
        }]
    };
}

const ST_OR_TABLE: Ty = Ty::Either(&[ST, Ty::Ctor(speed_table_ctor!(ST, Range::NonNegative))]);
const CROSS_ST_OR_TABLE: Ty = Ty::Either(&[ST, Ty::Ctor(speed_table_ctor!(ST, Range::Any))]);
const TST_OR_TABLE: Ty = Ty::Either(&[TST, Ty::Ctor(speed_table_ctor!(TST, Range::NonNegative))]);
const DA_OR_TABLE: Ty = Ty::Either(&[DA, Ty::Ctor(speed_table_ctor!(DA, Range::NonNegative))]);
const CROSS_DA_OR_TABLE: Ty = Ty::Either(&[DA, Ty::Ctor(speed_table_ctor!(DA, Range::Any))]);
const TDA_OR_TABLE: Ty = Ty::Either(&[TDA, Ty::Ctor(speed_table_ctor!(TDA, Range::NonNegative))]);

const BEARING: &[Prop] = &[
    req("at", NODE, Range::Any, "Node the bearing supports."),
    opt(
        "to",
        NODE,
        Range::Any,
        "Second node for a bearing between two shafts; ground when omitted.",
    ),
    def("kx", ST_OR_TABLE, Range::NonNegative, "0 N/m", "Radial stiffness k_xx along the node frame's x."),
    def("ky", ST_OR_TABLE, Range::NonNegative, "0 N/m", "Radial stiffness k_yy along y."),
    def("kz", ST_OR_TABLE, Range::NonNegative, "0 N/m", "Axial stiffness."),
    def("krx", TST_OR_TABLE, Range::NonNegative, "0 N*m/rad", "Tilting stiffness about x."),
    def("kry", TST_OR_TABLE, Range::NonNegative, "0 N*m/rad", "Tilting stiffness about y."),
    def("krz", TST_OR_TABLE, Range::NonNegative, "0 N*m/rad", "Torsional stiffness about the axis (usually 0)."),
    def("kxy", CROSS_ST_OR_TABLE, Range::Any, "0 N/m",
        "Cross-coupled stiffness k_xy: force along -x per unit displacement along y (force `-[kxx kxy; kyx kyy] [x; y]`; a fluid film's circulatory term, any sign)."),
    def("kyx", CROSS_ST_OR_TABLE, Range::Any, "0 N/m", "Cross-coupled stiffness k_yx: force along -y per unit displacement along x."),
    def("cx", DA_OR_TABLE, Range::NonNegative, "0 N*s/m", "Radial damping c_xx along x."),
    def("cy", DA_OR_TABLE, Range::NonNegative, "0 N*s/m", "Radial damping c_yy along y."),
    def("cz", DA_OR_TABLE, Range::NonNegative, "0 N*s/m", "Axial damping."),
    def("crx", TDA_OR_TABLE, Range::NonNegative, "0 N*m*s/rad", "Tilting damping about x."),
    def("cry", TDA_OR_TABLE, Range::NonNegative, "0 N*m*s/rad", "Tilting damping about y."),
    def("crz", TDA_OR_TABLE, Range::NonNegative, "0 N*m*s/rad", "Torsional damping."),
    def("cxy", CROSS_DA_OR_TABLE, Range::Any, "0 N*s/m", "Cross-coupled damping c_xy: force along -x per unit velocity along y (any sign)."),
    def("cyx", CROSS_DA_OR_TABLE, Range::Any, "0 N*s/m", "Cross-coupled damping c_yx: force along -y per unit velocity along x."),
    def(
        "clearance",
        LENGTH,
        Range::NonNegative,
        "0 m",
        "Radial clearance (nonlinear, time integration only).",
    ),
    def(
        "clearance_form",
        Ty::Word(&["radial", "per_axis"]),
        Range::Any,
        "radial",
        "Shape of the radial clearance: `radial`, a circular gap (force once |r| > clearance; not supported by the time response: `gear check` refuses it on a bearing with radial stiffness, E0750); `per_axis`, an independent dead zone of half-width `clearance` along x and along y (paper 001).",
    ),
    def(
        "axial_clearance",
        LENGTH,
        Range::NonNegative,
        "0 m",
        "Axial clearance: a dead zone along the axis (paper 001; time integration only).",
    ),
    def(
        "clearance_ratio",
        NUMBER,
        Range::HalfOpen(0.0, 1.0),
        "0",
        "Stiffness ratio alpha inside the clearances, as in the mesh's `inside_ratio` (paper 001).",
    ),
];

const COUPLING_PROPS: [Prop; 8] = [
    req("from", NODE, Range::Any, "First node."),
    req("to", NODE, Range::Any, "Second node."),
    req(
        "torsional_stiffness",
        TST,
        Range::Positive,
        "Torsional stiffness.",
    ),
    opt(
        "torsional_damping",
        TDA,
        Range::NonNegative,
        "Torsional damping coefficient.",
    ),
    opt(
        "damping_ratio",
        NUMBER,
        Range::HalfOpen(0.0, 1.0),
        "Damping ratio, instead of `torsional_damping`.",
    ),
    def(
        "radial_stiffness",
        ST,
        Range::NonNegative,
        "0 N/m",
        "Radial stiffness between the two nodes.",
    ),
    opt(
        "clearance",
        Ty::Either(&[ANGLE, LENGTH]),
        Range::NonNegative,
        "Total flank clearance, as an angle or as a length at `radius`.",
    ),
    opt(
        "radius",
        LENGTH,
        Range::Positive,
        "Pitch radius of the spline teeth (for a clearance given as a length).",
    ),
];

const COUPLING: &[Prop] = &[
    COUPLING_PROPS[0],
    COUPLING_PROPS[1],
    COUPLING_PROPS[2],
    COUPLING_PROPS[3],
    COUPLING_PROPS[4],
    COUPLING_PROPS[5],
    COUPLING_PROPS[6],
    COUPLING_PROPS[7],
];

const SPLINE: &[Prop] = &[
    COUPLING_PROPS[0],
    COUPLING_PROPS[1],
    COUPLING_PROPS[2],
    COUPLING_PROPS[3],
    COUPLING_PROPS[4],
    COUPLING_PROPS[5],
    COUPLING_PROPS[6],
    COUPLING_PROPS[7],
    opt(
        "teeth",
        Ty::Int,
        Range::AtLeast(3.0),
        "Number of spline teeth. Paper 002's flank-clearance function depends on it (teeth with larger clearance engage later), but its equation is lost from our copy: the time response does not use it (all teeth engage at the minimum clearance).",
    ),
];

pub(crate) const MESH_STIFFNESS: &[Ctor] = &[
    Ctor {
        name: "constant",
        args: &[req("k", ST, Range::Positive, "Mesh stiffness.")],
        doc: "Constant stiffness.",
    },
    Ctor {
        name: "harmonic",
        args: &[
            req("mean", ST, Range::Positive, "Mean stiffness k_m."),
            opt(
                "amplitude",
                NUMBER,
                Range::HalfOpen(0.0, 1.0),
                "First-harmonic amplitude relative to the mean.",
            ),
            opt(
                "amplitudes",
                NUMBERS,
                Range::NonNegative,
                "Relative amplitudes of harmonics 1..N.",
            ),
            opt(
                "phases",
                ANGLES,
                Range::Any,
                "Phases of harmonics 1..N (default 0).",
            ),
        ],
        doc: "k(t) = k_m (1 + sum a_n cos(n w_m t + phi_n + n phase)).",
    },
    Ctor {
        name: "fourier",
        args: &[
            req("mean", ST, Range::Positive, "k0."),
            opt(
                "a",
                Ty::List(&ST),
                Range::Any,
                "Cosine coefficients a_1..a_N.",
            ),
            opt(
                "b",
                Ty::List(&ST),
                Range::Any,
                "Sine coefficients b_1..b_N.",
            ),
        ],
        doc: "k(t) = k0 + sum a_j cos(j w_m t) + b_j sin(j w_m t) (paper 004).",
    },
    Ctor {
        name: "rectangular",
        args: &[
            req(
                "max",
                ST,
                Range::Positive,
                "Stiffness with two tooth pairs in contact.",
            ),
            req(
                "min",
                ST,
                Range::Positive,
                "Stiffness with one tooth pair in contact.",
            ),
            opt(
                "contact_ratio",
                NUMBER,
                Range::Open(1.0, 2.0),
                "Contact ratio; derived from geometry when omitted.",
            ),
        ],
        doc: "Rectangular wave: `max` for a fraction (contact_ratio - 1) of each mesh period.",
    },
    Ctor {
        name: "iso6336",
        args: &[
            def(
                "c_m",
                NUMBER,
                Range::Positive,
                defaults::ISO_C_M_TEXT,
                "Correction factor C_M.",
            ),
            def(
                "c_r",
                NUMBER,
                Range::Positive,
                defaults::ISO_C_R_TEXT,
                "Gear blank factor C_R.",
            ),
            def(
                "fluctuation",
                NUMBER,
                Range::HalfOpen(0.0, 1.0),
                "0",
                "Relative first-harmonic fluctuation around the ISO mean.",
            ),
        ],
        doc: "Mean stiffness c_gamma_alpha * b from ISO 6336-1 method B.",
    },
    Ctor {
        name: "helical_analytic",
        args: &[
            opt(
                "unit_stiffness",
                Ty::Qty(Dim::PRESSURE),
                Range::Positive,
                "Mid-path stiffness per unit length of contact line (paper 003's K_max cos(beta_b) / B); when omitted, ISO 6336-1's single stiffness c' times cos(beta_b).",
            ),
            def(
                "alpha_k",
                NUMBER,
                Range::Positive,
                defaults::ALPHA_K_TEXT,
                "Fluctuation coefficient alpha_k of the single-pair unit stiffness parabola: k(u) is alpha_k times its mid-path value at the ends of the path of contact (paper 003).",
            ),
            def(
                "samples",
                Ty::Int,
                Range::AtLeast(8.0),
                defaults::HELICAL_SAMPLES_TEXT,
                "Samples per mesh period of k_l(u), k_a(u) and k_t(u) (8 to 65536), interpolated linearly in the time response.",
            ),
        ],
        doc: "Paper 003: contact lines from the geometry; linear k_l(u) along the line of action, moment k_a(u) and tilting k_t(u) about the normal of the plane of action (derivation: docs/helical_mesh.md).",
    },
    Ctor {
        name: "table",
        args: &[req(
            "file",
            Ty::Str,
            Range::Any,
            "CSV file: mesh-cycle fraction in [0, 1), stiffness in N/m.",
        )],
        doc: "Stiffness over one mesh cycle, read from a file and interpolated periodically.",
    },
];

const MESH_ERROR: &[Ctor] = &[
    Ctor {
        name: "harmonic",
        args: &[
            req(
                "amplitude",
                LENGTH,
                Range::NonNegative,
                "First-harmonic amplitude.",
            ),
            opt(
                "amplitudes",
                LENGTHS,
                Range::NonNegative,
                "Amplitudes of harmonics 2..N, after `amplitude`.",
            ),
            def(
                "phase",
                ANGLE,
                Range::Any,
                "0 deg",
                "Phase of the error relative to the stiffness.",
            ),
        ],
        doc: "e(t) = sum e_n cos(n w_m t + psi_n).",
    },
    Ctor {
        name: "fourier",
        args: &[
            def("mean", LENGTH, Range::Any, "0 m", "e0."),
            opt("a", LENGTHS, Range::Any, "Cosine coefficients."),
            opt("b", LENGTHS, Range::Any, "Sine coefficients."),
        ],
        doc: "e(t) = e0 + sum a_j cos(j w_m t) + b_j sin(j w_m t).",
    },
    Ctor {
        name: "parabolic",
        args: &[req(
            "amplitude",
            LENGTH,
            Range::NonNegative,
            "Peak-to-valley amplitude over one mesh cycle.",
        )],
        doc: "Parabolic transmission error over each mesh cycle (paper 004's PTE).",
    },
    Ctor {
        name: "table",
        args: &[req(
            "file",
            Ty::Str,
            Range::Any,
            "CSV file: mesh-cycle fraction, error in m.",
        )],
        doc: "Transmission error over one mesh cycle from a file (paper 004's HTE).",
    },
];

const MESH_DAMPING: &[Ctor] = &[Ctor {
    name: "ratio",
    args: &[req(
        "zeta",
        NUMBER,
        Range::HalfOpen(0.0, 1.0),
        "Damping ratio of the mesh.",
    )],
    doc: "c = 2 zeta sqrt(k_m m_e) with the equivalent mass m_e of the pair.",
}];

const MESH_BACKLASH: &[Ctor] = &[Ctor {
    name: "backlash",
    args: &[
        opt("total", LENGTH, Range::NonNegative, "Total backlash 2b."),
        opt("half", LENGTH, Range::NonNegative, "Half backlash b."),
        def(
            "inside_ratio",
            NUMBER,
            Range::HalfOpen(0.0, 1.0),
            "0",
            "Stiffness ratio alpha inside the gap (paper 001).",
        ),
        opt(
            "back_stiffness",
            ST,
            Range::Positive,
            "Back-side mesh stiffness (paper 003); the drive-side stiffness when omitted.",
        ),
        def(
            "back_phase",
            ANGLE,
            Range::Any,
            "0 deg",
            "Phase shift of the back-side stiffness.",
        ),
    ],
    doc: "Backlash with options: give `total` or `half`.",
}];

const MESH: &[Prop] = &[
    req("pinion", Ty::Ref(&["gear"]), Range::Any, "The driving (or smaller) gear."),
    req("gear", Ty::Ref(&["gear"]), Range::Any, "The mating gear."),
    def("pressure_angle", ANGLE, Range::Open(0.0, 45.0 * DEG), defaults::PRESSURE_ANGLE_TEXT, "Normal pressure angle, in (0, 45) deg."),
    def("helix_angle", ANGLE, Range::HalfOpen(0.0, 60.0 * DEG), "0 deg", "Helix angle of helical gears."),
    def("spiral_angle", ANGLE, Range::HalfOpen(0.0, 60.0 * DEG), "0 deg", "Mean spiral angle of spiral bevel gears."),
    def("shaft_angle", ANGLE, Range::Open(0.0, 180.0 * DEG), defaults::SHAFT_ANGLE_TEXT, "Angle between the axes of face and bevel gears."),
    opt("angle", ANGLE, Range::Any, "Distribution angle of the pinion around the central gear's axis."),
    opt("side", Ty::Word(&["upper", "lower"]), Range::Any, "Which face gear of a coaxial pair: `upper` or `lower` (face gears)."),
    opt("center_distance", LENGTH, Range::Positive, "Operating center distance of parallel axes; checked against the radii."),
    def("stiffness", Ty::Either(&[ST, Ty::Ctor(MESH_STIFFNESS)]), Range::Positive, "iso6336()",
        "Mesh stiffness: a constant `3.2e8 N/m` or a model call."),
    def("phase", Ty::Either(&[ANGLE, Ty::Word(&["auto"])]), Range::Any, "auto",
        "Mesh phase (angle of the mesh cycle); `auto` derives it from tooth counts and distribution angles."),
    opt("error", Ty::Ctor(MESH_ERROR), Range::Any, "Static transmission error."),
    opt("damping", Ty::Either(&[DA, Ty::Ctor(MESH_DAMPING)]), Range::NonNegative, "Mesh damping: a coefficient or `ratio(zeta = ...)`."),
    opt("backlash", Ty::Either(&[LENGTH, Ty::Ctor(MESH_BACKLASH)]), Range::NonNegative,
        "Total backlash as a length, or `backlash(half = ..., inside_ratio = ...)`."),
    def("friction", NUMBER, Range::HalfOpen(0.0, 1.0), "0", "Coulomb friction coefficient (sliding direction switches at the pitch point)."),
    def("gap_damping", Ty::Word(&["on", "off"]), Range::Any, "on",
        "Mesh damping inside the backlash gap: `on` applies c delta' at all times (papers 001, 002, 004); `off` only while the teeth touch (paper 000's lambda_0 c)."),
];

const TORQUE: &[Prop] = &[
    req(
        "at",
        Ty::Ref(&["gear", "disk", "node"]),
        Range::Any,
        "Body or node the torque acts on.",
    ),
    def(
        "mean",
        Ty::Qty(Dim::TORQUE),
        Range::Any,
        "0 N*m",
        "Mean torque, signed about the node's axis.",
    ),
    def(
        "amplitude",
        Ty::Qty(Dim::TORQUE),
        Range::NonNegative,
        "0 N*m",
        "Harmonic amplitude.",
    ),
    opt(
        "frequency",
        Ty::Qty(Dim::FREQUENCY),
        Range::Positive,
        "Frequency of the harmonic part.",
    ),
    opt(
        "order",
        NUMBER,
        Range::Positive,
        "Frequency of the harmonic part as a multiple of the body's speed.",
    ),
    def(
        "phase",
        ANGLE,
        Range::Any,
        "0 deg",
        "Phase of the harmonic part.",
    ),
];

const FORCE: &[Prop] = &[
    req(
        "at",
        Ty::Ref(&["gear", "disk", "node"]),
        Range::Any,
        "Body or node the force acts on.",
    ),
    req(
        "direction",
        Ty::Direction,
        Range::Any,
        "Line of the force in the node's frame (its shaft's axis is `z`): `x`, `y`, `z`, `-x`, ... or a vector `[a, b, c]` (normalised).",
    ),
    def(
        "mean",
        Ty::Qty(Dim::FORCE),
        Range::Any,
        "0 N",
        "Mean force along `direction` (the static load `gear static` balances).",
    ),
    def(
        "amplitude",
        Ty::Qty(Dim::FORCE),
        Range::NonNegative,
        "0 N",
        "Harmonic amplitude.",
    ),
    opt(
        "frequency",
        Ty::Qty(Dim::FREQUENCY),
        Range::Positive,
        "Frequency of the harmonic part.",
    ),
    opt(
        "order",
        NUMBER,
        Range::Positive,
        "Frequency of the harmonic part as a multiple of the body's speed (1 when neither is given).",
    ),
    def(
        "phase",
        ANGLE,
        Range::Any,
        "0 deg",
        "Phase of the harmonic part.",
    ),
];

const UNBALANCE: &[Prop] = &[
    req("at", BODY, Range::Any, "Body carrying the unbalance."),
    req(
        "amount",
        Ty::Qty(Dim::MASS_RADIUS),
        Range::Positive,
        "Unbalance mass times eccentricity (kg*m, g*mm).",
    ),
    def(
        "phase",
        ANGLE,
        Range::Any,
        "0 deg",
        "Angular position of the unbalance.",
    ),
];

/// What a map's rows can vary: a param of any of these dimensions.
const OVER_VALUE: &[Ty] = &[
    NUMBER,
    Ty::Qty(Dim::SPEED),
    LENGTH,
    ST,
    DA,
    Ty::Qty(Dim::TORQUE),
    Ty::Qty(Dim::FORCE),
    Ty::Qty(Dim::ANGLE),
    Ty::Qty(Dim::TORSIONAL_STIFFNESS),
    Ty::Qty(Dim::TORSIONAL_DAMPING),
    Ty::Qty(Dim::INERTIA),
    Ty::Qty(Dim::MASS),
];

pub const ANALYSIS_TYPES: &[&str] = &[
    "static", "modes", "campbell", "simulate", "sweep", "map", "response", "fit", "continue",
];

const ANALYSIS: &[Prop] = &[
    req(
        "type",
        Ty::Word(ANALYSIS_TYPES),
        Range::Any,
        "What to compute.",
    ),
    opt(
        "speed",
        Ty::Qty(Dim::SPEED),
        Range::Any,
        "Reference speed for this analysis (modes, simulate).",
    ),
    opt(
        "fit",
        Ty::Ref(&["fit"]),
        Range::Any,
        "The `fit` block a `type = fit` analysis runs (fit; default the model's first); `gear run` writes its report and `fitted.gear`, the model with the fitted values.",
    ),
    opt(
        "count",
        Ty::Int,
        Range::AtLeast(1.0),
        "Number of modes (modes, campbell).",
    ),
    opt(
        "undamped",
        Ty::Word(&["true", "false"]),
        Range::Any,
        "Undamped frequencies from the symmetric problem (modes).",
    ),
    opt(
        "from",
        Ty::Either(&[Ty::Qty(Dim::SPEED), NUMBER, LENGTH, ST, DA]),
        Range::Any,
        "Start of the sweep range (campbell, sweep).",
    ),
    opt(
        "to",
        Ty::Either(&[Ty::Qty(Dim::SPEED), NUMBER, LENGTH, ST, DA]),
        Range::Any,
        "End of the sweep range.",
    ),
    opt(
        "steps",
        Ty::Int,
        Range::AtLeast(2.0),
        "Number of values, both ends included (campbell, sweep).",
    ),
    opt(
        "param",
        Ty::Ref(&["param"]),
        Range::Any,
        "Parameter swept (sweep): a `param`, `speed` or `frequency_ratio`; the reference speed when omitted.",
    ),
    opt(
        "start",
        Ty::Either(&[Ty::Qty(Dim::SPEED), NUMBER, LENGTH, ST, DA]),
        Range::Any,
        "Where a branch starts (continue; `--start`), between `from` and `to`; default `from`. The orbit there is integrated from the static equilibrium before Newton's method.",
    ),
    opt(
        "period",
        Ty::Int,
        Range::AtLeast(1.0),
        "Mesh periods per orbit (continue; `--period`; default 1): 2 for a period-doubled branch, at most 64.",
    ),
    opt(
        "max_points",
        Ty::Int,
        Range::AtLeast(1.0),
        "Most points of the branch (continue; `--max-points`; default 200).",
    ),
    opt(
        "switch",
        Ty::Word(&["true", "false", "on", "off"]),
        Range::Any,
        "Branch switching at period doublings (continue; `--switch`): at every period doubling the branch sheds, the period-2N branch is found along the eigenvector of the multiplier -1 and followed in both directions.",
    ),
    opt(
        "switch_depth",
        Ty::Int,
        Range::AtLeast(1.0),
        "Levels of branch switching (continue; `--switch-depth`; default 1 with `switch`): 2 also switches at the period doublings of the period-2N branches, and so on (a cascade), at most 6; implies `switch`.",
    ),
    opt(
        "over",
        Ty::Ref(&["param"]),
        Range::Any,
        "The param a map's rows vary (map): one sweep along `param` per value of `over`.",
    ),
    opt(
        "over_from",
        Ty::Either(OVER_VALUE),
        Range::Any,
        "First value of `over` (map), in its unit.",
    ),
    opt(
        "over_to",
        Ty::Either(OVER_VALUE),
        Range::Any,
        "Last value of `over` (map).",
    ),
    opt(
        "over_steps",
        Ty::Int,
        Range::AtLeast(2.0),
        "Number of rows of a map, both ends of `over` included (map).",
    ),
    opt(
        "direction",
        Ty::Word(&["up", "down", "both"]),
        Range::Any,
        "Sweep direction (sweep). Each step starts from the state at the end of the previous one (continuation), so `up` and `down` can follow different branches; `both` runs up, then down.",
    ),
    opt(
        "integrator",
        Ty::Word(&["newmark", "rk4", "rk45"]),
        Range::Any,
        "Time integrator (simulate, sweep).",
    ),
    opt(
        "cycles",
        Ty::Int,
        Range::AtLeast(1.0),
        "Mesh cycles integrated (simulate, sweep).",
    ),
    opt(
        "points_per_cycle",
        Ty::Int,
        Range::AtLeast(4.0),
        "Time steps per mesh cycle (simulate, sweep).",
    ),
    opt(
        "discard",
        Ty::Either(&[Ty::Int, Ty::Word(&["auto"])]),
        Range::NonNegative,
        "Cycles discarded before the statistics (simulate, sweep; `--discard`); `auto`: enough for the slowest lightly damped mode to decay to 1e-6. Formerly `transient_cycles`.",
    ),
    opt(
        "keep",
        Ty::Int,
        Range::AtLeast(1.0),
        "Last cycles the statistics (RMS, Poincare points) are taken over (simulate, sweep; `--keep`). Formerly `rms_cycles`.",
    ),
    opt(
        "tolerance",
        NUMBER,
        Range::HalfOpen(1e-12, 1.0),
        "Relative tolerance of rk45 (at least 1e-12, below which the error estimate is round-off; less than 1).",
    ),
    opt(
        "lyapunov",
        Ty::Word(&["on", "off"]),
        Range::Any,
        "Largest Lyapunov exponent per step, as support of the motion class (sweep; `--lyapunov`).",
    ),
    opt(
        "dimensionless",
        Ty::Word(&["on", "off"]),
        Range::Any,
        "DTE divided by the half backlash of the only mesh, keys without unit (sweep; `--dimensionless`).",
    ),
    opt(
        "floquet",
        Ty::Word(&["on", "off"]),
        Range::Any,
        "After the run (every step of a sweep), converge the periodic orbit it settled on by shooting from its final state and report its Floquet multipliers (simulate, sweep; `--floquet`).",
    ),
    opt(
        "shapes",
        Ty::Word(&["on", "off"]),
        Range::Any,
        "Each mode's shape per DOF, normalised to its largest entry, in the JSON and `mode_shapes.csv` (modes; `--shapes`).",
    ),
    opt(
        "probes",
        Ty::List(&Ty::Str),
        Range::Any,
        "Quantities reported by name (simulate, response, continue; `--probe`): a node (`\"n2\"`, all its DOFs), one DOF (`\"n2.x\"`, `\"n2.rz\"`), a bearing (its reaction force and moment) or a mesh (its DTE and force).",
    ),
    opt(
        "harmonics",
        Ty::Int,
        Range::AtLeast(1.0),
        "Transmission-error harmonics per mesh (response; `--harmonics`; default 3): orders z, 2z, ... of the pinion.",
    ),
];

/// A property's old name, still read with a warning (W0770): `(kind, old, new)`. One name
/// per idea across flags, block properties and JSON keys: the blocks follow the flags.
pub const RENAMED: &[(&str, &str, &str)] = &[
    ("analysis", "transient_cycles", "discard"),
    ("analysis", "rms_cycles", "keep"),
];

/// The current name of property `prop` of item kind `kind` when `prop` is an old one.
pub fn renamed(kind: &str, prop: &str) -> Option<&'static str> {
    RENAMED
        .iter()
        .find(|(k, old, _)| *k == kind && *old == prop)
        .map(|(_, _, new)| *new)
}

/// What a sweep can vary besides a `param`: the reference speed and the frequency ratio
/// `omega_m / omega_n` of the first mesh.
/// A free parameter of a `fit` block: its name and the bounds it stays within.
const FIT_FREE: &[Ctor] = &[Ctor {
    name: "bounds",
    args: &[
        req(
            "param",
            Ty::Ref(&["param"]),
            Range::Any,
            "The `param` the fit varies.",
        ),
        req(
            "from",
            Ty::Either(OVER_VALUE),
            Range::Any,
            "Lower bound, in the param's dimension; > 0 (the fit works on the logarithm).",
        ),
        req(
            "to",
            Ty::Either(OVER_VALUE),
            Range::Any,
            "Upper bound, greater than `from`.",
        ),
    ],
    doc: "A param the fit may vary between two positive bounds (it searches in log(param)).",
}];

const FIT_WEIGHT: Prop = def(
    "weight",
    NUMBER,
    Range::Positive,
    "1",
    "Weight of the target's relative residual in the sum of squares.",
);

/// A target mode shape: a value at one DOF.
const FIT_SHAPE_ENTRY: &[Ctor] = &[Ctor {
    name: "at",
    args: &[
        req(
            "dof",
            Ty::Str,
            Range::Any,
            "One DOF of the model, as a probe names it (`\"n2.rz\"`, `\"STATION.x\"`).",
        ),
        req(
            "value",
            NUMBER,
            Range::Any,
            "The shape's value there (any scale: the MAC does not see it; translations and rotations in the model's SI units).",
        ),
    ],
    doc: "A measured mode shape's value at one DOF.",
}];

const FIT_SHAPE: Prop = opt(
    "shape",
    Ty::List(&Ty::Ctor(FIT_SHAPE_ENTRY)),
    Range::Any,
    "A measured mode shape, its values at named DOFs (`[at(dof = \"n1.rz\", value = 1), at(dof = \"n2.rz\", value = -0.6)]`): the target pairs with the mode, among those left by the targets before it (and with the `describe` words), of the largest MAC `|t . phi|^2 / (|t|^2 |phi|^2)` over those DOFs; re-paired at every iteration.",
);

/// The words a target's mode must be described with.
const FIT_DESCRIBE: Prop = opt(
    "describe",
    Ty::Str,
    Range::Any,
    "Words the paired mode's description must contain (`\"tail_shaft torsion\"`): the target pairs with the lowest flexible mode, not paired to another target, whose kinetic-energy description has every word (for a critical speed, its description at the crossing); re-paired at every iteration.",
);

/// What every target that pairs with a mode takes after its own properties: its weight
/// and how it pairs (`describe`, `shape`).
const FIT_PAIRED: &[Prop] = &[FIT_WEIGHT, FIT_DESCRIBE, FIT_SHAPE];

/// The mesh of a static target.
const FIT_MESH: Prop = req("mesh", Ty::Ref(&["mesh"]), Range::Any, "The mesh.");

/// `parts` one after another, as one array of `N` properties (`N` their total count: a
/// wrong `N` fails to compile).
const fn joined<const N: usize>(parts: &[&[Prop]]) -> [Prop; N] {
    let mut out = [FIT_WEIGHT; N];
    let (mut k, mut i) = (0, 0);
    while i < parts.len() {
        let mut j = 0;
        while j < parts[i].len() {
            out[k] = parts[i][j];
            k += 1;
            j += 1;
        }
        i += 1;
    }
    assert!(k == N, "joined: N is not the number of properties");
    out
}

/// What a `fit` block matches.
const FIT_TARGETS: &[Ctor] = &[
    Ctor {
        name: "frequency",
        args: &joined::<6>(&[
            &[
                req(
                    "mode",
                    Ty::Int,
                    Range::AtLeast(1.0),
                    "The order of the target among the measured modes (1 = lowest); the model's mode it pairs with is the same order among the flexible undamped modes unless `describe` says otherwise.",
                ),
                req(
                    "value",
                    Ty::Qty(Dim::FREQUENCY),
                    Range::Positive,
                    "The measured natural frequency.",
                ),
            ],
            FIT_PAIRED,
            &[opt(
                "speed",
                Ty::Qty(Dim::SPEED),
                Range::NonNegative,
                "The reference speed the frequency is measured at (`3000 rpm`): the target is then a mode of the system at that speed as `gear campbell` solves it (damped, gyroscopic, speed-dependent bearings at that speed), its damped natural frequency; without it, the undamped non-rotating model.",
            )],
        ]),
        doc: "A natural frequency of the undamped, non-rotating model (`K x = w^2 M x`, mean mesh stiffness), or of the model at a given `speed`.",
    },
    Ctor {
        name: "critical_speed",
        args: &joined::<7>(&[
            &[
                req(
                    "mode",
                    Ty::Int,
                    Range::AtLeast(1.0),
                    "The mode whose curve of the Campbell diagram crosses the excitation line: its order among the oscillating modes at each speed (1 = lowest), unless `describe` or `shape` pair it otherwise.",
                ),
                req(
                    "value",
                    Ty::Qty(Dim::SPEED),
                    Range::Positive,
                    "The measured critical speed, of the model's reference (`8964 rpm`).",
                ),
                def(
                    "order",
                    NUMBER,
                    Range::Positive,
                    "1",
                    "The excitation's order: multiples of the speed of `of` (its tooth-passing frequency for a mesh).",
                ),
                opt(
                    "of",
                    Ty::Ref(&["mesh", "node"]),
                    Range::Any,
                    "What excites: a mesh (its tooth-passing frequency, `z_p` times the pinion's speed relative to its carrier) or a node or shaft station (its rotation speed); without it, the reference's speed.",
                ),
            ],
            FIT_PAIRED,
        ]),
        doc: "A critical speed: the reference speed where a mode's frequency, solved at that speed as `gear campbell` does (gyroscopic, speed-dependent bearings), equals an excitation order's frequency.",
    },
    Ctor {
        name: "mesh_force",
        args: &[
            FIT_MESH,
            req(
                "value",
                Ty::Qty(Dim::FORCE),
                Range::Any,
                "Its mean normal force under the mean loads (`gear static`; negative on the back flank).",
            ),
            FIT_WEIGHT,
        ],
        doc: "The static mean force of a mesh.",
    },
    Ctor {
        name: "load_share",
        args: &[
            FIT_MESH,
            req(
                "value",
                NUMBER,
                Range::Positive,
                "Its share of its parallel-branch group's load (`gear static`).",
            ),
            FIT_WEIGHT,
        ],
        doc: "The static load share of a mesh.",
    },
];

const FIT: &[Prop] = &[
    req(
        "free",
        Ty::List(&Ty::Ctor(FIT_FREE)),
        Range::Any,
        "The params the fit varies, each with its bounds: `[bounds(param = k_mesh, from = 1e8 N/m, to = 1e9 N/m)]`.",
    ),
    req(
        "targets",
        Ty::List(&Ty::Ctor(FIT_TARGETS)),
        Range::Any,
        "What the fitted model must reproduce, each with a weight.",
    ),
    def(
        "iterations",
        Ty::Int,
        Range::AtLeast(1.0),
        "50",
        "Most Levenberg-Marquardt iterations.",
    ),
];

pub const SWEEP_VARIABLES: &[&str] = &["speed", "frequency_ratio"];

/// Which analysis properties each analysis type accepts.
pub fn analysis_accepts(ty: &str, prop: &str) -> bool {
    let allowed: &[&str] = match ty {
        "static" => &["type", "speed"],
        "modes" => &["type", "speed", "count", "undamped", "shapes"],
        "campbell" => &["type", "from", "to", "steps", "count"],
        "simulate" => &[
            "type",
            "speed",
            "integrator",
            "cycles",
            "points_per_cycle",
            "discard",
            "keep",
            "tolerance",
            "probes",
            "floquet",
        ],
        "fit" => &["type", "fit"],
        "response" => &[
            "type",
            "speed",
            "from",
            "to",
            "steps",
            "probes",
            "harmonics",
        ],
        "sweep" => &[
            "type",
            "param",
            "from",
            "to",
            "steps",
            "direction",
            "integrator",
            "cycles",
            "points_per_cycle",
            "discard",
            "keep",
            "tolerance",
            "speed",
            "lyapunov",
            "dimensionless",
            "floquet",
        ],
        "continue" => &[
            "type",
            "param",
            "from",
            "to",
            "start",
            "period",
            "max_points",
            "integrator",
            "points_per_cycle",
            "dimensionless",
            "probes",
            "switch",
            "switch_depth",
        ],
        "map" => &[
            "type",
            "param",
            "from",
            "to",
            "steps",
            "over",
            "over_from",
            "over_to",
            "over_steps",
            "direction",
            "integrator",
            "cycles",
            "points_per_cycle",
            "discard",
            "keep",
            "tolerance",
            "speed",
            "lyapunov",
            "dimensionless",
        ],
        _ => return true,
    };
    allowed.contains(&prop)
}

pub const KINDS: &[Kind] = &[
    Kind {
        name: "model",
        props: MODEL,
        doc: "Model-wide settings: DOF selection and the reference speed.",
    },
    Kind {
        name: "material",
        props: MATERIAL,
        doc: "An elastic material.",
    },
    Kind {
        name: "node",
        props: NODE_PROPS,
        doc: "A node not on a shaft (lumped torsional models, fixed points).",
    },
    Kind {
        name: "shaft",
        props: SHAFT,
        doc: "A Timoshenko shaft between named stations along an axis.",
    },
    Kind {
        name: "disk",
        props: DISK,
        doc: "A rigid rotor at a node, with gyroscopic effect.",
    },
    Kind {
        name: "gear",
        props: GEAR,
        doc: "A gear body: a rigid rotor with teeth.",
    },
    Kind {
        name: "bearing",
        props: BEARING,
        doc: "A 6-DOF bearing, to ground or between two nodes.",
    },
    Kind {
        name: "coupling",
        props: COUPLING,
        doc: "A torsional coupling between two nodes.",
    },
    Kind {
        name: "spline",
        props: SPLINE,
        doc: "A spline joint: a coupling with flank clearance.",
    },
    Kind {
        name: "mesh",
        props: MESH,
        doc: "A gear mesh between two gears.",
    },
    Kind {
        name: "torque",
        props: TORQUE,
        doc:
            "An external torque: constant plus harmonic, T(t) = mean + amplitude cos(w t + phase).",
    },
    Kind {
        name: "force",
        props: FORCE,
        doc: "An external force on a node along a fixed line of its frame: constant plus harmonic, F(t) = mean + amplitude cos(w t + phase).",
    },
    Kind {
        name: "unbalance",
        props: UNBALANCE,
        doc: "A mass unbalance on a body.",
    },
    Kind {
        name: "analysis",
        props: ANALYSIS,
        doc: "An analysis for `gear run`.",
    },
    Kind {
        name: "fit",
        props: FIT,
        doc: "Model updating for `gear fit`: params to vary within bounds and the measured values (natural frequencies, at rest or at a speed, critical speeds, mean mesh forces, load shares) to fit them to.",
    },
];

pub fn kind(name: &str) -> Option<&'static Kind> {
    KINDS.iter().find(|k| k.name == name)
}

impl Kind {
    pub fn prop(&self, name: &str) -> Option<&'static Prop> {
        self.props.iter().find(|p| p.name == name)
    }
}

impl Ctor {
    pub fn arg(&self, name: &str) -> Option<&'static Prop> {
        self.args.iter().find(|p| p.name == name)
    }
}

/// A short description of a type for messages: "a length (m)", "one of spur, helical".
pub fn describe(ty: &Ty) -> String {
    match ty {
        Ty::Qty(d) if d.is_none() => "a plain number".into(),
        Ty::Qty(d) => d.with_article(),
        Ty::Int => "a whole number".into(),
        Ty::Word(ws) => format!("one of {}", ws.join(", ")),
        Ty::Ref(ks) => format!("the name of a {}", ks.join(" or ")),
        Ty::Vec3(d) => format!("a vector [x, y, z] of {}", d.name().unwrap_or("quantities")),
        Ty::Direction => "an axis (x, y, z, -x, ... or [a, b, c])".into(),
        Ty::Ctor(cs) => format!(
            "a call to {}",
            cs.iter()
                .map(|c| format!("`{}(...)`", c.name))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Ty::List(t) => format!("a list of {}", plural(t)),
        Ty::NamedList(t) => format!(
            "a list of named {} entries `[name = value, ...]`",
            describe(t).trim_start_matches("a ")
        ),
        Ty::Str => "a string in double quotes".into(),
        Ty::Either(ts) => ts.iter().map(describe).collect::<Vec<_>>().join(", or "),
    }
}

/// What the entries of a list of `ty` are, in the plural: "lengths (m)", "names of gears
/// or disks", "words from x, y, z".
fn plural(ty: &Ty) -> String {
    match ty {
        Ty::Qty(d) if d.is_none() => "plain numbers".into(),
        Ty::Qty(d) => match (d.name(), d.si_unit()) {
            (Some("dimensionless"), _) => "dimensionless numbers".into(),
            (Some(n), u) => format!("{} ({u})", plural_noun(n)),
            (None, u) => format!("quantities in {u}"),
        },
        Ty::Int => "whole numbers".into(),
        Ty::Word(ws) => format!("words from {}", ws.join(", ")),
        Ty::Ref(ks) => format!(
            "names of {}",
            ks.iter()
                .map(|k| plural_noun(k))
                .collect::<Vec<_>>()
                .join(" or ")
        ),
        Ty::Vec3(d) => format!(
            "vectors [x, y, z] of {}",
            d.name().map_or("quantities".to_string(), plural_noun)
        ),
        Ty::Direction => "axes (x, y, z, -x, ... or [a, b, c])".into(),
        Ty::Ctor(cs) => format!(
            "calls to {}",
            cs.iter()
                .map(|c| format!("`{}(...)`", c.name))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        Ty::List(t) => format!("lists of {}", plural(t)),
        Ty::NamedList(t) => format!(
            "lists of named {} entries `[name = value, ...]`",
            describe(t).trim_start_matches("a ")
        ),
        Ty::Str => "strings in double quotes".into(),
        Ty::Either(ts) => ts.iter().map(plural).collect::<Vec<_>>().join(", or "),
    }
}

/// The plural of a quantity or item-kind name (`unbalance (mass times radius)`,
/// `rotational speed or frequency`, `moment of inertia`: each noun of the phrase).
fn plural_noun(name: &str) -> String {
    if let Some((a, b)) = name.split_once(" or ") {
        return format!("{} or {}", plural_noun(a), plural_noun(b));
    }
    if let Some((head, tail)) = name.split_once(" of ") {
        return format!("{} of {tail}", plural_noun(head));
    }
    if let Some((head, tail)) = name.split_once(" (") {
        return format!("{} ({tail}", plural_noun(head));
    }
    let (lead, word) = match name.rsplit_once(' ') {
        Some((l, w)) => (format!("{l} "), w),
        None => (String::new(), name),
    };
    let w = match word {
        "damping" => "damping values".to_string(),
        "modulus" => "moduli".to_string(),
        "analysis" => "analyses".to_string(),
        w if w.ends_with("ss") || w.ends_with('x') || w.ends_with("sh") => format!("{w}es"),
        w if w.ends_with('y') && !w.ends_with("ey") && !w.ends_with("ay") => {
            format!("{}ies", &w[..w.len() - 1])
        }
        w => format!("{w}s"),
    };
    format!("{lead}{w}")
}

#[cfg(test)]
fn default_text(p: &Prop) -> String {
    match (p.req, p.default) {
        (Req::Required, _) => "required".into(),
        (_, Some(d)) => format!("`{d}`"),
        _ => "optional".into(),
    }
}

#[cfg(test)]
fn range_text(r: Range, ty: &Ty) -> String {
    let dim = match ty {
        Ty::Qty(d) => *d,
        _ => Dim::NONE,
    };
    let q = |v: f64| crate::render::quantity(v, dim);
    match r {
        Range::Any => String::new(),
        Range::Positive => "> 0".into(),
        Range::NonNegative => ">= 0".into(),
        Range::Open(lo, hi) => format!("({}, {})", q(lo), q(hi)),
        Range::HalfOpen(lo, hi) => format!("[{}, {})", q(lo), q(hi)),
        Range::AtLeast(lo) => format!(">= {}", q(lo)),
    }
}

#[cfg(test)]
fn table(out: &mut String, props: &[Prop]) {
    out.push_str("| property | value | default | range | meaning |\n|---|---|---|---|---|\n");
    for p in props {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            p.name,
            describe(&p.ty).replace('|', "\\|"),
            default_text(p),
            range_text(p.range, &p.ty),
            p.doc.replace('|', "\\|")
        ));
    }
}

#[cfg(test)]
fn ctors_of(ty: &Ty, out: &mut Vec<&'static Ctor>) {
    match ty {
        Ty::Ctor(cs) => out.extend(cs.iter()),
        Ty::Either(ts) => ts.iter().for_each(|t| ctors_of(t, out)),
        Ty::List(t) | Ty::NamedList(t) => ctors_of(t, out),
        _ => {}
    }
}

#[cfg(test)]
/// The property reference of `docs/language.md`, generated from this table (a test
/// keeps the document in step with the schema).
pub fn reference_markdown() -> String {
    let mut out = String::new();
    for k in KINDS {
        out.push_str(&format!("### `{}`\n\n{}\n\n", k.name, k.doc));
        table(&mut out, k.props);
        let mut ctors = Vec::new();
        for p in k.props {
            let mut cs = Vec::new();
            ctors_of(&p.ty, &mut cs);
            for c in cs {
                ctors.push((p.name, c));
            }
        }
        let mut printed: Vec<&'static Ctor> = Vec::new();
        for (prop, c) in ctors {
            // `section` and `sections` share their constructors: print them once.
            if printed
                .iter()
                .any(|x| std::ptr::eq(x.args, c.args) && x.name == c.name)
            {
                continue;
            }
            printed.push(c);
            out.push_str(&format!("\n`{prop} = {}(...)`: {}\n\n", c.name, c.doc));
            table(&mut out, c.args);
        }
        out.push('\n');
    }
    out.push_str("### Renamed properties\n\nThe old names are still read, with warning W0770; write the new ones.\n\n| item | old name | new name |\n|---|---|---|\n");
    for (kind, old, new) in RENAMED {
        out.push_str(&format!("| `{kind}` | `{old}` | `{new}` |\n"));
    }
    out.push('\n');
    out
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    const BEGIN: &str = "<!-- BEGIN GENERATED: schema::reference_markdown() -->\n";
    const END: &str = "<!-- END GENERATED -->";

    /// The property reference in `docs/language.md` is generated from the schema; this
    /// test fails when they drift. `GEAR_BLESS=1 cargo test --lib schema::tests` rewrites
    /// the section.
    #[test]
    fn language_reference_matches_schema() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/language.md");
        let doc = std::fs::read_to_string(&path).unwrap();
        let (head, rest) = doc
            .split_once(BEGIN)
            .expect("generated section start marker");
        let (_, tail) = rest.split_once(END).expect("generated section end marker");
        let want = format!("{head}{BEGIN}{}{END}{tail}", super::reference_markdown());
        if std::env::var_os("GEAR_BLESS").is_some() {
            std::fs::write(&path, &want).unwrap();
            return;
        }
        assert!(
            doc == want,
            "docs/language.md is out of date with src/schema.rs: run `GEAR_BLESS=1 cargo test --lib schema::tests`"
        );
    }

    /// A list type reads as a plural: "a list of names of gears or disks", not "a list of
    /// name of a gear or disk".
    #[test]
    fn list_types_are_described_in_the_plural() {
        use super::{describe, Ty, BODY, LENGTH};
        use crate::units::Dim;
        let cases: [(Ty, &str); 6] = [
            (Ty::List(&BODY), "a list of names of gears or disks"),
            (Ty::List(&LENGTH), "a list of lengths (m)"),
            (Ty::List(&Ty::Qty(Dim::ANGLE)), "a list of angles (rad)"),
            (
                Ty::List(&Ty::Qty(Dim::SPEED)),
                "a list of rotational speeds or frequencies (rad/s)",
            ),
            (
                Ty::List(&Ty::Qty(Dim::TORSIONAL_DAMPING)),
                "a list of torsional damping values (N*m*s/rad)",
            ),
            (Ty::List(&Ty::Str), "a list of strings in double quotes"),
        ];
        for (ty, want) in cases {
            assert_eq!(describe(&ty), want);
        }
    }
}
