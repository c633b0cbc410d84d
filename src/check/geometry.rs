//! Gear pairing, mesh geometry and kinematics.
//!
//! The contact point of each mesh follows from the gear kinds and the placement of
//! both gears; the sign of each speed ratio follows from matching the pitch-point
//! velocities of the two bodies (`w_p a_p x (c - o_p) = w_g a_g x (c - o_g)`), which
//! holds for spur, internal, face and bevel gears alike. Lumped models without
//! positions use the kind's convention (external -1, internal +1).

use super::Checker;
use crate::diagnostics::{codes, Code, Diagnostic};
use crate::gear_kind::{AxisLayout, GearKind, PairKind};
use crate::model::{GearGeometry, MeshGeometry, ModelItem, Node, Value};
use crate::render::{number, quantity};
use crate::schema::defaults;
use crate::syntax::ast::Span;
use crate::units::Dim;
use std::collections::{BTreeMap, BTreeSet, VecDeque};

mod epicyclic;

pub type V3 = [f64; 3];

pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub fn unit(a: V3) -> Option<V3> {
    let n = norm(a);
    (n > 1e-12).then(|| scale(a, 1.0 / n))
}
/// Component of `v` perpendicular to the unit vector `a`.
pub fn perp(v: V3, a: V3) -> V3 {
    sub(v, scale(a, dot(v, a)))
}

/// A reference direction perpendicular to `axis` (global x unless nearly parallel, then y):
/// distribution angles are measured from it, counter-clockwise about the axis.
pub fn reference_direction(axis: V3) -> V3 {
    let x = [1.0, 0.0, 0.0];
    let base = if dot(x, axis).abs() < 0.9 {
        x
    } else {
        [0.0, 1.0, 0.0]
    };
    unit(perp(base, axis)).unwrap_or(x)
}

/// Angle of `v` about `axis`, in [0, 2 pi).
pub fn angle_about(v: V3, axis: V3) -> f64 {
    let e1 = reference_direction(axis);
    let e2 = cross(axis, e1);
    let a = dot(v, e2).atan2(dot(v, e1));
    if a < 0.0 {
        a + 2.0 * std::f64::consts::PI
    } else {
        a
    }
}

struct MeshIn {
    name: String,
    span: Span,
    pinion: String,
    gear: String,
    pinion_span: Span,
    gear_span: Span,
}

/// A mesh with a leading angle (helix or spiral) and how its gears' hands relate
/// (`+1` the same hand, `-1` opposite hands).
type LeadingPair<'a> = (&'a MeshIn, i8);

/// Hands known so far: `-1` left, `+1` right, with the span of the `hand` when given.
type Hands = BTreeMap<String, (i8, Option<Span>)>;

/// Edges between rotating groups through meshes: `(other group, speed ratio, mesh index)`.
type MeshEdges = BTreeMap<String, Vec<(String, f64, usize)>>;

/// The group each group's ratio was found from, and through which mesh.
type Parents = BTreeMap<String, (String, usize)>;

/// A mesh that closes a loop of meshes with a ratio that disagrees: the groups it joins
/// (`from` reached, `to` already had a ratio), its index, and the two ratios of `to`.
struct LoopClosure<'a> {
    from: &'a str,
    to: &'a str,
    closing: usize,
    have: f64,
    want: f64,
}

fn hand_word(h: i8) -> &'static str {
    if h < 0 {
        "left"
    } else {
        "right"
    }
}

/// The hand written on a gear (`-1` left, `+1` right) and where.
fn given_hand(it: &ModelItem) -> Option<(i8, Span)> {
    let c = it.get("hand").filter(|c| !c.defaulted)?;
    Some((if c.word() == Some("left") { -1 } else { 1 }, c.span))
}

/// The two gears of a mesh placed in space (at least one of them), as `placement` checks
/// them.
struct Placed<'a> {
    mesh: &'a ModelItem,
    p: &'a GearGeometry,
    g: &'a GearGeometry,
    pn: Node,
    gn: Node,
    /// Tolerance of the placement checks.
    tol: f64,
}

impl Placed<'_> {
    /// Positions and axes: pinion origin, pinion axis, gear origin, gear axis.
    fn frames(&self) -> (V3, V3, V3, V3) {
        (
            self.pn.position,
            self.pn.axis,
            self.gn.position,
            self.gn.axis,
        )
    }

    /// A placement error on the mesh, pointing at both gears' nodes.
    fn fail(&self, ck: &mut Checker, code: Code, msg: String, help: &str) {
        let (m, p, g, pn, gn) = (self.mesh, self.p, self.g, &self.pn, &self.gn);
        ck.push(
            Diagnostic::error(code, msg)
                .primary(m.name_span, "in this mesh")
                .secondary(pn.span, format!("`{}` at node `{}`", p.name, pn.name))
                .secondary(gn.span, format!("`{}` at node `{}`", g.name, gn.name))
                .help(help.to_string()),
        );
    }

    /// Whether the two gears' axes meet (face and bevel pairs); if not, the error: they
    /// are parallel (`parallel`, the pair's own words) or miss each other by an offset.
    fn axes_meet(&self, ck: &mut Checker, parallel: String, help: &str) -> bool {
        let (op, ap, og, ag) = self.frames();
        let n = cross(ap, ag);
        let msg = match unit(n).filter(|_| norm(n) >= 1e-9) {
            None => parallel,
            Some(n) => {
                let offset = dot(sub(op, og), n).abs();
                if offset <= self.tol {
                    return true;
                }
                format!(
                    "the axes of `{}` and `{}` miss each other by {}",
                    self.p.name,
                    self.g.name,
                    quantity(offset, Dim::LENGTH)
                )
            }
        };
        self.fail(ck, codes::AXES_DO_NOT_INTERSECT, msg, help);
        false
    }
}

impl Checker {
    pub(super) fn geometry(&mut self) {
        let gear_items: Vec<ModelItem> = self.model.items_of("gear").cloned().collect();
        for g in &gear_items {
            let (Some(node), Some(teeth), Some(module)) =
                (g.word("at"), g.get("teeth"), g.si("module"))
            else {
                continue;
            };
            let Value::Int(teeth) = teeth.value else {
                continue;
            };
            let pitch_radius = g.si("pitch_radius").unwrap_or(teeth as f64 * module / 2.0);
            let force_arm = g
                .get("force_arm")
                .filter(|c| !c.defaulted)
                .and_then(|c| c.si());
            self.model.gears.insert(
                g.name.clone(),
                GearGeometry {
                    name: g.name.clone(),
                    // A kind the schema refused reads as the default: the pairing rules
                    // still run on it, so the file's other errors are reported too.
                    kind: g.word("kind").and_then(GearKind::parse).unwrap_or_default(),
                    teeth,
                    module,
                    pitch_radius,
                    force_arm,
                    node: node.into(),
                },
            );
        }
        let meshes: Vec<ModelItem> = self.model.items_of("mesh").cloned().collect();
        let mut resolved = Vec::new();
        for m in &meshes {
            if let Some(r) = self.mesh_rules(m) {
                resolved.push(r);
            }
        }
        self.kinematics(&resolved);
        self.hands(&resolved);
    }

