//! Lowering: the checked [`Model`] becomes an [`ElementGraph`]: nodes with frames, a global DOF
//! map, and elements whose matrices come from `crate::elements`, each remembering the item
//! (and span) it came from so that a solver error can point back at the model.
//!
//! # Node order and DOF numbering (stable, documented)
//! Nodes are numbered in source order of the items that declare them: a shaft contributes its
//! stations in order with the interior nodes of its split segments between them (interior nodes
//! are named `STATION.k`, `k = 1..elements_per_segment-1`, after the station that starts the
//! segment); a `node` item contributes itself. Every node keeps the same DOF subset, the model's
//! `dofs` (`x, y, z, rx, ry, rz` by default), numbered node by node in that order: global DOF
//! `i * n_kept + j` is the `j`-th kept DOF of node `i`.
//!
//! # Frames
//! A node's DOFs are in its own frame: local `z` along the node's axis (the shaft axis), local
//! `x, y` from `frame_from_axis` (for a node on the global `z` axis these are the global axes).
//! Elements are built in the global frame and projected onto the kept node-frame DOFs, so a
//! torsional model (`dofs = torsional`) gets the same physics restricted to each node's spin.
//!
//! # Speeds
//! The gyroscopic matrix of every element is stored per rad/s of the *reference* speed: each
//! rotor and shaft element is scaled by its own node's signed speed ratio (`Model::node_ratios`),
//! so `G(speed) = speed * G_unit`.

pub mod analysis;
pub mod bearing_law;
pub mod carrier;
pub mod clearance;
pub mod helical;
pub mod law;
pub mod mesh;
pub mod stiffness;

use std::collections::BTreeMap;

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};

use crate::diagnostics::{codes, Diagnostic};
use crate::elements::{
    frame_from_axis, to_global12, to_global6, Bearing, ElementError, Material, RigidRotor,
    ShaftElement, ShaftSection, TorsionalCoupling,
};
use crate::model::{Checked, Model, ModelItem, Value};
use crate::syntax::ast::Span;

pub use bearing_law::{BearingCoefficients, BearingLaw, BearingPlacement};
pub use carrier::CarrierFrame;
pub use clearance::ClearanceElement;
pub use law::{MeshDynamics, MeshFriction};
pub use mesh::{DampingRatio, HelicalParts, MeshElement};

/// Names of the six node DOFs, in order.
pub const DOF_NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// A node of the element graph.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphNode {
    /// Node name (`shaft.station`, or `shaft.station.k` inside a shaft segment).
    pub name: String,
    /// Shaft (or `node` item) the node belongs to.
    pub owner: String,
    /// Component used in mode descriptions: the shaft, or the body at a lumped node.
    pub component: String,
    /// Position in the global frame (m).
    pub position: [f64; 3],
    /// Unit vector of the node's axis in the global frame.
    pub axis: [f64; 3],
    /// Columns: the node frame's x, y, z in global coordinates.
    pub frame: Matrix3<f64>,
    /// Signed speed over the reference speed, about the node's axis.
    pub speed_ratio: f64,
    /// Span of the declaration (the station or node name).
    pub span: Span,
    /// True for nodes created by splitting a shaft segment.
    pub interior: bool,
}

/// Global DOF numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    /// Kept DOFs per node, indices into [`DOF_NAMES`].
    pub kept: Vec<usize>,
    /// `(node index, dof index)` of every global DOF.
    pub labels: Vec<(usize, usize)>,
}

impl DofMap {
    /// Number of global DOFs.
    pub fn len(&self) -> usize {
        self.labels.len()
    }
    /// Whether the map has no DOF.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }
    /// Global index of `dof` (0..6) at `node`, if kept.
    pub fn index(&self, node: usize, dof: usize) -> Option<usize> {
        self.kept
            .iter()
            .position(|&d| d == dof)
            .map(|j| node * self.kept.len() + j)
    }
}

/// What an element is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ElementKind {
    /// A Timoshenko shaft element.
    Shaft,
    /// A rigid body (gear or disk) at a node.
    Rotor,
    /// A bearing (to ground or between two nodes).
    Bearing,
    /// A coupling or spline between two nodes.
    Coupling,
    /// A gear mesh.
    Mesh,
}

impl ElementKind {
    /// The kind as a word (`shaft`, `rotor`, `bearing`, `coupling`, `mesh`).
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Shaft => "shaft",
            ElementKind::Rotor => "rotor",
            ElementKind::Bearing => "bearing",
            ElementKind::Coupling => "coupling",
            ElementKind::Mesh => "mesh",
        }
    }
}

