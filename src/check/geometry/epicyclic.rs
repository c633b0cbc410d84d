//! Epicyclic kinematics: the speeds of a planetary whose carrier turns (`model.carrier`).
//!
//! In the frame turning with the carrier every gear axis is fixed, so each mesh's ratio
//! (from its placement, as for a fixed-axis pair) holds for the speeds relative to the
//! carrier: `w_g - w_c = ratio (w_p - w_c)` for a mesh with a planet, `w_g = ratio w_p`
//! for one without. With the reference speed and the members `model.fixed` holds still,
//! these are linear equations in the speeds of the rotating groups (a sun-planet-ring
//! train gives Willis' `(w_s - w_c) / (w_r - w_c) = -z_r / z_s`). They are solved by SVD:
//! a residual means they contradict each other (E1107); a group in the null space has
//! no derivable speed (W0804, as for a body no mesh reaches). The speeds go to
//! `Model::node_speeds`, the one home of every member's speed; the carrier, its planets
//! and its speed ratio to `Model::carrier`.

use super::{MeshIn, UnionFind};
use crate::check::Checker;
use crate::diagnostics::{codes, Diagnostic};
use crate::model::{Carrier, Derivation};
use crate::render::number;
use crate::syntax::ast::Span;
use nalgebra::{DMatrix, DVector};
use std::collections::{BTreeMap, BTreeSet};

const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// Relative tolerance of the linear solve (rank and residual).
const TOLERANCE: f64 = 1e-9;

/// What `model.carrier` names, resolved: its body, node, axis, group and planets.
struct CarrierIn {
    body: String,
    span: Span,
    node: String,
    axis: [f64; 3],
    group: String,
    planet_groups: BTreeSet<String>,
}

impl Checker {
    /// Speeds of every rotating group of a model with `model.carrier` (module docs).
    pub(super) fn epicyclic_kinematics(
        &mut self,
        meshes: &[MeshIn],
        uf: &mut UnionFind,
        nodes: &[String],
    ) {
        let Some(carrier) = self.carrier_in(uf) else {
            return;
        };
        if !self.planet_axes(meshes, uf, &carrier) {
            return;
        }
        let Some(reference) = self.reference_group(uf) else {
            return;
        };
        let mut groups: Vec<String> = nodes.iter().map(|n| uf.find(n)).collect();
        groups.sort();
        groups.dedup();
        let col: BTreeMap<&str, usize> = groups
            .iter()
            .enumerate()
            .map(|(i, g)| (g.as_str(), i))
            .collect();
        let mut rows: Vec<(Vec<(usize, f64)>, f64)> =
            vec![(vec![(col[reference.as_str()], 1.0)], 1.0)];
        for node in self.fixed_nodes() {
            rows.push((vec![(col[uf.find(&node).as_str()], 1.0)], 0.0));
        }
        for m in meshes {
            let Some((r, a, b)) = self.mesh_groups(m, uf) else {
                continue;
            };
            let mut row = vec![(col[b.as_str()], 1.0), (col[a.as_str()], -r)];
            if carrier.planet_groups.contains(&a) || carrier.planet_groups.contains(&b) {
                row.push((col[carrier.group.as_str()], r - 1.0));
            }
            rows.push((row, 0.0));
        }
        let Some(ratios) = self.solve_speeds(&rows, groups.len()) else {
            return;
        };
        let speed = self.model.model_item().and_then(|mi| mi.si("speed"));
        for n in nodes {
            let g = uf.find(n);
            let r = ratios[col[g.as_str()]];
            self.model.node_ratios.insert(n.clone(), r.unwrap_or(0.0));
            if let (Some(r), Some(s)) = (r, speed) {
                self.model.node_speeds.insert(n.clone(), r * s);
            }
        }
        if let Some(ratio) = ratios[col[carrier.group.as_str()]] {
            let planets: BTreeSet<String> = self
                .model
                .gears
                .values()
                .filter(|g| carrier.planet_groups.contains(&uf.find(&g.node)))
                .map(|g| g.name.clone())
                .collect();
            self.model.carrier = Some(Carrier {
                body: carrier.body.clone(),
                node: carrier.node.clone(),
                axis: carrier.axis,
                ratio,
                planets,
            });
            self.explain_planetary(meshes);
        }
        if speed.is_some() {
            self.underived_speeds();
        }
    }