    /// Hands of helical, helical internal, helical face and spiral bevel pairs.
    ///
    /// External cylindrical pairs mesh with opposite hands and internal pairs with the same
    /// hand (the tooth lines of both members coincide at the pitch point; seen from the
    /// outside of each body, an external pair's lines are mirrored). A face gear with a
    /// helical pinion is the limit of a spiral bevel pair whose gear cone has opened to a
    /// plane: with the face gear's axis `z`, the pinion's axis `x` above it and a right-hand
    /// pinion, the pinion's tooth line at its lowest point runs along `(+x, +y)`, so viewed
    /// from the face the outer half of the face gear's tooth turns counterclockwise from the
    /// radius: left hand in the bevel convention. So a face pair, like a bevel pair, has
    /// opposite hands (`PairKind::hand_relation`). A missing hand follows from a mating
    /// gear's; one that nothing determines is an error only when the hand matters, i.e. the
    /// model keeps the axial translation or the tilts (the axial mesh force and its moments).
    fn hands(&mut self, meshes: &[MeshIn]) {
        let pairs = self.leading_pairs(meshes);
        let mut hands: Hands = BTreeMap::new();
        for (m, _) in &pairs {
            for g in [&m.pinion, &m.gear] {
                if let Some((h, span)) = self.model.items.get(g).and_then(given_hand) {
                    hands.insert(g.clone(), (h, Some(span)));
                }
            }
        }
        self.hand_mismatches(&pairs, &hands);
        self.derive_hands(&pairs, &mut hands);
        let hand_matters = self.model.dofs().iter().any(|d| (2..5).contains(d));
        if hand_matters {
            self.unknown_hands(&pairs, &hands);
        }
    }