/// One element: matrices in the global frame on its nodes' 6 DOFs each (node order as in
/// `nodes`). `g` is per rad/s of the reference speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    /// What it is.
    pub kind: ElementKind,
    /// Unique element name, e.g. `s1[0]` for the first element of shaft `s1`.
    pub name: String,
    /// The model item it comes from.
    pub source: String,
    /// Span of the source item.
    pub span: Span,
    /// Its nodes (indices into [`ElementGraph::nodes`]).
    pub nodes: Vec<usize>,
    /// Mass matrix (kg, kg m^2), when it has one.
    pub m: Option<DMatrix<f64>>,
    /// Stiffness matrix (N/m, N m/rad), when it has one.
    pub k: Option<DMatrix<f64>>,
    /// Damping matrix (N s/m, N m s/rad), when it has one.
    pub c: Option<DMatrix<f64>>,
    /// Gyroscopic matrix per rad/s of reference speed, when it has one.
    pub g: Option<DMatrix<f64>>,
}

/// The time dependence the `torque` and `force` items share,
/// `mean + amplitude cos(w t + phase)`: the mean enters the system's mean load
/// (`gear static`), the harmonic part the time and frequency responses.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicLoad {
    /// Mean value (N m for a torque, N for a force).
    pub mean: f64,
    /// Amplitude of the harmonic part (N m for a torque, N for a force).
    pub amplitude: f64,
    /// Frequency of the harmonic part (Hz), when given as a frequency.
    pub frequency_hz: Option<f64>,
    /// Frequency of the harmonic part as a multiple of the node's speed.
    pub order: Option<f64>,
    /// Phase of the harmonic part (rad).
    pub phase: f64,
}

impl HarmonicLoad {
    /// The load's time dependence as its item gives it (SI values; absent terms zero).
    fn of_item(it: &ModelItem) -> HarmonicLoad {
        HarmonicLoad {
            mean: it.si("mean").unwrap_or(0.0),
            amplitude: it.si("amplitude").unwrap_or(0.0),
            frequency_hz: it.si("frequency"),
            order: it.si("order"),
            phase: it.si("phase").unwrap_or(0.0),
        }
    }

    /// Whether the load is zero at all times.
    pub fn is_zero(&self) -> bool {
        self.mean == 0.0 && self.amplitude == 0.0
    }

    /// The harmonic part's frequency (rad/s) with the node turning at `shaft` (rad/s,
    /// either sign): the given frequency, or the order (1 by default) of the shaft.
    pub fn frequency(&self, shaft: f64) -> f64 {
        match (self.frequency_hz, self.order) {
            (Some(f), _) => 2.0 * std::f64::consts::PI * f,
            (None, Some(o)) => o * shaft.abs(),
            (None, None) => shaft.abs(),
        }
    }
}

/// An external torque on a node (about the node axis), `mean + amplitude cos(w t + phase)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueLoad {
    /// The load item's name.
    pub name: String,
    /// The node it acts on (index into [`ElementGraph::nodes`]).
    pub node: usize,
    /// Its mean and harmonic part (N m).
    pub harmonic: HarmonicLoad,
    /// Span of the load item.
    pub span: Span,
}

/// An external force on a node along a fixed unit `direction` of the node's frame,
/// `F(t) = mean + amplitude cos(w t + phase)` (the `force` item).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceLoad {
    /// The item's name.
    pub name: String,
    /// Index of the node it acts on.
    pub node: usize,
    /// Unit vector in the node's frame (`x`, `y`, `z` of the node's DOFs).
    pub direction: [f64; 3],
    /// Its mean and harmonic part (N).
    pub harmonic: HarmonicLoad,
    /// Span of the force item.
    pub span: Span,
}

impl ForceLoad {
    /// The global DOFs the force acts on with their share of it (the direction's
    /// components on the node's kept translations), or the first translation the
    /// direction needs that the model leaves out.
    pub fn components(&self, dofs: &DofMap) -> Result<Vec<(usize, f64)>, usize> {
        let mut out = Vec::new();
        for (j, &d) in self.direction.iter().enumerate() {
            if d == 0.0 {
                continue;
            }
            match dofs.index(self.node, j) {
                Some(i) => out.push((i, d)),
                None => return Err(j),
            }
        }
        Ok(out)
    }
}