    /// `model.carrier` resolved; its planets are the groups a bearing joins to it.
    fn carrier_in(&mut self, uf: &mut UnionFind) -> Option<CarrierIn> {
        let mi = self.model.model_item()?.clone();
        let prop = mi.get("carrier")?;
        let body = prop.word()?.to_string();
        let node = self.model.items.get(&body)?.word("at")?.to_string();
        let axis = self.model.nodes.get(&node)?.axis;
        let group = uf.find(&node);
        let bearings: Vec<(String, String)> = self
            .model
            .items_of("bearing")
            .filter_map(|b| Some((b.word("at")?.to_string(), b.word("to")?.to_string())))
            .collect();
        let gear_groups: BTreeSet<String> = self
            .model
            .gears
            .values()
            .map(|g| g.node.clone())
            .collect::<Vec<_>>()
            .iter()
            .map(|n| uf.find(n))
            .collect();
        let mut planet_groups = BTreeSet::new();
        for (a, b) in bearings {
            let (ga, gb) = (uf.find(&a), uf.find(&b));
            for (this, other) in [(&ga, &gb), (&gb, &ga)] {
                if *this == group && *other != group && gear_groups.contains(other) {
                    planet_groups.insert(other.clone());
                }
            }
        }
        if planet_groups.is_empty() {
            self.push(
                Diagnostic::error(
                    codes::CARRIER_RULE,
                    format!("the carrier `{body}` carries no planet"),
                )
                .primary(prop.span, "declared the carrier here")
                .help(format!("a planet is a gear on a `bearing` whose `at` is the planet's node and whose `to` is `{node}`, the carrier's node")),
            );
            return None;
        }
        Some(CarrierIn {
            body,
            span: prop.span,
            node,
            axis,
            group,
            planet_groups,
        })
    }

    /// Every gear of a planet and every gear meshing with one turns about the carrier's
    /// axis (in the carrier frame the relative speeds are about that axis).
    fn planet_axes(&mut self, meshes: &[MeshIn], uf: &mut UnionFind, carrier: &CarrierIn) -> bool {
        let mut ok = true;
        for m in meshes {
            let (Some(pg), Some(gg)) = (
                self.model.gears.get(&m.pinion),
                self.model.gears.get(&m.gear),
            ) else {
                continue;
            };
            let (pn, gn) = (pg.node.clone(), gg.node.clone());
            if !carrier.planet_groups.contains(&uf.find(&pn))
                && !carrier.planet_groups.contains(&uf.find(&gn))
            {
                continue;
            }
            for (gear, node, span) in [(&m.pinion, &pn, m.pinion_span), (&m.gear, &gn, m.gear_span)]
            {
                let axis = self
                    .model
                    .nodes
                    .get(node)
                    .map_or([0.0, 0.0, 1.0], |n| n.axis);
                let dot: f64 = axis.iter().zip(carrier.axis).map(|(a, b)| a * b).sum();
                if dot < 1.0 - TOLERANCE {
                    ok = false;
                    self.push(
                        Diagnostic::error(
                            codes::CARRIER_AXIS,
                            format!("`{gear}` meshes in the planetary of carrier `{}` but does not turn about the carrier's axis", carrier.body),
                        )
                        .primary(span, "this gear")
                        .secondary(carrier.span, "the carrier")
                        .help("the planets and the gears they mesh with turn about axes parallel to the carrier's, in the same sense (give their nodes the carrier node's `axis`)"),
                    );
                }
            }
        }
        ok
    }