    /// The meshes whose teeth lead at a positive helix or spiral angle.
    fn leading_pairs<'a>(&self, meshes: &'a [MeshIn]) -> Vec<LeadingPair<'a>> {
        let mut pairs = Vec::new();
        for m in meshes {
            let (Some(geom), Some(item)) = (
                self.model.meshes.get(&m.name),
                self.model.items.get(&m.name),
            ) else {
                continue;
            };
            let lead = geom.kind.lead_angle_property().and_then(|p| item.si(p));
            if lead.is_some_and(|b| b > 0.0) {
                pairs.push((m, geom.kind.hand_relation()));
            }
        }
        pairs
    }

    /// Given hands against each other.
    fn hand_mismatches(&mut self, pairs: &[LeadingPair<'_>], hands: &Hands) {
        for (m, rel) in pairs {
            if let (Some(&(hp, Some(sp))), Some(&(hg, Some(sg)))) =
                (hands.get(&m.pinion), hands.get(&m.gear))
            {
                if hp * rel != hg {
                    let (want, kind) = if *rel > 0 {
                        ("the same hand", "an internal")
                    } else {
                        ("opposite hands", "an external")
                    };
                    self.push(
                        Diagnostic::error(
                            codes::HAND_MISMATCH,
                            format!(
                                "`{}` is {}-handed and `{}` is {}-handed, but {kind} pair needs {want}",
                                m.pinion,
                                hand_word(hp),
                                m.gear,
                                hand_word(hg)
                            ),
                        )
                        .primary(sg, format!("hand of `{}`", m.gear))
                        .secondary(sp, format!("hand of `{}`", m.pinion))
                        .secondary(m.span, "in this mesh")
                        .help(format!("make `{}` `hand = {}`, or omit it to take it from `{}`", m.gear, hand_word(hp * rel), m.pinion)),
                    );
                }
            }
        }
    }

    /// Missing hands from the mating gears, through the chain of helical meshes: each is
    /// written on its gear (as a default) and recorded as a derivation.
    fn derive_hands(&mut self, pairs: &[LeadingPair<'_>], hands: &mut Hands) {
        let mut queue: VecDeque<String> = hands.keys().cloned().collect();
        while let Some(g) = queue.pop_front() {
            let Some(&(h, _)) = hands.get(&g) else {
                continue;
            };
            for (m, rel) in pairs {
                let other = if m.pinion == g {
                    &m.gear
                } else if m.gear == g {
                    &m.pinion
                } else {
                    continue;
                };
                if hands.contains_key(other) {
                    continue;
                }
                let oh = h * rel;
                hands.insert(other.clone(), (oh, None));
                queue.push_back(other.clone());
                let how = format!(
                    "{} the hand of `{g}` in {} mesh `{}`",
                    if *rel > 0 {
                        "the same as"
                    } else {
                        "opposite to"
                    },
                    if *rel > 0 {
                        PairKind::Internal.as_str()
                    } else {
                        "the"
                    },
                    m.name
                );
                if let Some(it) = self.model.items.get_mut(other) {
                    let span = it.name_span;
                    it.props.insert(
                        "hand".into(),
                        crate::model::Checked {
                            value: Value::Word(hand_word(oh).into()),
                            span,
                            defaulted: true,
                        },
                    );
                }
                self.model.derivations.push(crate::model::Derivation {
                    item: other.clone(),
                    quantity: "hand".into(),
                    value: hand_word(oh).into(),
                    how,
                });
            }
        }
    }

    /// Gears of leading pairs whose hand nothing determines.
    fn unknown_hands(&mut self, pairs: &[LeadingPair<'_>], hands: &Hands) {
        let mut reported = BTreeSet::new();
        for (m, _) in pairs {
            for g in [&m.pinion, &m.gear] {
                if hands.contains_key(g) || !reported.insert(g.clone()) {
                    continue;
                }
                let Some(span) = self.model.items.get(g).map(|i| i.name_span) else {
                    continue;
                };
                self.push(
                    Diagnostic::error(
                        codes::HAND_UNKNOWN,
                        format!("gear `{g}` has no `hand`, and no gear it meshes with gives one"),
                    )
                    .primary(span, "no hand")
                    .secondary(m.span, "helical or spiral mesh")
                    .help("add `hand = left` or `hand = right` to one gear of the pair: the hand sets the direction of the axial mesh force, which this model's axial or tilt DOFs feel"),
                );
            }
        }
    }

    /// Span of a property of an item, if both exist.
    fn prop_span(&self, item: &str, prop: &str) -> Option<Span> {
        self.model
            .items
            .get(item)
            .and_then(|i| i.get(prop))
            .map(|c| c.span)
    }

    /// The rules of one mesh: its gears pair, their modules agree, its angles and
    /// backlash fit its kind; then its geometry (ratio, contact point) is recorded.
    fn mesh_rules(&mut self, m: &ModelItem) -> Option<MeshIn> {
        let (pc, gc) = (m.get("pinion")?, m.get("gear")?);
        let (pn, gn) = (pc.word()?.to_string(), gc.word()?.to_string());
        if pn == gn {
            self.push(
                Diagnostic::error(
                    codes::SELF_MESH,
                    format!("mesh `{}` meshes gear `{pn}` with itself", m.name),
                )
                .primary(gc.span, "same gear as the pinion")
                .secondary(pc.span, "pinion")
                .help("name two different gears"),
            );
            return None;
        }
        let p = self.model.gears.get(&pn)?.clone();
        let g = self.model.gears.get(&gn)?.clone();
        let decl = |ck: &Checker, gear: &str| {
            ck.model
                .items
                .get(gear)
                .map(|i| i.name_span)
                .unwrap_or_default()
        };
        let (pdecl, gdecl) = (decl(self, &pn), decl(self, &gn));
        let kind = match PairKind::of(p.kind, g.kind) {
            Ok(k) => k,
            Err(why) => {
                self.push(
                    Diagnostic::error(
                        codes::INCOMPATIBLE_GEARS,
                        format!(
                            "`{pn}` ({}) and `{gn}` ({}) cannot mesh: {why}",
                            p.kind, g.kind
                        ),
                    )
                    .primary(m.name_span, "in this mesh")
                    .secondary(pdecl, format!("{} gear", p.kind))
                    .secondary(gdecl, format!("{} gear", g.kind))
                    .help(PairKind::pairing_help(p.kind, g.kind)),
                );
                return None;
            }
        };
        let module_mismatch = self.module_rule(m, &p, &g, [pdecl, gdecl]);
        self.kind_angle_rules(m, &p, &g, kind, pdecl);
        self.backlash_rule(m);
        let mesh_in = MeshIn {
            name: m.name.clone(),
            span: m.name_span,
            pinion: pn.clone(),
            gear: gn.clone(),
            pinion_span: pc.span,
            gear_span: gc.span,
        };
        let ratio_mag = p.teeth as f64 / g.teeth as f64;
        self.force_arm_rule(m, &p, kind);
        self.force_arm_rule(m, &g, kind);
        // With different modules the radii cannot match the tooth counts: the placement
        // errors that would follow are the module mismatch again.
        let placed = if module_mismatch {
            None
        } else {
            self.placement(m, &p, &g, kind, ratio_mag)
        };
        let lower_side = m.word("side") == Some("lower");
        let (sign, contact) = placed.unwrap_or((kind.unplaced_ratio_sign(lower_side), None));
        self.model.meshes.insert(
            m.name.clone(),
            MeshGeometry {
                name: m.name.clone(),
                pinion: pn,
                gear: gn,
                kind,
                ratio: sign * ratio_mag,
                contact_point: contact,
            },
        );
        Some(mesh_in)
    }

    /// Meshing gears have the same (normal) module; whether they differ. `decls`: the
    /// spans of both gears' declarations.
    fn module_rule(
        &mut self,
        m: &ModelItem,
        p: &GearGeometry,
        g: &GearGeometry,
        decls: [Span; 2],
    ) -> bool {
        let [pdecl, gdecl] = decls;
        let mismatch = (p.module - g.module).abs() > 1e-9 * p.module.max(g.module);
        if mismatch {
            let ps = self.prop_span(&p.name, "module").unwrap_or(pdecl);
            let gs = self.prop_span(&g.name, "module").unwrap_or(gdecl);
            self.push(
                Diagnostic::error(
                    codes::MODULE_MISMATCH,
                    format!(
                        "gears of mesh `{}` have different modules: {} and {}",
                        m.name,
                        quantity(p.module, Dim::LENGTH),
                        quantity(g.module, Dim::LENGTH)
                    ),
                )
                .primary(m.name_span, "in this mesh")
                .secondary(ps, format!("module of `{}`", p.name))
                .secondary(gs, format!("module of `{}`", g.name))
                .help("meshing gears need the same (normal) module"),
            );
        }
        mismatch
    }

    /// Angles and properties that belong to one kind of mesh: the helix angle of helical
    /// pairs, the side and distribution angle of face pairs, the spiral angle of spiral
    /// bevel pairs.
    fn kind_angle_rules(
        &mut self,
        m: &ModelItem,
        p: &GearGeometry,
        g: &GearGeometry,
        kind: PairKind,
        pdecl: Span,
    ) {
        let helix = m.si("helix_angle").unwrap_or(0.0);
        let helix_span = m.get("helix_angle").map(|c| c.span).unwrap_or(m.name_span);
        let helical_pair = p.kind == GearKind::Helical || g.kind == GearKind::Helical;
        if helical_pair && helix <= 0.0 && !self.failed(&m.name, "helix_angle") {
            self.push(
                Diagnostic::error(
                    codes::MISSING_PROPERTY,
                    format!("helical mesh `{}` needs a `helix_angle`", m.name),
                )
                .primary(m.name_span, "no helix angle")
                .help("add `helix_angle = 15 deg` (or make the gears `spur`)"),
            );
        } else if !helical_pair && helix > 0.0 && kind != PairKind::Face {
            self.push(
                Diagnostic::error(
                    codes::CONFLICTING_PROPERTIES,
                    format!(
                        "mesh `{}` has a helix angle but its gears are not helical",
                        m.name
                    ),
                )
                .primary(helix_span, "helix angle here")
                .secondary(pdecl, format!("{} gear", p.kind))
                .help("make the gears `kind = helical`, or remove `helix_angle`"),
            );
        }
        if kind == PairKind::Face {
            for key in ["side", "angle"] {
                if m.get(key).is_none() && !self.failed(&m.name, key) {
                    self.push(
                        Diagnostic::error(codes::MISSING_PROPERTY, format!("face-gear mesh `{}` needs `{key}`", m.name))
                            .primary(m.name_span, format!("`{key}` missing"))
                            .help(if key == "side" {
                                "add `side = upper` or `side = lower` (which face gear of the coaxial pair)".to_string()
                            } else {
                                "add `angle = ...`, the pinion's distribution angle around the face gear axis".to_string()
                            }),
                    );
                }
            }
        } else if let Some(s) = m.get("side") {
            self.push(
                Diagnostic::error(
                    codes::CONFLICTING_PROPERTIES,
                    format!(
                        "`side` applies to face-gear meshes; `{}` is a {kind} mesh",
                        m.name
                    ),
                )
                .primary(s.span, "not a face-gear mesh")
                .help("remove `side`"),
            );
        }
        if kind != PairKind::SpiralBevel {
            if let Some(s) = m
                .get("spiral_angle")
                .filter(|c| !c.defaulted && c.si().unwrap_or(0.0) > 0.0)
            {
                self.push(
                    Diagnostic::error(
                        codes::CONFLICTING_PROPERTIES,
                        format!(
                            "`spiral_angle` applies to spiral bevel gears; `{}` is a {kind} mesh",
                            m.name
                        ),
                    )
                    .primary(s.span, "spiral angle here")
                    .help("make the gears `kind = spiral_bevel`, or remove `spiral_angle`"),
                );
            }
        }
    }

    /// A backlash call gives exactly one of `total` and `half`.
    fn backlash_rule(&mut self, m: &ModelItem) {
        if let Some(Value::Call { name, args }) = m.get("backlash").map(|c| &c.value) {
            let span = m.get("backlash").map(|c| c.span).unwrap_or(m.name_span);
            match (args.get("total"), args.get("half")) {
                (None, None) => self.push(
                    Diagnostic::error(
                        codes::UNKNOWN_ARGUMENT,
                        format!("`{name}` needs `total` or `half`"),
                    )
                    .primary(span, "no backlash size")
                    .help("write `backlash(total = 0.06 mm)` or `backlash(half = 0.03 mm)`"),
                ),
                (Some(t), Some(_)) => self.push(
                    Diagnostic::error(
                        codes::CONFLICTING_PROPERTIES,
                        "backlash gives both `total` and `half`",
                    )
                    .primary(t.span, "`total` here")
                    .help("give one of them: the half backlash is half the total"),
                ),
                _ => {}
            }
        }
    }

    /// Check placement and derive the ratio sign and contact point, if either gear is placed.
    fn placement(
        &mut self,
        m: &ModelItem,
        p: &GearGeometry,
        g: &GearGeometry,
        kind: PairKind,
        ratio_mag: f64,
    ) -> Option<(f64, Option<[f64; 3]>)> {
        let pn = self.model.nodes.get(&p.node)?.clone();
        let gn = self.model.nodes.get(&g.node)?.clone();
        // A pair with neither node placed is lumped (the kind's sign convention). With one
        // placed, the other stands at its default position, the origin, exactly as if that
        // were written: omitting `position` must not make the mesh torsion-only.
        if !pn.placed && !gn.placed {
            return None;
        }
        let (rp, rg) = (p.pitch_radius, g.pitch_radius);
        let tol = 1e-3 * rp.max(rg) + 1e-6;
        let pl = Placed {
            mesh: m,
            p,
            g,
            pn,
            gn,
            tol,
        };
        let contact = match kind.axis_layout() {
            AxisLayout::Parallel => self.parallel_contact(&pl, kind)?,
            AxisLayout::FaceGear => self.face_contact(&pl)?,
            AxisLayout::Intersecting => self.bevel_contact(&pl)?,
        };
        self.ratio_sign(&pl, kind, contact, ratio_mag)
    }

    /// Spur, helical and internal pairs: parallel axes at the pitch-radius center distance
    /// (and the stated one), along the stated distribution angle.
    fn parallel_contact(&mut self, pl: &Placed<'_>, kind: PairKind) -> Option<V3> {
        let (m, p, g, pn, gn) = (pl.mesh, pl.p, pl.g, &pl.pn, &pl.gn);
        let (op, ap, og, ag) = pl.frames();
        let (rp, rg) = (p.pitch_radius, g.pitch_radius);
        if norm(cross(ap, ag)) > 1e-6 {
            pl.fail(
                self,
                codes::MESH_GEOMETRY,
                format!(
                    "the axes of `{}` and `{}` are not parallel, as a {kind} mesh needs",
                    p.name, g.name
                ),
                "give both shafts the same axis direction",
            );
            return None;
        }
        let d = perp(sub(og, op), ap);
        self.center_distance_rules(pl, norm(d))?;
        let internal_gear = g.kind.is_internal();
        let internal_pinion = p.kind.is_internal();
        let dhat = unit(d)?;
        // A distribution angle on a parallel-axis mesh is the direction of the
        // line of centres about the gear's axis (either way along it: a star
        // gear's angle is the same whether it is the pinion or the gear).
        if let Some(a) = m.si("angle") {
            let measured = angle_about(d, ag);
            let diff = (measured - a).rem_euclid(std::f64::consts::PI);
            let diff = diff.min(std::f64::consts::PI - diff);
            if diff > 0.5_f64.to_radians() {
                let span = m.get("angle").map(|c| c.span).unwrap_or(m.name_span);
                self.push(
                    Diagnostic::error(codes::DISTRIBUTION_ANGLE, format!("distribution angle of `{}` is {}, but its line of centres lies at {} (or {})", m.name, quantity(a, Dim::ANGLE), quantity(measured, Dim::ANGLE), quantity((measured + std::f64::consts::PI) % (2.0 * std::f64::consts::PI), Dim::ANGLE)))
                        .primary(span, "stated distribution angle")
                        .secondary(pn.span, format!("`{}` placed here", p.name))
                        .secondary(gn.span, format!("`{}` placed here", g.name))
                        .help("make `angle` agree with the gear positions (measured counter-clockwise from x about the gear axis), or remove it"),
                );
                return None;
            }
        }
        // External: c on the pinion toward the gear; internal: away from the ring center.
        Some(if internal_gear {
            add(op, scale(dhat, -rp))
        } else if internal_pinion {
            add(og, scale(dhat, rg))
        } else {
            add(op, scale(dhat, rp))
        })
    }

    /// Parallel axes `dist` apart: the stated center distance, and the sum (external) or
    /// difference (internal) of the pitch radii, within a tolerance that profile shifts
    /// widen.
    fn center_distance_rules(&mut self, pl: &Placed<'_>, dist: f64) -> Option<()> {
        let (m, p, g, pn, gn, tol) = (pl.mesh, pl.p, pl.g, &pl.pn, &pl.gn, pl.tol);
        let (rp, rg) = (p.pitch_radius, g.pitch_radius);
        let internal_gear = g.kind.is_internal();
        let internal_pinion = p.kind.is_internal();
        let expected = if internal_gear {
            rg - rp
        } else if internal_pinion {
            rp - rg
        } else {
            rp + rg
        };
        if let Some(cd) = m
            .get("center_distance")
            .filter(|c| !c.defaulted)
            .and_then(|c| c.si())
        {
            if (cd - dist).abs() > tol {
                let span = m
                    .get("center_distance")
                    .map(|c| c.span)
                    .unwrap_or(m.name_span);
                self.push(
                    Diagnostic::error(
                        codes::CENTER_DISTANCE,
                        format!(
                            "`center_distance` of `{}` is {}, but the gears are placed {} apart",
                            m.name,
                            quantity(cd, Dim::LENGTH),
                            quantity(dist, Dim::LENGTH)
                        ),
                    )
                    .primary(span, "stated center distance")
                    .secondary(pn.span, "pinion placed here")
                    .secondary(gn.span, "gear placed here")
                    .help("move a gear or correct `center_distance`"),
                );
                return None;
            }
        }
        let shifted = self.profile_shifted(&p.name) || self.profile_shifted(&g.name);
        let allowed = if shifted {
            0.05 * expected.abs() + tol
        } else {
            tol
        };
        if (dist - expected).abs() > allowed {
            let how = if internal_gear || internal_pinion {
                "difference"
            } else {
                "sum"
            };
            pl.fail(
                self,
                codes::CENTER_DISTANCE,
                format!(
                    "`{}` and `{}` are placed {} apart, but the {how} of their pitch radii is {} ({} and {})",
                    p.name, g.name, quantity(dist, Dim::LENGTH), quantity(expected, Dim::LENGTH), quantity(rp, Dim::LENGTH), quantity(rg, Dim::LENGTH)
                ),
                "place the gears at the pitch-radius center distance, or give `pitch_radius` values that match",
            );
            return None;
        }
        Some(())
    }

    /// Face pairs: the pinion's axis meets the face gear's axis, at the face gear's pitch
    /// radius, on the stated side and at the stated distribution angle.
    fn face_contact(&mut self, pl: &Placed<'_>) -> Option<V3> {
        let (m, p, g, pn, gn, tol) = (pl.mesh, pl.p, pl.g, &pl.pn, &pl.gn, pl.tol);
        let (op, _, og, ag) = pl.frames();
        let (rp, rg) = (p.pitch_radius, g.pitch_radius);
        // The pinion axis must meet the face gear axis.
        let parallel = format!(
            "the pinion axis of `{}` is parallel to the face gear axis",
            m.name
        );
        if !pl.axes_meet(self, parallel, "a face-gear pinion's axis must pass through the face gear's axis: point the pinion shaft radially") {
            return None;
        }
        let radial = perp(sub(op, og), ag);
        let radius = norm(radial);
        let measured = angle_about(radial, ag);
        if let Some(a) = m.si("angle") {
            let diff = (measured - a).rem_euclid(2.0 * std::f64::consts::PI);
            let diff = diff.min(2.0 * std::f64::consts::PI - diff);
            if radius > tol && diff > 0.5_f64.to_radians() {
                let span = m.get("angle").map(|c| c.span).unwrap_or(m.name_span);
                self.push(
                    Diagnostic::error(codes::DISTRIBUTION_ANGLE, format!("distribution angle of `{}` is {}, but pinion `{}` is placed at {}", m.name, quantity(a, Dim::ANGLE), p.name, quantity(measured, Dim::ANGLE)))
                        .primary(span, "stated distribution angle")
                        .secondary(pn.span, format!("pinion node placed at {} about the face gear axis", quantity(measured, Dim::ANGLE)))
                        .help("make `angle` agree with the pinion shaft's position (measured from x, counter-clockwise about the face gear axis)"),
                );
                return None;
            }
        }
        let toward = dot(sub(og, op), ag);
        if let Some(side) = m.word("side") {
            let above = toward > 0.0;
            if (side == "upper") != above {
                let span = m.get("side").map(|c| c.span).unwrap_or(m.name_span);
                self.push(
                    Diagnostic::error(
                        codes::MESH_GEOMETRY,
                        format!(
                            "`side = {side}` but face gear `{}` lies {} pinion `{}` along its axis",
                            g.name,
                            if above { "above" } else { "below" },
                            p.name
                        ),
                    )
                    .primary(span, "stated side")
                    .secondary(gn.span, "face gear placed here")
                    .help(format!(
                        "write `side = {}`",
                        if above { "upper" } else { "lower" }
                    )),
                );
                return None;
            }
        }
        let rel = (radius - rg).abs() / rg;
        if rel > 0.02 {
            pl.fail(
                self,
                codes::MESH_GEOMETRY,
                format!("pinion `{}` sits {} from the face gear axis, but the face gear's pitch radius is {}", p.name, quantity(radius, Dim::LENGTH), quantity(rg, Dim::LENGTH)),
                "place the pinion at the face gear's pitch radius (m z / 2, or `pitch_radius`)",
            );
            return None;
        }
        Some(add(op, scale(ag, rp * toward.signum())))
    }

    /// Bevel and spiral bevel pairs: the axes meet at the cone apex, at the stated shaft
    /// angle.
    fn bevel_contact(&mut self, pl: &Placed<'_>) -> Option<V3> {
        let (m, p, g) = (pl.mesh, pl.p, pl.g);
        let (op, ap, og, ag) = pl.frames();
        let rp = p.pitch_radius;
        let parallel = format!(
            "the axes of bevel gears `{}` and `{}` are parallel",
            p.name, g.name
        );
        if !pl.axes_meet(
            self,
            parallel,
            "bevel gear axes must intersect at the cone apex (hypoid offsets are not supported)",
        ) {
            return None;
        }
        let shaft_angle = dot(ap, ag).clamp(-1.0, 1.0).acos();
        if let Some(sa) = m.si("shaft_angle") {
            if (shaft_angle - sa).abs() > 0.5_f64.to_radians()
                && (std::f64::consts::PI - shaft_angle - sa).abs() > 0.5_f64.to_radians()
            {
                pl.fail(
                    self,
                    codes::MESH_GEOMETRY,
                    format!(
                        "the axes of `{}` and `{}` meet at {}, but `shaft_angle` is {}",
                        p.name,
                        g.name,
                        quantity(shaft_angle, Dim::ANGLE),
                        quantity(sa, Dim::ANGLE)
                    ),
                    "make the shaft axes agree with `shaft_angle`",
                );
                return None;
            }
        }
        let toward = unit(perp(sub(og, op), ap))?;
        Some(add(op, scale(toward, rp)))
    }

    /// Speed ratio sign from matching pitch-point velocities at `contact`; the geometry
    /// must agree with the tooth counts.
    fn ratio_sign(
        &mut self,
        pl: &Placed<'_>,
        kind: PairKind,
        contact: V3,
        ratio_mag: f64,
    ) -> Option<(f64, Option<[f64; 3]>)> {
        let (m, p, g) = (pl.mesh, pl.p, pl.g);
        let (op, ap, og, ag) = pl.frames();
        let vp = cross(ap, sub(contact, op));
        let vg = cross(ag, sub(contact, og));
        let t = unit(vg)?;
        let denom = dot(vg, t);
        let r_eff = norm(perp(sub(contact, og), ag));
        if denom.abs() < 1e-12 || r_eff < 1e-12 {
            return None;
        }
        let sign = (dot(vp, t) / denom).signum();
        // Geometry must agree with the tooth counts.
        let geometric = norm(vp) / r_eff;
        if kind != PairKind::Face && (geometric - ratio_mag).abs() > 0.02 * ratio_mag {
            pl.fail(
                self,
                codes::MESH_GEOMETRY,
                format!(
                    "placement gives `{}` a speed ratio of {}, but the tooth counts {}/{} give {}",
                    m.name,
                    number(geometric),
                    p.teeth,
                    g.teeth,
                    number(ratio_mag)
                ),
                "check the radii (`pitch_radius`) and positions of both gears",
            );
            return None;
        }
        Some((sign, Some(contact)))
    }

    /// A force arm given in the file should be the base radius: pitch radius times the
    /// cosine of the transverse pressure angle. A disagreement is usually a pitch radius
    /// written where the lever arm belongs (or the reverse), so it is a warning.
    fn force_arm_rule(&mut self, m: &ModelItem, g: &GearGeometry, kind: PairKind) {
        let Some(fa) = g.force_arm else { return };
        // Bevel force arms are taken at the mean cone distance, not the pitch radius.
        if kind.is_bevel() {
            return;
        }
        let alpha = m
            .si("pressure_angle")
            .unwrap_or(defaults::PRESSURE_ANGLE_DEG.to_radians());
        let beta = if kind.has_transverse_helix() {
            m.si("helix_angle").unwrap_or(0.0)
        } else {
            0.0
        };
        let alpha_t = (alpha.tan() / beta.cos()).atan();
        let expected = g.pitch_radius * alpha_t.cos();
        if (fa - expected).abs() > 0.01 * expected {
            let span = self
                .model
                .items
                .get(&g.name)
                .and_then(|i| i.get("force_arm"))
                .map(|c| c.span)
                .unwrap_or(m.name_span);
            self.push(
                Diagnostic::warning(codes::FORCE_ARM, format!("force arm of `{}` is {}, but its pitch radius {} x cos {} gives {} in mesh `{}`", g.name, quantity(fa, Dim::LENGTH), quantity(g.pitch_radius, Dim::LENGTH), quantity(alpha_t, Dim::ANGLE), quantity(expected, Dim::LENGTH), m.name))
                    .primary(span, "stated force arm")
                    .secondary(m.name_span, "in this mesh")
                    .help("`force_arm` is the base radius (lever arm of the normal force); the placement uses `pitch_radius`. Omit `force_arm` to derive it"),
            );
        }
    }

    fn profile_shifted(&self, gear: &str) -> bool {
        self.model
            .items
            .get(gear)
            .and_then(|g| g.si("profile_shift"))
            .is_some_and(|x| x != 0.0)
    }

    /// Speed ratios of every rotating group through the mesh graph, checked around every
    /// closed loop, and the node speeds from the reference speed.
    fn kinematics(&mut self, meshes: &[MeshIn]) {
        let nodes: Vec<String> = self.model.nodes.keys().cloned().collect();
        let mut uf = self.rotating_groups(&nodes);
        let adj = self.mesh_edges(meshes, &mut uf);
        if self.declares_carrier() {
            self.epicyclic_kinematics(meshes, &mut uf, &nodes);
            return;
        }
        // Reference group and speed.
        let reference = self.model.model_item().and_then(|mi| {
            let body = mi.word("reference")?.to_string();
            let node = self.model.items.get(&body)?.word("at")?.to_string();
            Some((uf.find(&node), mi.si("speed")))
        });
        let Some((ratio, parent)) =
            self.group_ratios(meshes, &adj, reference.as_ref().map(|(g, _)| g), &uf)
        else {
            return;
        };
        // Node ratios and speeds relative to the reference (or to each component's root).
        let speed = reference
            .as_ref()
            .and_then(|(g, s)| s.map(|s| (g.clone(), s)));
        for n in &nodes {
            let g = uf.find(n);
            let r = ratio.get(&g).copied().unwrap_or(1.0);
            self.model.node_ratios.insert(n.clone(), r);
            if let Some((rg, s)) = &speed {
                if self.connected(&parent, &g, rg) {
                    self.model.node_speeds.insert(n.clone(), r * s);
                }
            }
        }
        if speed.is_some() {
            self.underived_speeds();
        }
    }

    /// Whether `model.carrier` names the rotating carrier of a planetary; `model.fixed`
    /// without it is an error (fixed members only enter epicyclic kinematics).
    fn declares_carrier(&mut self) -> bool {
        let Some(mi) = self.model.model_item() else {
            return false;
        };
        let (carrier, fixed) = (mi.get("carrier").is_some(), mi.get("fixed").cloned());
        if let (false, Some(f)) = (carrier, fixed) {
            self.push(
                Diagnostic::error(codes::CARRIER_RULE, "`fixed` members need a rotating carrier (`carrier` in `model`)")
                    .primary(f.span, "fixed members")
                    .help("name the planetary's carrier with `carrier = BODY`, or ground the member with a `bearing` and leave out `fixed`"),
            );
        }
        carrier
    }

    /// Rotating groups: nodes of one shaft turn together, and so do nodes joined by a
    /// coupling or spline.
    fn rotating_groups(&self, nodes: &[String]) -> UnionFind {
        let mut uf = UnionFind::new(nodes);
        let shafts: Vec<Vec<String>> = self
            .model
            .items_of("shaft")
            .map(|s| match s.get("stations").map(|c| &c.value) {
                Some(Value::Named(v)) => v.iter().map(|(n, _)| n.clone()).collect(),
                _ => Vec::new(),
            })
            .collect();
        for s in shafts {
            for w in s.windows(2) {
                uf.union(&w[0], &w[1]);
            }
        }
        let couplings: Vec<(String, String)> = self
            .model
            .items
            .values()
            .filter(|i| i.kind == "coupling" || i.kind == "spline")
            .filter_map(|i| Some((i.word("from")?.to_string(), i.word("to")?.to_string())))
            .collect();
        for (a, b) in couplings {
            uf.union(&a, &b);
        }
        uf
    }

    /// Edges between groups through meshes: speed(gear) = ratio * speed(pinion). A mesh
    /// within one group is an error.
    fn mesh_edges(&mut self, meshes: &[MeshIn], uf: &mut UnionFind) -> MeshEdges {
        let mut adj: MeshEdges = BTreeMap::new();
        for (i, m) in meshes.iter().enumerate() {
            let Some((ratio, a, b)) = self.mesh_groups(m, uf) else {
                continue;
            };
            if a == b {
                self.push(
                    Diagnostic::error(
                        codes::RATIO_LOOP,
                        format!("both gears of mesh `{}` turn with the same shaft", m.name),
                    )
                    .primary(m.span, "meshes a shaft with itself")
                    .secondary(m.pinion_span, "pinion")
                    .secondary(m.gear_span, "gear")
                    .help("a mesh joins gears on different shafts"),
                );
                continue;
            }
            adj.entry(a.clone())
                .or_default()
                .push((b.clone(), ratio, i));
            adj.entry(b).or_default().push((a, 1.0 / ratio, i));
        }
        adj
    }

    /// A mesh's ratio and the speed groups of its pinion and gear; `None` when the checker
    /// has no geometry for the mesh or one of its gears (already reported).
    fn mesh_groups(&self, m: &MeshIn, uf: &mut UnionFind) -> Option<(f64, String, String)> {
        let geom = self.model.meshes.get(&m.name)?;
        let pinion = self.model.gears.get(&m.pinion)?;
        let gear = self.model.gears.get(&m.gear)?;
        Some((geom.ratio, uf.find(&pinion.node), uf.find(&gear.node)))
    }

    /// The ratio of every group to the root of its component (the reference group first),
    /// breadth first; `None` after reporting a loop whose ratios disagree.
    fn group_ratios(
        &mut self,
        meshes: &[MeshIn],
        adj: &MeshEdges,
        reference: Option<&String>,
        uf: &UnionFind,
    ) -> Option<(BTreeMap<String, f64>, Parents)> {
        let mut ratio: BTreeMap<String, f64> = BTreeMap::new();
        let mut parent: Parents = BTreeMap::new();
        let mut roots: Vec<String> = Vec::new();
        if let Some(g) = reference {
            roots.push(g.clone());
        }
        roots.extend(adj.keys().cloned());
        for root in roots {
            if ratio.contains_key(&root) {
                continue;
            }
            ratio.insert(root.clone(), 1.0);
            let mut queue = VecDeque::from([root.clone()]);
            while let Some(g) = queue.pop_front() {
                let rg = ratio[&g];
                for (h, r, mi) in adj.get(&g).cloned().unwrap_or_default() {
                    let want = rg * r;
                    match ratio.get(&h) {
                        None => {
                            ratio.insert(h.clone(), want);
                            parent.insert(h.clone(), (g.clone(), mi));
                            queue.push_back(h);
                        }
                        Some(&have) => {
                            if (have - want).abs() > 1e-9 * have.abs().max(want.abs())
                                && parent.get(&h).map(|p| p.1) != Some(mi)
                            {
                                let closure = LoopClosure {
                                    from: &g,
                                    to: &h,
                                    closing: mi,
                                    have,
                                    want,
                                };
                                self.loop_error(meshes, &parent, uf, closure);
                                return None;
                            }
                        }
                    }
                }
            }
        }
        Some((ratio, parent))
    }

    /// Bodies that no shaft, coupling or mesh joins to the reference body.
    fn underived_speeds(&mut self) {
        // A rejected connection would leave bodies apparently loose: its error says enough.
        let refs = ["at", "from", "to", "pinion", "gear"];
        let incomplete = self.model.items.values().any(|i| {
            refs.iter().any(|r| self.failed(&i.name, r))
                || (i.kind == "mesh" && !self.model.meshes.contains_key(&i.name))
        });
        let Some(mi) = self.model.model_item() else {
            return;
        };
        let Some(reference) = mi.get("reference").cloned() else {
            return;
        };
        if incomplete {
            return;
        }
        let rname = reference.word().unwrap_or("").to_string();
        let loose: Vec<(String, Span)> = self
            .model
            .items
            .values()
            .filter(|i| i.kind == "gear" || i.kind == "disk")
            .filter(|i| {
                i.word("at")
                    .is_some_and(|n| !self.model.node_speeds.contains_key(n))
            })
            .map(|i| (i.name.clone(), i.name_span))
            .collect();
        for (name, span) in loose {
            self.push(
                Diagnostic::warning(
                    codes::NO_SPEED,
                    format!("the speed of `{name}` cannot be derived from the reference `{rname}`"),
                )
                .primary(
                    span,
                    format!("not joined to `{rname}` by a shaft, coupling or mesh"),
                )
                .secondary(reference.span, "reference body")
                .help(format!(
                    "connect `{name}` to the drivetrain with a `mesh` or `coupling`, or remove it"
                )),
            );
        }
    }

    /// A rotating group named for messages: the shaft its node belongs to, or the node.
    fn group_label(&self, node: &str) -> String {
        match self.model.nodes.get(node) {
            Some(n) if n.owner != n.name => format!("shaft `{}`", n.owner),
            _ => format!("node `{node}`"),
        }
    }

    fn connected(&self, parent: &BTreeMap<String, (String, usize)>, a: &str, root: &str) -> bool {
        let mut cur = a.to_string();
        for _ in 0..=parent.len() {
            if cur == root {
                return true;
            }
            match parent.get(&cur) {
                Some((p, _)) => cur = p.clone(),
                None => return false,
            }
        }
        false
    }

    fn loop_error(
        &mut self,
        meshes: &[MeshIn],
        parent: &Parents,
        uf: &UnionFind,
        closure: LoopClosure<'_>,
    ) {
        let LoopClosure {
            from,
            to,
            closing,
            have,
            want,
        } = closure;
        let path = |mut g: String| {
            let mut v = Vec::new();
            while let Some((p, mi)) = parent.get(&g) {
                v.push(*mi);
                g = p.clone();
            }
            v
        };
        let a = path(from.to_string());
        let b = path(to.to_string());
        // Drop the common tail (the path from the meeting group to the root).
        let common = a
            .iter()
            .rev()
            .zip(b.iter().rev())
            .take_while(|(x, y)| x == y)
            .count();
        let mut loop_meshes: Vec<usize> = a[..a.len() - common].to_vec();
        loop_meshes.push(closing);
        loop_meshes.extend(b[..b.len() - common].iter().rev());
        let names: Vec<String> = loop_meshes
            .iter()
            .map(|i| format!("`{}`", meshes[*i].name))
            .collect();
        // Ratios are relative to the group the traversal started from.
        let mut root = to.to_string();
        while let Some((p, _)) = parent.get(&root) {
            root = p.clone();
        }
        let (shaft, base) = (self.group_label(&uf.label(to)), self.group_label(&root));
        let m = &meshes[closing];
        let mut d = Diagnostic::error(
            codes::RATIO_LOOP,
            format!("speed ratios disagree around the loop {}: {shaft} turns at {} times the speed of {base} one way round and {} times the other way", names.join(" -> "), number(have), number(want)),
        )
        .primary(m.span, "this mesh closes the loop");
        for i in &loop_meshes {
            if *i != closing {
                d = d.secondary(meshes[*i].span, "in the loop");
            }
        }
        d = d.help("around a closed loop of meshes the product of the ratios must be 1: check the tooth counts, the sides and the placements");
        self.push(d);
    }
}

struct UnionFind {
    parent: BTreeMap<String, String>,
}

impl UnionFind {
    fn new(names: &[String]) -> Self {
        UnionFind {
            parent: names.iter().map(|n| (n.clone(), n.clone())).collect(),
        }
    }
    fn find(&mut self, n: &str) -> String {
        let mut cur = n.to_string();
        let mut guard = 0;
        while let Some(p) = self.parent.get(&cur) {
            if *p == cur || guard > self.parent.len() {
                break;
            }
            cur = p.clone();
            guard += 1;
        }
        if !self.parent.contains_key(n) {
            self.parent.insert(n.to_string(), n.to_string());
        }
        cur
    }
    fn union(&mut self, a: &str, b: &str) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // Deterministic: the smaller name becomes the root.
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent.insert(hi, lo);
        }
    }
    fn label(&self, root: &str) -> String {
        root.to_string()
    }
}