/// A mass unbalance on a body.
#[derive(Debug, Clone, PartialEq)]
pub struct UnbalanceLoad {
    /// The load item's name.
    pub name: String,
    /// The node of the unbalanced body.
    pub node: usize,
    /// kg m.
    pub amount: f64,
    /// Angular position of the unbalance at t = 0 (rad).
    pub phase: f64,
    /// Span of the load item.
    pub span: Span,
}

/// A body (gear or disk) placed at a node.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The gear or disk item's name.
    pub name: String,
    /// The node it sits at.
    pub node: usize,
    /// Mass (kg).
    pub mass: f64,
    /// Diametral moment of inertia (kg m^2).
    pub jd: f64,
    /// Polar moment of inertia (kg m^2).
    pub jp: f64,
    /// Tooth count for gears.
    pub teeth: Option<i64>,
}

/// The lowered model.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementGraph {
    /// The model's title, when it has one.
    pub title: Option<String>,
    /// Nodes in source order (shaft interiors included).
    pub nodes: Vec<GraphNode>,
    /// Which global DOFs each node keeps.
    pub dofs: DofMap,
    /// Elements with their matrices.
    pub elements: Vec<Element>,
    /// Gear meshes with their coupling vectors and laws.
    pub meshes: Vec<MeshElement>,
    /// Bearing and spline clearances (module `clearance`), in item order.
    pub clearances: Vec<ClearanceElement>,
    /// The cross-coupled and speed-dependent bearings (module `bearing_law`), in item
    /// order: what the system needs to form their matrices at any speed.
    pub bearing_laws: Vec<BearingLaw>,
    /// Gears and disks with their mass properties.
    pub bodies: Vec<Body>,
    /// Torque loads.
    pub torques: Vec<TorqueLoad>,
    /// The `force` items, in item order.
    pub forces: Vec<ForceLoad>,
    /// Mass unbalances.
    pub unbalances: Vec<UnbalanceLoad>,
    /// The model's reference speed (rad/s), if given.
    pub reference_speed: Option<f64>,
    /// The reference body, if given.
    pub reference: Option<String>,
    /// The reduction of the time response (`model { reduction = ... }`, `--reduction`).
    pub(crate) reduction: crate::reduction::Reduction,
    /// Where the model sets it (`None`: the default, or `--reduction`).
    pub(crate) reduction_span: Option<Span>,
    /// Warnings found while lowering.
    pub warnings: Vec<Diagnostic>,
    /// The frame turning with a planetary's carrier, when its translations are in it.
    pub carrier_frame: Option<CarrierFrame>,
}

impl ElementGraph {
    /// The index of the node named `name`.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }
    /// The whirl of unbalance `u` at reference speed `speed` (rad/s): the magnitude
    /// `m e w_s^2` of its force (`w_s` its body's spin, absolute) and the force's signed
    /// angular frequency in the node's frame: `w_s` signed about the node's axis (a shaft
    /// turning backwards about its axis whirls its unbalance backwards), less the
    /// carrier's speed in a model whose translations are in the carrier frame (a planet's
    /// unbalance turns at the planet's speed relative to the carrier there; the carrier's
    /// own is a constant force in its frame).
    pub fn unbalance_whirl(&self, u: &UnbalanceLoad, speed: f64) -> (f64, f64) {
        let spin = self.nodes[u.node].speed_ratio * speed;
        let carrier = self.carrier_frame.as_ref().map_or(0.0, |c| c.ratio * speed);
        (u.amount * spin * spin, spin - carrier)
    }
    /// Label of a global DOF, e.g. `b.rz`.
    pub fn dof_label(&self, i: usize) -> String {
        let (n, d) = self.dofs.labels[i];
        format!("{}.{}", self.nodes[n].name, DOF_NAMES[d])
    }
}

/// Lower a checked model. Errors are diagnostics pointing at the items involved.
pub fn lower(model: &Model) -> Result<ElementGraph, Vec<Diagnostic>> {
    let mut l = Lowerer {
        model,
        errors: Vec::new(),
        warnings: Vec::new(),
        nodes: Vec::new(),
        index: BTreeMap::new(),
        clearances: Vec::new(),
    };
    let graph = l.run();
    if l.errors.is_empty() {
        Ok(graph)
    } else {
        Err(l.errors)
    }
}

pub(crate) struct Lowerer<'a> {
    pub(crate) model: &'a Model,
    pub(crate) errors: Vec<Diagnostic>,
    pub(crate) warnings: Vec<Diagnostic>,
    pub(crate) nodes: Vec<GraphNode>,
    pub(crate) index: BTreeMap<String, usize>,
    pub(crate) clearances: Vec<ClearanceElement>,
}