    /// The reference body's group; a carrier needs one.
    fn reference_group(&mut self, uf: &mut UnionFind) -> Option<String> {
        let mi = self.model.model_item()?.clone();
        let node = mi
            .word("reference")
            .and_then(|b| self.model.items.get(b))
            .and_then(|i| i.word("at"))
            .map(str::to_string);
        if node.is_none() && mi.get("reference").is_none() {
            if let Some(c) = mi.get("carrier") {
                self.push(
                    Diagnostic::error(
                        codes::CARRIER_RULE,
                        "a rotating carrier needs a `reference` body whose speed the others follow",
                    )
                    .primary(c.span, "the carrier")
                    .help("give `reference` (e.g. the sun) and `speed` in `model`"),
                );
            }
        }
        Some(uf.find(&node?))
    }

    /// The nodes of the bodies `model.fixed` holds still.
    fn fixed_nodes(&self) -> Vec<String> {
        let Some(mi) = self.model.model_item() else {
            return Vec::new();
        };
        let Some(crate::model::Value::List(list)) = mi.get("fixed").map(|c| &c.value) else {
            return Vec::new();
        };
        list.iter()
            .filter_map(|c| c.word())
            .filter_map(|b| self.model.items.get(b)?.word("at"))
            .map(str::to_string)
            .collect()
    }

    /// Least-squares speeds of `rows` (`sum coef * w = rhs`), `None` per group the rows
    /// leave free; `None` after E1107 when the rows contradict each other.
    fn solve_speeds(
        &mut self,
        rows: &[(Vec<(usize, f64)>, f64)],
        n: usize,
    ) -> Option<Vec<Option<f64>>> {
        let mut a = DMatrix::<f64>::zeros(rows.len().max(n), n);
        let mut b = DVector::<f64>::zeros(rows.len().max(n));
        for (i, (coefs, rhs)) in rows.iter().enumerate() {
            for &(j, c) in coefs {
                a[(i, j)] += c;
            }
            b[i] = *rhs;
        }
        let svd = a.clone().svd(true, true);
        let smax = svd.singular_values.max();
        let x = svd.solve(&b, TOLERANCE * smax).ok()?;
        let residual = (&a * &x - &b).norm();
        if residual > TOLERANCE * (1.0 + b.norm()) {
            self.contradiction();
            return None;
        }
        let v_t = svd.v_t.as_ref()?;
        let free: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&k| svd.singular_values[k] <= TOLERANCE * smax)
            .collect();
        // A member the equations hold still comes out as round-off: it is zero.
        let largest = x.amax();
        Some(
            (0..n)
                .map(|j| {
                    let loose = free.iter().any(|&k| v_t[(k, j)].abs() > TOLERANCE.sqrt());
                    let w = if x[j].abs() <= TOLERANCE * largest {
                        0.0
                    } else {
                        x[j]
                    };
                    (!loose).then_some(w)
                })
                .collect(),
        )
    }

    fn contradiction(&mut self) {
        let Some(mi) = self.model.model_item().cloned() else {
            return;
        };
        let mut d = Diagnostic::error(
            codes::CARRIER_SPEEDS,
            "the speeds of the planetary contradict each other: the reference speed, the fixed members and the mesh ratios admit no set of speeds",
        );
        for p in ["reference", "fixed", "carrier"] {
            if let Some(c) = mi.get(p) {
                d = d.secondary(c.span, format!("`{p}`"));
            }
        }
        if let Some(c) = mi.get("fixed").or(mi.get("carrier")) {
            d = d.primary(c.span, "these constraints");
        }
        self.push(d.help("a planetary has two speeds to give: the reference's and one fixed member (the ring of a simple planetary); do not fix the reference's own group or a member the meshes already tie to it"));
    }

    /// `--explain` records: the carrier's speed, each planet's absolute and relative spin,
    /// each planet mesh's frequency.
    fn explain_planetary(&mut self, meshes: &[MeshIn]) {
        let Some(c) = self.model.carrier.clone() else {
            return;
        };
        let Some(w_c) = self.model.carrier_speed() else {
            return;
        };
        let mut records = vec![Derivation {
            item: c.body.clone(),
            quantity: "carrier speed".into(),
            value: format!("{} rpm", number(w_c * RPM)),
            how: format!("{} x the reference speed, from the meshes in the carrier frame: w_g - w_c = ratio (w_p - w_c)", number(c.ratio)),
        }];
        for p in &c.planets {
            let Some(w) = self.model.body_speed(p) else {
                continue;
            };
            records.push(Derivation {
                item: p.clone(),
                quantity: "planet spin".into(),
                value: format!("{} rpm absolute, {} rpm relative to the carrier", number(w * RPM), number((w - w_c) * RPM)),
                how: "relative spin from the planet's mesh with the sun in the carrier frame; absolute = relative + carrier".into(),
            });
        }
        for m in meshes {
            let Some(geom) = self.model.meshes.get(&m.name) else {
                continue;
            };
            if self.model.mesh_carrier_ratio(geom) == 0.0
                && !c.planets.contains(&m.pinion)
                && !c.planets.contains(&m.gear)
            {
                continue;
            }
            let Some(f) = self.model.mesh_frequency_hz(geom) else {
                continue;
            };
            let z = self.model.gears.get(&m.pinion).map_or(0, |g| g.teeth);
            records.push(Derivation {
                item: m.name.clone(),
                quantity: "mesh frequency".into(),
                value: format!("{} Hz", number(f)),
                how: format!("z_p |w_p - w_c| / 2 pi with z_p = {z}: the pinion's spin relative to the carrier"),
            });
        }
        self.model.derivations.extend(records);
    }
}

