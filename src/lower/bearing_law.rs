//! Bearings whose matrices are more than constant symmetric ones: cross-coupled
//! coefficients (`kxy`, `kyx`, `cxy`, `cyx`; a non-symmetric K and C) and coefficients
//! given as tables over speed (`kx = table(speed = [...], value = [...])`, fluid-film
//! bearing data). The element graph keeps one [`BearingLaw`] per such bearing
//! (`ElementGraph::bearing_laws`); `assemble::System::at_speed` rebuilds the element's
//! matrices from it at each speed, and the assembler adds the skew part of a cross-coupled
//! element's matrices that it drops for every other element.
//!
//! A table is read at the speed of the shaft the bearing's `at` node is on: the magnitude
//! of the reference speed times that node's speed ratio (for a rotor without gears, the
//! reference speed itself). Between two table speeds the value is interpolated linearly;
//! outside the table the end value is used, and the commands refuse such a speed
//! ([`BearingLaw::outside_table`], E1101) before they use it.

use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::diagnostics::{codes, Diagnostic};
use crate::elements::{to_global12, to_global6, Bearing, ElementError};
use crate::render::number;
use crate::model::{Checked, ModelItem, Value};
use crate::syntax::ast::Span;

use super::dm;

/// The names of a bearing's stiffness coefficients in [`BearingCoefficients::k`] order.
pub const STIFFNESS_NAMES: [&str; 8] = ["kx", "ky", "kz", "krx", "kry", "krz", "kxy", "kyx"];
/// The names of a bearing's damping coefficients in [`BearingCoefficients::c`] order.
pub const DAMPING_NAMES: [&str; 8] = ["cx", "cy", "cz", "crx", "cry", "crz", "cxy", "cyx"];

/// A coefficient's value against speed: table speeds (rad/s, strictly increasing) and values (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedTable {
    pub speed: Vec<f64>,
    pub value: Vec<f64>,
    /// The `table(...)` call.
    pub span: Span,
}

impl SpeedTable {
    /// The value at `speed` (rad/s): linear between the two table speeds around it, the end
    /// value outside the table.
    pub fn at(&self, speed: f64) -> f64 {
        let (s, v) = (&self.speed, &self.value);
        let (Some(&first), Some(&last)) = (s.first(), s.last()) else {
            return 0.0;
        };
        if speed <= first {
            return v[0];
        }
        if speed >= last {
            return v[v.len() - 1];
        }
        // s[i] <= speed < s[i + 1]
        let i = s.partition_point(|&x| x <= speed) - 1;
        let t = (speed - s[i]) / (s[i + 1] - s[i]);
        v[i] + t * (v[i + 1] - v[i])
    }

    /// The table's speed range (rad/s).
    pub fn range(&self) -> (f64, f64) {
        (
            self.speed.first().copied().unwrap_or(0.0),
            self.speed.last().copied().unwrap_or(0.0),
        )
    }

    /// The table of a checked `table(speed = [...], value = [...])` value, if it is one.
    pub fn of(c: &Checked) -> Option<SpeedTable> {
        let Value::Call { name, args } = &c.value else {
            return None;
        };
        if name != "table" {
            return None;
        }
        let list = |key: &str| -> Option<Vec<f64>> {
            match &args.get(key)?.value {
                Value::List(xs) => xs.iter().map(Checked::si).collect(),
                _ => None,
            }
        };
        Some(SpeedTable {
            speed: list("speed")?,
            value: list("value")?,
            span: c.span,
        })
    }
}

/// One bearing coefficient: a constant or a table over speed.
#[derive(Debug, Clone, PartialEq)]
pub enum Coefficient {
    Constant(f64),
    Table(SpeedTable),
}

impl Coefficient {
    fn of(it: &ModelItem, name: &str) -> Coefficient {
        match it.get(name) {
            Some(c) => match SpeedTable::of(c) {
                Some(t) => Coefficient::Table(t),
                None => Coefficient::Constant(c.si().unwrap_or(0.0)),
            },
            None => Coefficient::Constant(0.0),
        }
    }

    /// The value at shaft speed `speed` (rad/s).
    pub fn at(&self, speed: f64) -> f64 {
        match self {
            Coefficient::Constant(v) => *v,
            Coefficient::Table(t) => t.at(speed),
        }
    }

    /// Whether the coefficient is zero at every speed.
    fn is_zero(&self) -> bool {
        match self {
            Coefficient::Constant(v) => *v == 0.0,
            Coefficient::Table(t) => t.value.iter().all(|&v| v == 0.0),
        }
    }
}

/// A bearing's 16 coefficients: `[x, y, z, rx, ry, rz, xy, yx]` of stiffness and damping.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingCoefficients {
    pub k: [Coefficient; 8],
    pub c: [Coefficient; 8],
}

impl BearingCoefficients {
    /// The coefficients of a checked `bearing` item (absent ones are zero).
    pub fn of(it: &ModelItem) -> BearingCoefficients {
        BearingCoefficients {
            k: STIFFNESS_NAMES.map(|n| Coefficient::of(it, n)),
            c: DAMPING_NAMES.map(|n| Coefficient::of(it, n)),
        }
    }