/// A shaft as its elements are built from it: stations, split, material, sections, frame.
struct ShaftLayout {
    /// Station names and their positions along the axis.
    stations: Vec<(String, f64)>,
    /// Elements per segment.
    per: usize,
    material: Material,
    /// Stiffness-proportional damping coefficient of the material.
    beta: f64,
    /// Section of each segment (`None` where it cannot be built).
    sections: Vec<Option<ShaftSection>>,
    /// Global position of the axis coordinate 0.
    origin: [f64; 3],
    axis: [f64; 3],
    frame: Matrix3<f64>,
    /// Signed speed of the shaft over the reference speed.
    ratio: f64,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

pub(crate) fn dm<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

impl<'a> Lowerer<'a> {
    fn err_item(&mut self, it: &ModelItem, e: ElementError) {
        self.errors.push(
            Diagnostic::error(
                codes::ELEMENT,
                format!("{} `{}` cannot be built: {e}", it.kind, it.name),
            )
            .primary(it.name_span, "in this item")
            .help("check the values of this item"),
        );
    }

    fn add_node(&mut self, n: GraphNode) {
        self.index.insert(n.name.clone(), self.nodes.len());
        self.nodes.push(n);
    }

    fn frame(&mut self, axis: [f64; 3]) -> Matrix3<f64> {
        frame_from_axis(&v3(axis)).unwrap_or_else(|_| Matrix3::identity())
    }

    fn ratio(&self, node: &str) -> f64 {
        self.model.node_ratios.get(node).copied().unwrap_or(0.0)
    }

    fn make_node(&mut self, name: &str, owner: &str) {
        let Some(n) = self.model.nodes.get(name) else {
            return;
        };
        let frame = self.frame(n.axis);
        let node = GraphNode {
            name: n.name.clone(),
            owner: owner.to_string(),
            component: owner.to_string(),
            position: n.position,
            axis: n.axis,
            frame,
            speed_ratio: self.ratio(name),
            span: n.span,
            interior: false,
        };
        self.add_node(node);
    }

    fn run(&mut self) -> ElementGraph {
        let model = self.model;
        let mut elements = Vec::new();
        self.nodes_and_shafts(&mut elements);
        let bodies = self.bodies(&mut elements);
        let mut bearing_laws = Vec::new();
        // Bearings, couplings.
        for it in model.order.iter().filter_map(|n| model.items.get(n)) {
            match it.kind.as_str() {
                "bearing" => self.bearing(it, &mut elements, &mut bearing_laws),
                "coupling" | "spline" => self.coupling(it, &bodies, &mut elements),
                _ => {}
            }
        }
        let meshes = self.meshes(&bodies, &mut elements);
        let (torques, forces, unbalances) = self.loads();
        let kept = model.dofs();
        if !kept.contains(&5) {
            self.torques_without_spin(&torques);
        }
        self.forces_on_kept_dofs(&forces, &kept);
        let carrier_frame = self.carrier_frame(&kept);
        let labels = (0..self.nodes.len())
            .flat_map(|n| kept.iter().map(move |&d| (n, d)))
            .collect();
        let mi = model.model_item();
        ElementGraph {
            title: mi.and_then(|m| match m.get("title").map(|c| &c.value) {
                Some(Value::Str(s)) => Some(s.clone()),
                _ => None,
            }),
            nodes: std::mem::take(&mut self.nodes),
            dofs: DofMap { kept, labels },
            elements,
            meshes,
            clearances: std::mem::take(&mut self.clearances),
            bearing_laws,
            bodies,
            torques,
            forces,
            unbalances,
            reference_speed: mi.and_then(|m| m.si("speed")),
            reference: mi.and_then(|m| m.word("reference")).map(str::to_string),
            reduction: mi
                .and_then(|m| m.get("reduction"))
                .map(reduction_of)
                .unwrap_or_default(),
            reduction_span: mi
                .and_then(|m| m.get("reduction"))
                .filter(|c| !c.defaulted)
                .map(|c| c.span),
            warnings: std::mem::take(&mut self.warnings),
            carrier_frame,
        }
    }

    /// Nodes, in source order, with shaft elements; then the nodes no item declares in
    /// order (in name order).
    fn nodes_and_shafts(&mut self, elements: &mut Vec<Element>) {
        let model = self.model;
        for name in &model.order {
            let Some(it) = model.items.get(name) else {
                continue;
            };
            match it.kind.as_str() {
                "shaft" => self.shaft(it, elements),
                "node" if !self.index.contains_key(&it.name) => {
                    self.make_node(&it.name, &it.name);
                }
                _ => {}
            }
        }
        for (name, n) in &model.nodes {
            if !self.index.contains_key(name) {
                let owner = n.owner.clone();
                self.make_node(name, &owner);
            }
        }
    }

