//! Human-readable summary of a checked model: what `gear check --explain` prints.
//! Deterministic text (sorted, fixed number formatting), so it can be snapshot-tested.

mod mesh_values;

pub use mesh_values::mesh_values;

use crate::model::Model;
use crate::render::{number, quantity};
use crate::units::Dim;
use std::collections::BTreeMap;
use std::fmt::Write;

pub fn summary(model: &Model) -> String {
    let mut s = String::new();
    let title = model
        .model_item()
        .and_then(|m| match m.get("title").map(|c| &c.value) {
            Some(crate::model::Value::Str(t)) => Some(t.clone()),
            _ => None,
        });
    if let Some(t) = title {
        let _ = writeln!(s, "{t}");
    }
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for it in model.items.values() {
        *counts.entry(it.kind.as_str()).or_default() += 1;
    }
    let dofs = model.dofs();
    let _ = writeln!(
        s,
        "items: {}",
        counts
            .iter()
            .map(|(k, n)| format!("{n} {k}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let dof_names: Vec<&str> = dofs.iter().map(|i| crate::schema::DOF_WORDS[*i]).collect();
    let _ = writeln!(
        s,
        "nodes: {} x {} DOF ({}) = {} DOF before shaft subdivision",
        model.nodes.len(),
        dofs.len(),
        dof_names.join(", "),
        model.nodes.len() * dofs.len()
    );
    if !model.params.is_empty() {
        let _ = writeln!(s, "\nparameters:");
        for p in model.params.values() {
            let _ = writeln!(
                s,
                "  {:<24} {}{}",
                p.name,
                p.value.display(),
                if p.overridden { "  (--set)" } else { "" }
            );
        }
    }
    let _ = writeln!(s, "\nnodes:");
    for n in model.nodes.values() {
        let pos = if n.placed {
            format!(
                "[{}, {}, {}] mm",
                number(n.position[0] * 1e3),
                number(n.position[1] * 1e3),
                number(n.position[2] * 1e3)
            )
        } else {
            "(not placed)".into()
        };
        let speed = model
            .node_speeds
            .get(&n.name)
            .map(|w| format!("{} rpm", number(w * 60.0 / (2.0 * std::f64::consts::PI))))
            .unwrap_or_default();
        let _ = writeln!(s, "  {:<24} {:<16} {:<36} {}", n.name, n.owner, pos, speed);
    }
    if !model.gears.is_empty() {
        let _ = writeln!(s, "\ngears:");
        for g in model.gears.values() {
            let speed = model
                .body_speed(&g.name)
                .map(|w| format!("{} rpm", number(w * 60.0 / (2.0 * std::f64::consts::PI))))
                .unwrap_or_else(|| "-".into());
            let _ = writeln!(
                s,
                "  {:<24} {:<12} z = {:<4} m = {:<8} pitch radius {:<10} force arm {:<10} speed {}",
                g.name,
                g.kind,
                g.teeth,
                quantity(g.module, Dim::LENGTH),
                quantity(g.pitch_radius, Dim::LENGTH),
                g.force_arm
                    .map(|f| quantity(f, Dim::LENGTH))
                    .unwrap_or_else(|| "(per mesh)".into()),
                speed
            );
        }
    }
    if !model.meshes.is_empty() {
        let _ = writeln!(s, "\nmeshes:");
        for m in model.meshes.values() {
            let mesh_hz = model
                .mesh_frequency_hz(m)
                .map(|f| format!("{} Hz", number(f)))
                .unwrap_or_else(|| "-".into());
            let cp = m
                .contact_point
                .map(|c| {
                    format!(
                        "[{}, {}, {}] mm",
                        number(c[0] * 1e3),
                        number(c[1] * 1e3),
                        number(c[2] * 1e3)
                    )
                })
                .unwrap_or_else(|| "(lumped)".into());
            let _ = writeln!(
                s,
                "  {:<24} {:<10} {} -> {}  ratio {:<10} mesh frequency {:<12} contact {}",
                m.name,
                m.kind,
                m.pinion,
                m.gear,
                number(m.ratio),
                mesh_hz,
                cp
            );
        }
    }
    if !model.derivations.is_empty() {
        let _ = writeln!(s, "\nderived values:");
        for d in &model.derivations {
            let _ = writeln!(s, "  {}.{} = {}   ({})", d.item, d.quantity, d.value, d.how);
        }
    }
    s
}

/// `gear check --explain`: [`summary`], then the values lowering derives for every mesh
/// (mean stiffness, contact ratios, damping and its effective mass, phase, friction switch,
/// hands); when lowering fails, why.
pub fn explain(model: &Model) -> String {
    let mut s = summary(model);
    match crate::lower::lower(model) {
        Ok(graph) => s.push_str(&mesh_values::render(&mesh_values(model, &graph))),
        Err(d) => {
            let why = d.first().map(|d| d.message.as_str()).unwrap_or("");
            let _ = writeln!(s, "\nmesh values: not found, lowering fails: {why}");
        }
    }
    s
}

/// `gear check --explain --format json`: [`summary_json`] with `mesh_values`, one object
/// per mesh (`mesh_values::MeshValues`), or `mesh_values_error` when lowering fails.
pub fn explain_json(model: &Model) -> serde_json::Value {
    let mut j = summary_json(model);
    if let serde_json::Value::Object(o) = &mut j {
        match crate::lower::lower(model) {
            Ok(graph) => {
                let v = serde_json::to_value(mesh_values(model, &graph)).unwrap_or_default();
                o.insert("mesh_values".into(), v);
            }
            Err(d) => {
                let why = d.first().map(|d| d.message.clone()).unwrap_or_default();
                o.insert("mesh_values_error".into(), serde_json::json!(why));
            }
        }
    }
    j
}

/// The JSON key suffix of an SI unit: `kg*m^2` -> `kg_m2`, `N/m` -> `n_per_m`; empty for a
/// plain number.
fn unit_suffix(dim: Dim) -> String {
    let unit = dim.si_unit();
    if unit.is_empty() {
        return unit;
    }
    let key = unit
        .to_lowercase()
        .replace('^', "")
        .replace('*', "_")
        .replace('/', "_per_");
    format!("_{key}")
}

/// `gear check --explain --format json`: what [`summary`] shows, as one JSON document with
/// SI values under keys that name their unit (`position_m`, `speed_rpm`, `mass_kg`).
pub fn summary_json(model: &Model) -> serde_json::Value {
    use serde_json::{json, Map, Value as J};
    let rpm = |w: f64| w * 60.0 / (2.0 * std::f64::consts::PI);
    let mut counts = Map::new();
    for it in model.items.values() {
        let n = counts.get(&it.kind).and_then(J::as_u64).unwrap_or(0);
        counts.insert(it.kind.clone(), json!(n + 1));
    }
    let dofs: Vec<&str> = model
        .dofs()
        .iter()
        .map(|i| crate::schema::DOF_WORDS[*i])
        .collect();
    let params: Vec<J> = model
        .params
        .values()
        .map(|p| {
            let mut o = Map::new();
            o.insert("name".into(), json!(p.name));
            o.insert(
                format!("value{}", unit_suffix(p.value.dim)),
                json!(p.value.si),
            );
            o.insert("overridden".into(), json!(p.overridden));
            J::Object(o)
        })
        .collect();
    let nodes: Vec<J> = model
        .nodes
        .values()
        .map(|n| {
            json!({
                "name": n.name,
                "owner": n.owner,
                "placed": n.placed,
                "position_m": n.position,
                "speed_rpm": model.node_speeds.get(&n.name).map(|w| rpm(*w)),
            })
        })
        .collect();
    let gears: Vec<J> = model
        .gears
        .values()
        .map(|g| {
            json!({
                "name": g.name,
                "kind": g.kind.as_str(),
                "teeth": g.teeth,
                "module_m": g.module,
                "pitch_radius_m": g.pitch_radius,
                "force_arm_m": g.force_arm,
                "speed_rpm": model.body_speed(&g.name).map(rpm),
            })
        })
        .collect();
    let meshes: Vec<J> = model
        .meshes
        .values()
        .map(|m| {
            let mesh_hz = model.mesh_frequency_hz(m);
            json!({
                "name": m.name,
                "kind": m.kind.as_str(),
                "pinion": m.pinion,
                "gear": m.gear,
                "ratio": m.ratio,
                "mesh_frequency_hz": mesh_hz,
                "contact_point_m": m.contact_point,
            })
        })
        .collect();
    // Derived values with the SI number the model holds (`mass_kg`), or the word (`hand`).
    let derived: Vec<J> = model
        .derivations
        .iter()
        .map(|d| {
            let mut o = Map::new();
            o.insert("item".into(), json!(d.item));
            o.insert("quantity".into(), json!(d.quantity));
            let checked = model.items.get(&d.item).and_then(|i| i.get(&d.quantity));
            match checked.map(|c| &c.value) {
                Some(crate::model::Value::Num(n)) => {
                    o.insert(format!("value{}", unit_suffix(n.dim)), json!(n.si));
                }
                Some(crate::model::Value::Word(w)) => {
                    o.insert("value".into(), json!(w));
                }
                _ => {
                    o.insert("value".into(), json!(d.value));
                }
            }
            o.insert("how".into(), json!(d.how));
            J::Object(o)
        })
        .collect();
    let title = model
        .model_item()
        .and_then(|m| match m.get("title").map(|c| &c.value) {
            Some(crate::model::Value::Str(t)) => Some(t.clone()),
            _ => None,
        });
    json!({
        "title": title,
        "items": counts,
        "dofs": dofs,
        "parameters": params,
        "nodes": nodes,
        "gears": gears,
        "meshes": meshes,
        "derived": derived,
    })
}

/// `gear build --emit summary`: counts, the kinematic table, the mesh table and the
/// rigid-body modes of the compiled system.
pub fn system_summary(sys: &crate::assemble::System) -> String {
    let g = &sys.graph;
    let mut s = String::new();
    if let Some(t) = &g.title {
        let _ = writeln!(s, "{t}");
    }
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    for e in &g.elements {
        *kinds.entry(e.kind.name()).or_default() += 1;
    }
    let _ = writeln!(
        s,
        "{} nodes ({} on shaft interiors), {} DOF ({} per node), {} elements ({}), {} meshes, {} bodies, {} torques, {} unbalances",
        g.nodes.len(),
        g.nodes.iter().filter(|n| n.interior).count(),
        sys.n(),
        g.dofs.kept.len(),
        g.elements.len(),
        kinds.iter().map(|(k, n)| format!("{n} {k}")).collect::<Vec<_>>().join(", "),
        g.meshes.len(),
        g.bodies.len(),
        g.torques.len(),
        g.unbalances.len()
    );
    // Forces only when the model has any (the line of every other model stays as it was).
    if !g.forces.is_empty() {
        s.pop();
        let _ = writeln!(
            s,
            ", {} force{}",
            g.forces.len(),
            if g.forces.len() == 1 { "" } else { "s" }
        );
    }
    let rpm = |w: f64| w * 60.0 / (2.0 * std::f64::consts::PI);
    let _ = writeln!(
        s,
        "reference speed: {} rpm{}",
        number(rpm(sys.speed)),
        g.reference
            .as_ref()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default()
    );
    let [nm, nc, ng, nk] = sys.sparse.nnz();
    let _ = writeln!(
        s,
        "matrices (sparse, {n} x {n}): nonzeros M {nm}, C {nc}, G {ng}, K {nk} ({} % of K filled)",
        number(100.0 * nk as f64 / ((sys.n() * sys.n()).max(1)) as f64),
        n = sys.n()
    );
    let _ = writeln!(s, "\nkinematics (speed of every body):");
    let _ = writeln!(
        s,
        "  {:<24} {:<24} {:>12} {:>14}",
        "body", "node", "ratio", "speed rpm"
    );
    for b in &g.bodies {
        let n = &g.nodes[b.node];
        let _ = writeln!(
            s,
            "  {:<24} {:<24} {:>12} {:>14}",
            b.name,
            n.name,
            number(n.speed_ratio),
            number(rpm(sys.speed * n.speed_ratio))
        );
    }
    if !g.meshes.is_empty() {
        let _ = writeln!(s, "\nmeshes:");
        let _ = writeln!(
            s,
            "  {:<22} {:<10} {:<30} {:<26} {:<20} {:>12} {:>11} {:>9}",
            "mesh", "kind", "pair", "line of action", "pitch radii mm", "mesh Hz", "k N/m", "phase"
        );
        for m in &g.meshes {
            let loa = m
                .line_of_action
                .map(|n| format!("[{}, {}, {}]", number(n[0]), number(n[1]), number(n[2])))
                .unwrap_or_else(|| "(torsional)".into());
            let pinion_speed = m.pinion_relative_ratio() * sys.speed;
            let mesh_hz = pinion_speed.abs() / (2.0 * std::f64::consts::PI) * m.teeth[0] as f64;
            let phase = m
                .phase
                .map(|p| format!("{} deg", number(p.to_degrees())))
                .unwrap_or_else(|| "auto".into());
            let _ = writeln!(
                s,
                "  {:<22} {:<10} {:<30} {:<26} {:<20} {:>12} {:>11} {:>9}",
                m.name,
                m.kind,
                format!("{} -> {}", m.pinion, m.gear),
                loa,
                format!(
                    "{} / {}",
                    number(m.radii[0] * 1e3),
                    number(m.radii[1] * 1e3)
                ),
                number(mesh_hz),
                number(m.k_mean),
                phase
            );
        }
    }
    match crate::solve::rigid_body_modes(sys) {
        Ok(r) if r.is_empty() => {
            let _ = writeln!(s, "\nrigid-body modes: none");
        }
        Ok(r) => {
            let _ = writeln!(s, "\nrigid-body modes: {}", r.len());
            for m in r {
                let _ = writeln!(
                    s,
                    "  {}: {} ({})",
                    m.index,
                    m.description,
                    m.nodes.join(", ")
                );
            }
        }
        Err(e) => {
            let _ = writeln!(s, "\nrigid-body modes: not computed ({e})");
        }
    }
    s
}

/// `gear build --emit dot`: the element graph in Graphviz form. Nodes are model nodes,
/// edges are elements joining them; meshes are drawn bold and red so that closed loops
/// of meshes stand out; bodies and bearings to ground label their node.
pub fn element_graph_dot(g: &crate::lower::ElementGraph) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "graph gear {{");
    let _ = writeln!(s, "  graph [overlap = false, splines = true];");
    let _ = writeln!(
        s,
        "  node [shape = box, fontname = \"Helvetica\", fontsize = 10];"
    );
    let quote = |t: &str| format!("\"{}\"", t.replace('"', "'"));
    for n in &g.nodes {
        let bodies: Vec<&str> = g
            .bodies
            .iter()
            .filter(|b| g.nodes[b.node].name == n.name)
            .map(|b| b.name.as_str())
            .collect();
        let grounded: Vec<&str> = g
            .elements
            .iter()
            .filter(|e| {
                e.nodes.len() == 1
                    && e.nodes[0] == g.node_index(&n.name).unwrap_or(usize::MAX)
                    && e.kind.name() == "bearing"
            })
            .map(|e| e.name.as_str())
            .collect();
        let mut label = n.name.clone();
        if !bodies.is_empty() {
            label.push_str(&format!("\\n{}", bodies.join(", ")));
        }
        if !grounded.is_empty() {
            label.push_str(&format!("\\n⏚ {}", grounded.join(", ")));
        }
        let shape = if n.interior {
            "point"
        } else if bodies.is_empty() {
            "box"
        } else {
            "box, style = bold"
        };
        let _ = writeln!(
            s,
            "  {} [label = {}, shape = {shape}];",
            quote(&n.name),
            quote(&label)
        );
    }
    for e in &g.elements {
        if e.nodes.len() == 2 {
            let (a, b) = (&g.nodes[e.nodes[0]].name, &g.nodes[e.nodes[1]].name);
            let style = match e.kind.name() {
                "shaft" => "color = gray30",
                "bearing" => "style = dashed",
                _ => "style = dotted",
            };
            let label = if e.kind.name() == "shaft" {
                String::new()
            } else {
                format!(", label = {}", quote(&e.name))
            };
            let _ = writeln!(s, "  {} -- {} [{style}{label}];", quote(a), quote(b));
        }
    }
    for m in &g.meshes {
        let (a, b) = (&g.nodes[m.nodes[0]].name, &g.nodes[m.nodes[1]].name);
        let _ = writeln!(
            s,
            "  {} -- {} [color = red, penwidth = 2, label = {}];",
            quote(a),
            quote(b),
            quote(&m.name)
        );
    }
    let _ = writeln!(s, "}}");
    s
}

/// `gear build --emit json`: the compiled system — DOF map, nodes, elements, meshes,
/// loads and the matrices as nonzero triplets `[row, col, value]` (0-based), SI units.
pub fn system_json(sys: &crate::assemble::System) -> String {
    use serde_json::json;
    let g = &sys.graph;
    let triplets = |m: &crate::assemble::SparseMat| -> Vec<serde_json::Value> {
        let mut v = Vec::new();
        for j in 0..m.ncols() {
            for (&i, &x) in m.row_idx_of_col_raw(j).iter().zip(m.val_of_col(j)) {
                if x != 0.0 {
                    v.push(json!([i, j, x]));
                }
            }
        }
        v
    };
    let dofs: Vec<serde_json::Value> = g
        .dofs
        .labels
        .iter()
        .enumerate()
        .map(|(i, (n, d))| json!({"index": i, "node": g.nodes[*n].name, "dof": crate::schema::DOF_WORDS[*d]}))
        .collect();
    let nodes: Vec<serde_json::Value> = g
        .nodes
        .iter()
        .map(|n| json!({"name": n.name, "owner": n.owner, "position_m": n.position, "axis": n.axis, "speed_ratio": n.speed_ratio, "interior": n.interior}))
        .collect();
    let elements: Vec<serde_json::Value> = g
        .elements
        .iter()
        .map(|e| json!({"kind": e.kind.name(), "name": e.name, "source": e.source, "nodes": e.nodes.iter().map(|&i| &g.nodes[i].name).collect::<Vec<_>>()}))
        .collect();
    let meshes: Vec<serde_json::Value> = g
        .meshes
        .iter()
        .map(|m| {
            json!({
                "name": m.name, "kind": m.kind.as_str(), "pinion": m.pinion, "gear": m.gear,
                "line_of_action": m.line_of_action, "contact_point_m": m.contact,
                "h": m.h, "arms_m": m.arms, "pitch_radii_m": m.radii,
                "mean_stiffness_n_per_m": m.k_mean, "stiffness_how": m.stiffness_how,
                "damping_n_s_per_m": m.damping, "half_backlash_m": m.half_backlash,
                "teeth": m.teeth, "ratio": m.ratio, "phase_rad": m.phase,
            })
        })
        .collect();
    let torques: Vec<serde_json::Value> = g
        .torques
        .iter()
        .map(|t| json!({"name": t.name, "node": g.nodes[t.node].name, "mean_n_m": t.harmonic.mean, "amplitude_n_m": t.harmonic.amplitude, "frequency_hz": t.harmonic.frequency_hz, "order": t.harmonic.order, "phase_rad": t.harmonic.phase}))
        .collect();
    let unbalances: Vec<serde_json::Value> = g
        .unbalances
        .iter()
        .map(|u| json!({"name": u.name, "node": g.nodes[u.node].name, "amount_kg_m": u.amount, "phase_rad": u.phase}))
        .collect();
    let forces: Vec<serde_json::Value> = g
        .forces
        .iter()
        .map(|f| json!({"name": f.name, "node": g.nodes[f.node].name, "direction": f.direction, "mean_n": f.harmonic.mean, "amplitude_n": f.harmonic.amplitude, "frequency_hz": f.harmonic.frequency_hz, "order": f.harmonic.order, "phase_rad": f.harmonic.phase}))
        .collect();
    let mut v = json!({
        "title": g.title,
        "dof_count": sys.n(),
        "speed_rpm": sys.speed * 60.0 / (2.0 * std::f64::consts::PI),
        "dofs": dofs,
        "nodes": nodes,
        "elements": elements,
        "meshes": meshes,
        "torques": torques,
        "unbalances": unbalances,
        "matrices": {
            "m": triplets(&sys.sparse.m),
            "c": triplets(&sys.sparse.c),
            "g": triplets(&sys.g_sparse()),
            "k": triplets(&sys.sparse.k),
        },
    });
    // Forces only when the model has any (the output of every other model stays as it was).
    if let (Some(o), false) = (v.as_object_mut(), forces.is_empty()) {
        o.insert("forces".into(), serde_json::Value::Array(forces));
    }
    serde_json::to_string_pretty(&v).unwrap_or_default()
}