#[cfg(test)]
mod tests {
    use crate::check::{check_source, Options};
    use std::f64::consts::PI;

    const PLANETARY: &str = include_str!("../../../models/planetary_rotating_carrier.gear");

    fn model(src: &str) -> crate::model::Model {
        let out = check_source(src, &Options::default());
        let errors: Vec<String> = out
            .diagnostics
            .iter()
            .filter(|d| d.severity == crate::diagnostics::Severity::Error)
            .map(|d| format!("{}: {}", d.code.0, d.message))
            .collect();
        out.model.unwrap_or_else(|| panic!("{errors:?}"))
    }

    fn rpm(m: &crate::model::Model, body: &str) -> f64 {
        m.body_speed(body).unwrap() * 30.0 / PI
    }

    #[test]
    fn simple_planetary_speeds_and_mesh_frequencies_follow_willis() {
        // By hand, z_s = 24, z_p = 24, z_r = 72, sun 3000 rpm, ring fixed. Willis:
        // (w_s - w_c) / (w_r - w_c) = -z_r / z_s = -3, w_r = 0: 3000 - w_c = 3 w_c, so
        // w_c = 750 rpm (ratio 1 + z_r / z_s = 4). Planet relative to the carrier, from its
        // mesh with the sun: w_p - w_c = -(z_s / z_p) (w_s - w_c) = -2250 rpm, absolute
        // -1500 rpm; check with the ring: (w_r - w_c) = (z_p / z_r) (w_p - w_c) = -750 rpm.
        // Mesh frequency z_r |w_r - w_c| / 60 = 72 x 750 / 60 = 900 Hz = z_s |w_s - w_c| / 60
        // = 24 x 2250 / 60 (sun mesh) = z_p |w_p - w_c| / 60 (ring mesh, planet pinion).
        let m = model(PLANETARY);
        let c = m.carrier.as_ref().unwrap();
        assert_eq!(c.body, "carrier");
        assert_eq!(c.planets.len(), 4);
        assert!((c.ratio - 0.25).abs() < 1e-12, "{}", c.ratio);
        assert!((rpm(&m, "carrier") - 750.0).abs() < 1e-9);
        assert!(rpm(&m, "ring").abs() < 1e-9);
        for p in ["planet1", "planet2", "planet3", "planet4"] {
            assert!((rpm(&m, p) + 1500.0).abs() < 1e-9, "{p}: {}", rpm(&m, p));
        }
        for mesh in ["planet1_sun", "planet1_ring", "planet4_sun", "planet4_ring"] {
            let f = m.mesh_frequency_hz(&m.meshes[mesh]).unwrap();
            assert!((f - 900.0).abs() < 1e-9, "{mesh}: {f}");
        }
        // `--explain` records the carrier speed, each planet's spins and the mesh frequency.
        let explained: Vec<(&str, &str)> = m
            .derivations
            .iter()
            .map(|d| (d.item.as_str(), d.quantity.as_str()))
            .collect();
        assert!(explained.contains(&("carrier", "carrier speed")));
        assert!(explained.contains(&("planet2", "planet spin")));
        assert!(explained.contains(&("planet3_ring", "mesh frequency")));
    }