    /// Gears and disks as rigid rotors at their nodes; a lumped node takes the name of the
    /// body it carries.
    fn bodies(&mut self, elements: &mut Vec<Element>) -> Vec<Body> {
        let model = self.model;
        let mut bodies = Vec::new();
        for it in model.order.iter().filter_map(|n| model.items.get(n)) {
            if it.kind != "gear" && it.kind != "disk" {
                continue;
            }
            let Some(node) = it.word("at").and_then(|n| self.index.get(n).copied()) else {
                continue;
            };
            let mass = it.si("mass").unwrap_or(0.0);
            let jp = it.si("polar_inertia").unwrap_or(0.0);
            let jd = it.si("diametral_inertia").unwrap_or(jp / 2.0);
            if !(mass.is_finite() && mass >= 0.0 && jp >= 0.0 && jd >= 0.0) {
                self.err_item(
                    it,
                    ElementError::Negative {
                        what: "mass or inertia",
                        value: mass.min(jp).min(jd),
                    },
                );
                continue;
            }
            let rotor = RigidRotor { mass, jd, jp };
            let r = self.nodes[node].frame;
            let ratio = self.nodes[node].speed_ratio;
            elements.push(Element {
                kind: ElementKind::Rotor,
                name: it.name.clone(),
                source: it.name.clone(),
                span: it.name_span,
                nodes: vec![node],
                m: Some(dm(&to_global6(&rotor.mass_matrix(), &r))),
                k: None,
                c: None,
                g: (jp > 0.0 && ratio != 0.0)
                    .then(|| dm(&(to_global6(&rotor.gyroscopic(), &r) * ratio))),
            });
            let teeth = match it.get("teeth").map(|c| &c.value) {
                Some(Value::Int(z)) => Some(*z),
                _ => None,
            };
            bodies.push(Body {
                name: it.name.clone(),
                node,
                mass,
                jd,
                jp,
                teeth,
            });
        }
        for b in &bodies {
            let n = &mut self.nodes[b.node];
            if n.owner == n.name && n.component == n.name {
                n.component = b.name.clone();
            }
        }
        bodies
    }

    /// Meshes in source order, each with its stiffness (and damping) element.
    fn meshes(&mut self, bodies: &[Body], elements: &mut Vec<Element>) -> Vec<MeshElement> {
        let model = self.model;
        let mut meshes = Vec::new();
        for it in model.order.iter().filter_map(|n| model.items.get(n)) {
            if it.kind == "mesh" {
                if let Some(m) = self.mesh(it, bodies) {
                    elements.push(Element {
                        kind: ElementKind::Mesh,
                        name: it.name.clone(),
                        source: it.name.clone(),
                        span: it.name_span,
                        nodes: m.nodes.to_vec(),
                        m: None,
                        k: Some(m.stiffness_matrix()),
                        c: (m.damping > 0.0).then(|| m.damping_matrix()),
                        g: None,
                    });
                    meshes.push(m);
                }
            }
        }
        meshes
    }

    /// Torques, forces and unbalances on the nodes of their bodies.
    fn loads(&mut self) -> (Vec<TorqueLoad>, Vec<ForceLoad>, Vec<UnbalanceLoad>) {
        let model = self.model;
        let mut torques = Vec::new();
        let mut forces = Vec::new();
        let mut unbalances = Vec::new();
        for it in model.order.iter().filter_map(|n| model.items.get(n)) {
            let at = it.word("at").map(|a| self.body_node(a));
            match (it.kind.as_str(), at.flatten()) {
                ("torque", Some(node)) => torques.push(TorqueLoad {
                    name: it.name.clone(),
                    node,
                    harmonic: HarmonicLoad::of_item(it),
                    span: it.name_span,
                }),
                ("force", Some(node)) => forces.push(ForceLoad {
                    name: it.name.clone(),
                    node,
                    direction: match it.get("direction").map(|c| &c.value) {
                        Some(Value::Vec3(v, _)) => *v,
                        _ => [0.0; 3],
                    },
                    harmonic: HarmonicLoad::of_item(it),
                    span: it.name_span,
                }),
                ("unbalance", Some(node)) => unbalances.push(UnbalanceLoad {
                    name: it.name.clone(),
                    node,
                    amount: it.si("amount").unwrap_or(0.0),
                    phase: it.si("phase").unwrap_or(0.0),
                    span: it.name_span,
                }),
                _ => {}
            }
        }
        (torques, forces, unbalances)
    }