#[cfg(test)]
mod tests {
    use crate::check::{check_source, Options};

    const HELICAL: &str = "
        node n1 { position = [0 mm, 0 mm, 0 mm] }
        node n2 { position = [CD, 0 mm, 0 mm] }
        gear g1 { at = n1 kind = helical hand = left teeth = 20 module = 3 mm face_width = 30 mm mass = 1 kg polar_inertia = 1e-3 kg*m^2 }
        gear g2 { at = n2 kind = helical teeth = 40 module = 3 mm face_width = 30 mm mass = 2 kg polar_inertia = 4e-3 kg*m^2 }
        mesh m { pinion = g1 gear = g2 helix_angle = 20 deg stiffness = 3e8 N/m }
        model t { reference_frame = relative }
    ";

    fn errors(cd: &str) -> Vec<String> {
        let out = check_source(&HELICAL.replace("CD", cd), &Options::default());
        out.diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| d.message.clone())
            .collect()
    }

    #[test]
    fn helical_pair_at_transverse_center_distance_is_accepted() {
        // a = m_n (z1 + z2) / (2 cos beta) = 3 mm x 60 / (2 cos 20 deg) = 95.776 mm
        assert!(
            errors("3 mm * 60 / (2 * cos(20 deg))").is_empty(),
            "{:?}",
            errors("3 mm * 60 / (2 * cos(20 deg))")
        );
        let out = check_source(
            &HELICAL.replace("CD", "3 mm * 60 / (2 * cos(20 deg))"),
            &Options::default(),
        );
        let g1 = out.model.unwrap().gears["g1"].pitch_radius;
        assert!((g1 - 0.03 / 20f64.to_radians().cos()).abs() < 1e-12);
    }

    #[test]
    fn helical_gear_mass_and_inertia_use_the_transverse_pitch_diameter() {
        // By hand, a solid steel disk of the transverse pitch diameter and the face width:
        // d = m_n z / cos(beta) = 3 mm x 73 / cos 20 deg = 233.0549 mm, b = 40 mm,
        // m = rho pi d^2 / 4 b = 7850 x pi x 0.2330549^2 / 4 x 0.04 = 13.3948 kg,
        // J_p = m d^2 / 8 = 0.0909416 kg m^2. (With m_n z = 219 mm: 11.83 kg, 12 % light.)
        let text = "
            material steel { E = 206 GPa nu = 0.3 rho = 7850 kg/m^3 }
            node n1 { position = [0 mm, 0 mm, 0 mm] }
            node n2 { position = [3 mm * 94 / (2 * cos(20 deg)), 0 mm, 0 mm] }
            gear g1 { at = n1 kind = helical hand = left teeth = 21 module = 3 mm face_width = 40 mm material = steel }
            gear g2 { at = n2 kind = helical hand = right teeth = 73 module = 3 mm face_width = 40 mm material = steel }
            mesh m { pinion = g1 gear = g2 helix_angle = 20 deg stiffness = 3e8 N/m }
            model t { reference_frame = relative }
        ";
        let out = check_source(text, &Options::default());
        let model = out.model.expect("checks");
        let wheel = &model.items["g2"];
        let (mass, jp) = (
            wheel.si("mass").unwrap_or(0.0),
            wheel.si("polar_inertia").unwrap_or(0.0),
        );
        assert!((mass - 13.3948).abs() < 1e-4, "{mass}");
        assert!((jp - 0.0909416).abs() < 1e-6, "{jp}");
        let r = model.gears["g2"].pitch_radius;
        assert!((r - 0.11652747).abs() < 1e-8, "{r}");
    }

    #[test]
    fn helical_pair_at_normal_module_center_distance_is_rejected() {
        // m_n (z1 + z2) / 2 = 90 mm is the spur center distance, not the helical one.
        assert!(errors("90 mm")
            .iter()
            .any(|e| e.contains("sum of their pitch radii")));
    }
}