    /// The bearing element at shaft speed `speed` (rad/s).
    pub fn bearing_at(&self, speed: f64) -> Result<Bearing, ElementError> {
        let k: Vec<f64> = self.k.iter().map(|c| c.at(speed)).collect();
        let c: Vec<f64> = self.c.iter().map(|c| c.at(speed)).collect();
        let six = |v: &[f64]| [v[0], v[1], v[2], v[3], v[4], v[5]];
        Bearing::new(six(&k), six(&c))?.with_cross([k[6], k[7]], [c[6], c[7]])
    }

    /// Whether any coefficient is a table.
    pub fn is_speed_dependent(&self) -> bool {
        self.k
            .iter()
            .chain(&self.c)
            .any(|c| matches!(c, Coefficient::Table(_)))
    }

    /// Whether a cross-coupled coefficient is nonzero at some speed.
    pub fn is_cross_coupled(&self) -> bool {
        [&self.k[6], &self.k[7], &self.c[6], &self.c[7]]
            .iter()
            .any(|c| !c.is_zero())
    }

    /// Whether some damping coefficient is nonzero at some speed.
    pub fn has_damping(&self) -> bool {
        self.c.iter().any(|c| !c.is_zero())
    }

    /// Every table with the coefficient's name.
    pub fn tables(&self) -> impl Iterator<Item = (&'static str, &SpeedTable)> {
        STIFFNESS_NAMES
            .iter()
            .zip(&self.k)
            .chain(DAMPING_NAMES.iter().zip(&self.c))
            .filter_map(|(n, c)| match c {
                Coefficient::Table(t) => Some((*n, t)),
                Coefficient::Constant(_) => None,
            })
    }
}

/// Where a bearing sits: the frame of its `at` node (its coefficients' axes), and for a
/// bearing between two nodes the two nodes' positions in that frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingPlacement {
    pub frame: Matrix3<f64>,
    pub between: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl BearingPlacement {
    /// The global-frame stiffness and damping of bearing `b` placed here (6x6 to ground, or
    /// 12x12 between the two nodes with the bearing point at `at`).
    pub fn matrices(&self, b: &Bearing) -> (DMatrix<f64>, DMatrix<f64>) {
        let r = &self.frame;
        match &self.between {
            None => (
                dm(&to_global6(&b.stiffness(), r)),
                dm(&to_global6(&b.damping(), r)),
            ),
            Some((p1, p2)) => (
                dm(&to_global12(&b.stiffness_between_offset(p1, p2, p1), r)),
                dm(&to_global12(&b.damping_between_offset(p1, p2, p1), r)),
            ),
        }
    }
}

/// A cross-coupled or speed-dependent bearing as the system keeps it.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingLaw {
    /// Index of the bearing's element in `ElementGraph::elements`.
    pub element: usize,
    pub name: String,
    pub span: Span,
    pub coefficients: BearingCoefficients,
    pub placement: BearingPlacement,
    /// Signed speed of the `at` node over the reference speed.
    pub speed_ratio: f64,
}

impl BearingLaw {
    /// The shaft speed (rad/s) the tables are read at, for reference speed `reference`.
    pub fn shaft_speed(&self, reference: f64) -> f64 {
        (reference * self.speed_ratio).abs()
    }

    /// The element's global stiffness and damping (damping `None` when it is zero at every
    /// speed) at reference speed `reference` (rad/s).
    pub fn matrices_at(
        &self,
        reference: f64,
    ) -> Result<(DMatrix<f64>, Option<DMatrix<f64>>), ElementError> {
        let b = self.coefficients.bearing_at(self.shaft_speed(reference))?;
        let (k, c) = self.placement.matrices(&b);
        Ok((k, self.coefficients.has_damping().then_some(c)))
    }

    /// The first table whose speed range does not hold the shaft speed at reference speed
    /// `reference` (rad/s): `(coefficient, its table, the shaft speed)`.
    pub fn outside_table(&self, reference: f64) -> Option<(&'static str, &SpeedTable, f64)> {
        let w = self.shaft_speed(reference);
        self.coefficients.tables().find_map(|(n, t)| {
            let (lo, hi) = t.range();
            // A relative margin for speeds given in other units than the table's.
            let tol = 1e-9 * hi.abs().max(1.0);
            (w < lo - tol || w > hi + tol).then_some((n, t, w))
        })
    }
}

/// E1101: a speed outside the table of coefficient `coefficient` of bearing `bearing`
/// (`shaft` the bearing's shaft speed, rad/s), pointing at `span`.
pub fn outside_table_diagnostic(
    bearing: &str,
    coefficient: &str,
    table: &SpeedTable,
    shaft: f64,
    span: Span,
) -> Diagnostic {
    let (lo, hi) = table.range();
    Diagnostic::error(
        codes::BEARING_TABLE_RANGE,
        format!(
            "bearing `{bearing}`: its shaft turns at {} rpm, outside the table of `{coefficient}` ({} to {} rpm)",
            number(shaft * RPM),
            number(lo * RPM),
            number(hi * RPM)
        ),
    )
    .primary(span, "table over speed")
    .help(format!(
        "run at speeds the bearing data covers ({} to {} rpm at its shaft), or extend the table",
        number(lo * RPM),
        number(hi * RPM)
    ))
}

const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);