    /// A force acts on its node's translations along its direction: a component on a
    /// translation the model's `dofs` leave out is an error (as a torque without `rz`).
    fn forces_on_kept_dofs(&mut self, forces: &[ForceLoad], kept: &[usize]) {
        for f in forces {
            if f.harmonic.is_zero() {
                continue;
            }
            if let Some(j) = (0..3).find(|&j| f.direction[j] != 0.0 && !kept.contains(&j)) {
                let name = DOF_NAMES[j];
                self.errors.push(
                    Diagnostic::error(
                        codes::UNSUPPORTED,
                        format!(
                            "force `{}` has a component along `{name}`, which the model's `dofs` leave out",
                            f.name
                        ),
                    )
                    .primary(f.span, "this force")
                    .help(format!(
                        "keep `{name}` in `dofs`, or give the force a `direction` in the kept translations"
                    )),
                );
            }
        }
    }

    /// A torque acts on `rz`: in a model that leaves `rz` out it is an error.
    fn torques_without_spin(&mut self, torques: &[TorqueLoad]) {
        for t in torques {
            if !t.harmonic.is_zero() {
                self.errors.push(
                    Diagnostic::error(
                        codes::UNSUPPORTED,
                        format!(
                            "torque `{}` acts on `rz`, which the model's `dofs` leave out",
                            t.name
                        ),
                    )
                    .primary(t.span, "this torque")
                    .help("keep `rz` in `dofs`"),
                );
            }
        }
    }

    /// Node of a body, or the node itself.
    fn body_node(&self, name: &str) -> Option<usize> {
        if let Some(i) = self.index.get(name) {
            return Some(*i);
        }
        let at = self.model.items.get(name)?.word("at")?;
        self.index.get(at).copied()
    }

    fn material(&mut self, it: &ModelItem) -> Option<(Material, f64)> {
        let mat = self.model.items.get(it.word("material")?)?;
        let e = mat.si("E")?;
        let g = match mat.si("G") {
            Some(g) => g,
            None => e / (2.0 * (1.0 + mat.si("nu").unwrap_or(0.3))),
        };
        let rho = mat.si("rho")?;
        match Material::new(e, g, rho) {
            Ok(m) => Some((m, mat.si("damping").unwrap_or(0.0))),
            Err(e) => {
                self.err_item(mat, e);
                None
            }
        }
    }

    fn shaft(&mut self, it: &ModelItem, elements: &mut Vec<Element>) {
        let Some(sh) = self.shaft_layout(it) else {
            return;
        };
        let mut prev: Option<usize> = None;
        let mut count = 0;
        for (si, (name, _)) in sh.stations.iter().enumerate() {
            if si == 0 {
                self.make_node(name, &it.name);
                prev = self.index.get(name).copied();
                continue;
            }
            // The segment ending at this station, with its interior nodes.
            let Some(start) = prev else {
                return;
            };
            match self.shaft_segment(it, &sh, si, start, &mut count, elements) {
                Some(end) => prev = Some(end),
                None => return,
            }
        }
    }

    /// What a shaft's elements are built from; `None` (with an error where the values are
    /// wrong) when a part is missing.
    fn shaft_layout(&mut self, it: &ModelItem) -> Option<ShaftLayout> {
        let stations: Vec<(String, f64)> = match it.get("stations").map(|c| &c.value) {
            Some(Value::Named(v)) => v
                .iter()
                .filter_map(|(n, c)| Some((n.clone(), c.si()?)))
                .collect(),
            _ => return None,
        };
        let per = match it.get("elements_per_segment").map(|c| &c.value) {
            Some(Value::Int(n)) if *n >= 1 => *n as usize,
            _ => crate::schema::defaults::ELEMENTS_PER_SEGMENT,
        };
        let (material, beta) = self.material(it)?;
        let sections: Vec<Option<ShaftSection>> = match (it.get("section"), it.get("sections")) {
            (Some(s), _) => vec![section(s); stations.len().saturating_sub(1)],
            (
                None,
                Some(Checked {
                    value: Value::List(l),
                    ..
                }),
            ) => l.iter().map(section).collect(),
            _ => return None,
        };
        let first = stations.first()?;
        let origin = self.model.nodes.get(&first.0).map(|n| {
            let p = n.position;
            [
                p[0] - n.axis[0] * first.1,
                p[1] - n.axis[1] * first.1,
                p[2] - n.axis[2] * first.1,
            ]
        })?;
        let axis = self.model.nodes.get(&first.0).map(|n| n.axis)?;
        let frame = self.frame(axis);
        let ratio = self.ratio(&first.0);
        Some(ShaftLayout {
            stations,
            per,
            material,
            beta,
            sections,
            origin,
            axis,
            frame,
            ratio,
        })
    }