    #[test]
    fn other_fixed_members_give_the_other_trains() {
        // Sun fixed, ring input at 3000 rpm: w_c = w_r z_r / (z_s + z_r) = 2250 rpm.
        let ring_input = PLANETARY
            .replace("reference = sun", "reference = ring")
            .replace("fixed = [ring]", "fixed = [sun]");
        let m = model(&ring_input);
        assert!((rpm(&m, "carrier") - 2250.0).abs() < 1e-9);
        // Planet relative spin from the ring mesh: (w_r - w_c) z_r / z_p = 750 x 3 = 2250
        // rpm, absolute 4500 rpm; mesh frequency 72 x 750 / 60 = 900 Hz again.
        assert!(
            (rpm(&m, "planet1") - 4500.0).abs() < 1e-9,
            "{}",
            rpm(&m, "planet1")
        );
        let f = m.mesh_frequency_hz(&m.meshes["planet2_ring"]).unwrap();
        assert!((f - 900.0).abs() < 1e-9, "{f}");
        // Carrier fixed: the star arrangement, w_r = -w_s z_s / z_r = -1000 rpm, planets
        // -3000 rpm, mesh frequency z_s w_s / 60 = 1200 Hz.
        let star = PLANETARY.replace("fixed = [ring]", "fixed = [carrier]");
        let m = model(&star);
        assert!(rpm(&m, "carrier").abs() < 1e-9);
        assert!((rpm(&m, "ring") + 1000.0).abs() < 1e-9);
        assert!((rpm(&m, "planet3") + 3000.0).abs() < 1e-9);
        let f = m.mesh_frequency_hz(&m.meshes["planet1_sun"]).unwrap();
        assert!((f - 1200.0).abs() < 1e-9, "{f}");
    }

    #[test]
    fn contradictory_or_unusable_carriers_are_errors() {
        let codes = |src: &str| -> Vec<String> {
            check_source(src, &Options::default())
                .diagnostics
                .iter()
                .map(|d| d.code.0.to_string())
                .collect()
        };
        // The reference held still.
        let held = PLANETARY.replace("fixed = [ring]", "fixed = [ring, sun]");
        assert!(
            codes(&held).contains(&"E1107".to_string()),
            "{:?}",
            codes(&held)
        );
        // Without a fixed member the carrier's speed is free: W0804 on it.
        let free = PLANETARY.replace("  fixed = [ring]\n", "");
        assert!(
            codes(&free).contains(&"W0804".to_string()),
            "{:?}",
            codes(&free)
        );
        // `fixed` without `carrier`.
        let no_carrier = PLANETARY.replace("  carrier = carrier\n", "");
        assert!(codes(&no_carrier).contains(&"E1106".to_string()));
        // A carrier without planets.
        let no_planets = PLANETARY.replace("    to = carrier_node\n", "");
        assert!(codes(&no_planets).contains(&"E1106".to_string()));
    }
}