    /// The elements of segment `si` (from station `si - 1`, node `start`), split into
    /// `per` elements with interior nodes between them; the node it ends at, or `None`
    /// after an error.
    fn shaft_segment(
        &mut self,
        it: &ModelItem,
        sh: &ShaftLayout,
        si: usize,
        start: usize,
        count: &mut usize,
        elements: &mut Vec<Element>,
    ) -> Option<usize> {
        let (name, s) = &sh.stations[si];
        let (pname, ps) = &sh.stations[si - 1];
        let (per, frame, ratio, origin, axis) = (sh.per, sh.frame, sh.ratio, sh.origin, sh.axis);
        let Some(Some(sec)) = sh.sections.get(si - 1).copied() else {
            self.errors.push(
                Diagnostic::error(
                    codes::ELEMENT,
                    format!(
                        "shaft `{}` has no usable section for segment {}",
                        it.name, si
                    ),
                )
                .primary(it.name_span, "in this shaft"),
            );
            return None;
        };
        let len = (s - ps) / per as f64;
        let el = match ShaftElement::new(len, sec, sh.material) {
            Ok(e) => e,
            Err(e) => {
                self.err_item(it, e);
                return None;
            }
        };
        let (m, k, g) = (
            dm(&to_global12(&el.mass(), &frame)),
            dm(&to_global12(&el.stiffness(), &frame)),
            dm(&(to_global12(&el.gyroscopic(), &frame) * ratio)),
        );
        let c = (sh.beta > 0.0).then(|| dm(&to_global12(&el.damping(sh.beta), &frame)));
        let mut prev = start;
        for k_el in 0..per {
            let end = if k_el + 1 == per {
                self.make_node(name, &it.name);
                *self.index.get(name)?
            } else {
                let z = ps + len * (k_el + 1) as f64;
                let n = GraphNode {
                    name: format!("{pname}.{}", k_el + 1),
                    owner: it.name.clone(),
                    component: it.name.clone(),
                    position: [
                        origin[0] + axis[0] * z,
                        origin[1] + axis[1] * z,
                        origin[2] + axis[2] * z,
                    ],
                    axis,
                    frame,
                    speed_ratio: ratio,
                    span: it.name_span,
                    interior: true,
                };
                self.add_node(n);
                self.nodes.len() - 1
            };
            elements.push(Element {
                kind: ElementKind::Shaft,
                name: format!("{}[{count}]", it.name),
                source: it.name.clone(),
                span: it.name_span,
                nodes: vec![prev, end],
                m: Some(m.clone()),
                k: Some(k.clone()),
                c: c.clone(),
                g: (ratio != 0.0).then(|| g.clone()),
            });
            *count += 1;
            prev = end;
        }
        Some(prev)
    }

    /// A bearing's element at the model's reference speed; a cross-coupled or
    /// speed-dependent one also leaves its [`BearingLaw`] in `laws`.
    fn bearing(&mut self, it: &ModelItem, elements: &mut Vec<Element>, laws: &mut Vec<BearingLaw>) {
        let Some(a) = it.word("at").and_then(|n| self.index.get(n).copied()) else {
            return;
        };
        let coefficients = BearingCoefficients::of(it);
        let r = self.nodes[a].frame;
        let to = it.word("to").and_then(|n| self.index.get(n).copied());
        let placement = BearingPlacement {
            frame: r,
            // Offsets in the frame of `at`, bearing point at `at`.
            between: to.map(|t| {
                (
                    r.transpose() * v3(self.nodes[a].position),
                    r.transpose() * v3(self.nodes[t].position),
                )
            }),
        };
        let law = BearingLaw {
            element: elements.len(),
            name: it.name.clone(),
            span: it.name_span,
            coefficients,
            placement,
            speed_ratio: self.nodes[a].speed_ratio,
        };
        let reference = self
            .model
            .model_item()
            .and_then(|m| m.si("speed"))
            .unwrap_or(0.0);
        let (km, cm) = match law.matrices_at(reference) {
            Ok(m) => m,
            Err(e) => return self.err_item(it, e),
        };
        let nodes = match to {
            None => vec![a],
            Some(t) => vec![a, t],
        };
        self.bearing_clearances(it, &nodes);
        elements.push(Element {
            kind: ElementKind::Bearing,
            name: it.name.clone(),
            source: it.name.clone(),
            span: it.name_span,
            nodes,
            m: None,
            k: Some(km),
            c: cm,
            g: None,
        });
        if law.coefficients.is_speed_dependent() || law.coefficients.is_cross_coupled() {
            laws.push(law);
        }
    }

    fn coupling(&mut self, it: &ModelItem, bodies: &[Body], elements: &mut Vec<Element>) {
        let (Some(a), Some(b)) = (
            it.word("from").and_then(|n| self.index.get(n).copied()),
            it.word("to").and_then(|n| self.index.get(n).copied()),
        ) else {
            return;
        };
        let k = it.si("torsional_stiffness").unwrap_or(0.0);
        let mut c = it.si("torsional_damping").unwrap_or(0.0);
        if let Some(zeta) = it.si("damping_ratio") {
            // c = 2 zeta sqrt(k J_e), J_e = J1 J2 / (J1 + J2) from the bodies on each side's owner.
            let j = |n: usize| -> f64 {
                let owner = &self.nodes[n].owner;
                bodies
                    .iter()
                    .filter(|bd| &self.nodes[bd.node].owner == owner)
                    .map(|bd| bd.jp)
                    .sum()
            };
            let (j1, j2) = (j(a), j(b));
            if j1 > 0.0 && j2 > 0.0 {
                c = 2.0 * zeta * (k * j1 * j2 / (j1 + j2)).sqrt();
            } else {
                self.errors.push(
                    Diagnostic::error(
                        codes::ELEMENT,
                        format!(
                            "{} `{}` gives a damping ratio, but one side carries no inertia",
                            it.kind, it.name
                        ),
                    )
                    .primary(
                        it.get("damping_ratio")
                            .map(|c| c.span)
                            .unwrap_or(it.name_span),
                        "damping ratio",
                    )
                    .help("give `torsional_damping` directly"),
                );
            }
        }
        let tc = match TorsionalCoupling::new(k, c) {
            Ok(t) => t,
            Err(e) => return self.err_item(it, e),
        };
        let r = self.nodes[a].frame;
        let mut km = to_global12(&tc.stiffness(), &r);
        let kr = it.si("radial_stiffness").unwrap_or(0.0);
        if kr > 0.0 {
            if let Ok(rb) = Bearing::radial(kr, kr, 0.0, 0.0) {
                km += to_global12(&rb.stiffness_between(), &r);
            }
        }
        self.coupling_clearance(it, a, b);
        elements.push(Element {
            kind: ElementKind::Coupling,
            name: it.name.clone(),
            source: it.name.clone(),
            span: it.name_span,
            nodes: vec![a, b],
            m: None,
            k: Some(dm(&km)),
            c: (c > 0.0).then(|| dm(&to_global12(&tc.damping(), &r))),
            g: None,
        });
    }
}

fn section(c: &Checked) -> Option<ShaftSection> {
    match &c.value {
        Value::Call { name, args } if name == "solid" => {
            ShaftSection::solid(args.get("d")?.si()?).ok()
        }
        Value::Call { name, args } if name == "tube" => {
            ShaftSection::hollow(args.get("od")?.si()?, args.get("id")?.si()?).ok()
        }
        _ => None,
    }
}

#[cfg(test)]
pub(crate) mod tests;

/// The checked `reduction` value: `none` or a constructor call with its one whole-number
/// argument (the checker has checked the name, argument and range).
fn reduction_of(c: &crate::model::Checked) -> crate::reduction::Reduction {
    use crate::reduction::Reduction;
    let count = |args: &std::collections::BTreeMap<String, crate::model::Checked>, key: &str| {
        args.get(key).and_then(|a| match a.value {
            Value::Int(i) => usize::try_from(i).ok(),
            _ => a.si().map(|x| x as usize),
        })
    };
    match &c.value {
        Value::Call { name, args } if name == "craig_bampton" => count(args, "modes")
            .map(|modes| Reduction::CraigBampton { modes })
            .unwrap_or_default(),
        Value::Call { name, args } if name == "modal" => count(args, "count")
            .map(|count| Reduction::Modal { count })
            .unwrap_or_default(),
        _ => Reduction::None,
    }
}
