use super::*;
use crate::test_models;

pub(crate) fn graph(src: &str) -> ElementGraph {
    let model = match crate::compile(src) {
        Ok(m) => m,
        Err(d) => panic!(
            "model does not check: {:#?}",
            d.iter().map(|d| &d.message).collect::<Vec<_>>()
        ),
    };
    match lower(&model) {
        Ok(g) => g,
        Err(d) => panic!(
            "model does not lower: {:#?}",
            d.iter().map(|d| &d.message).collect::<Vec<_>>()
        ),
    }
}

#[test]
fn every_test_model_lowers() {
    for (name, src) in test_models::ALL {
        let g = graph(src);
        assert!(!g.nodes.is_empty(), "{name}");
        assert_eq!(g.dofs.len(), g.nodes.len() * g.dofs.kept.len(), "{name}");
    }
}

#[test]
fn shafts_split_with_interior_nodes_in_order() {
    let g = graph(test_models::ROSS);
    let names: Vec<&str> = g.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["n0", "n0.1", "n2", "n2.1", "n4", "n4.1", "n6"]);
    for (i, n) in g.nodes.iter().enumerate() {
        assert!(
            (n.position[2] - 0.25 * i as f64).abs() < 1e-12,
            "{}",
            n.name
        );
    }
    let shafts = g
        .elements
        .iter()
        .filter(|e| e.kind == ElementKind::Shaft)
        .count();
    assert_eq!(shafts, 6);
    assert_eq!(g.dofs.len(), 42);
    assert_eq!(g.dof_label(0), "n0.x");
    assert_eq!(g.dof_label(41), "n6.rz");
}

#[test]
fn spur_line_of_action_and_arms() {
    // t1: pinion g1 at the origin's shaft, gear g2 at +60 mm x, both axes +z, pinion turning
    // positively. Contact point (20 mm, 0, 50 mm); pinion pitch velocity +y; separating
    // direction +x: n = cos 20 y + sin 20 x, arms r_b1 = 20 cos 20 mm, r_b2 = 40 cos 20 mm.
    let g = graph(test_models::T1);
    let m = &g.meshes[0];
    let a = 20f64.to_radians();
    let n = m.line_of_action.unwrap();
    for (got, want) in n.iter().zip([a.sin(), a.cos(), 0.0]) {
        assert!((got - want).abs() < 1e-12, "{n:?}");
    }
    assert!((m.arms[0] - 0.020 * a.cos()).abs() < 1e-12, "{:?}", m.arms);
    assert!((m.arms[1] - 0.040 * a.cos()).abs() < 1e-12, "{:?}", m.arms);
    assert_eq!(m.k_mean, 3e8);
    assert!((m.ratio + 0.5).abs() < 1e-12);
}

#[test]
fn internal_mesh_separates_ring_outward() {
    // STAR2, mesh r1: star st1 at +40 mm x inside a ring centred at the origin. Contact at
    // +60 mm x (the star's side away from the ring centre); the star turns negatively (sun
    // positive), so its pitch velocity there is -y; the ring is pushed outward (+x).
    let g = graph(test_models::STAR2);
    let m = g.meshes.iter().find(|m| m.name == "r1").unwrap();
    let c = m.contact.unwrap();
    assert!((c[0] - 0.060).abs() < 1e-12, "{c:?}");
    let n = m.line_of_action.unwrap();
    let a = 20f64.to_radians();
    for (got, want) in n.iter().zip([a.sin(), -a.cos(), 0.0]) {
        assert!((got - want).abs() < 1e-12, "{n:?}");
    }
    // Conjugate action: star and ring rotations with the ratio give no deflection.
    let ratio = m.ratio;
    assert!((ratio - 20.0 / 60.0).abs() < 1e-12, "{ratio}");
    assert!(
        (m.arms[0] * 1.0 + m.arms[1] * ratio).abs() < 1e-12,
        "{:?}",
        m.arms
    );
}

#[test]
fn unplaced_torsional_mesh_uses_base_radii() {
    let g = graph(test_models::TORSIONAL_PAIR);
    let m = &g.meshes[0];
    let a = 20f64.to_radians();
    assert!(m.line_of_action.is_none());
    assert!((m.arms[0] - 0.030 * a.cos()).abs() < 1e-12);
    assert!((m.arms[1] - 0.075 * a.cos()).abs() < 1e-12);
    assert_eq!(g.dofs.kept, vec![5]);
}

#[test]
fn face_and_helical_lines_of_action_are_unit_and_drive_positive() {
    // A helical pair and a face-gear pair: n must be a unit vector, and a positive pinion
    // rotation (in its sense of spin) must compress the mesh (arm t1 > 0 times spin sign).
    let helical = r#"
material steel { E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }
node a { position = [0 mm, 0 mm, 0 mm] }
node b { position = [63.851 mm, 0 mm, 0 mm] }
gear p { at = a  kind = helical  hand = left  teeth = 20  module = 2 mm  face_width = 20 mm  material = steel  force_arm = 21.2836 mm }
gear w { at = b  kind = helical  hand = right  teeth = 40  module = 2 mm  face_width = 20 mm  material = steel  force_arm = 42.5672 mm }
mesh m { pinion = p  gear = w  helix_angle = 20 deg  stiffness = iso6336() }
model h { reference = p  speed = 1000 rpm }
"#;
    let g = graph(helical);
    let m = &g.meshes[0];
    let n = m.line_of_action.unwrap();
    let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    assert!((norm - 1.0).abs() < 1e-12);
    // Axial component cos(a_n) sin(b), sign from the left hand: +z for a positive spin.
    let (an, b) = (20f64.to_radians(), 20f64.to_radians());
    assert!((n[2] - an.cos() * b.sin()).abs() < 1e-9, "{n:?}");
    assert!(m.arms[0] > 0.0);
    assert!(m.k_mean > 1e8 && m.k_mean < 1e9, "{}", m.k_mean);
    assert!(m.stiffness_how.contains("ISO 6336"));
}

#[test]
fn helical_axial_force_follows_the_hand_and_the_sense_of_rotation() {
    // By hand: pinion on +z at the origin, gear on +x, pitch point (r, 0, 0). A right-hand
    // helix about +z has the tooth line t = (0, sin b, cos b) there; a pinion turning
    // positively moves the pitch point along +y and pushes the gear perpendicular to t in
    // the pitch plane, along (0, cos b, -sin b): axial component -cos(a_n) sin(b) (negative
    // z). Turning the pinion the other way, or a left hand, flips it; the gear's hand is
    // the opposite one and is taken from the pinion when omitted.
    let text = |hand: &str, rpm: &str| {
        format!(
            r#"
material steel {{ E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }}
node a {{ position = [0 mm, 0 mm, 0 mm] }}
node b {{ position = [2 mm * 60 / (2 * cos(20 deg)), 0 mm, 0 mm] }}
gear p {{ at = a  kind = helical  hand = {hand}  teeth = 20  module = 2 mm  face_width = 20 mm  material = steel }}
gear w {{ at = b  kind = helical  teeth = 40  module = 2 mm  face_width = 20 mm  material = steel }}
mesh m {{ pinion = p  gear = w  helix_angle = 20 deg  stiffness = 3e8 N/m }}
model h {{ reference = p  speed = {rpm} }}
"#
        )
    };
    let axial = 20f64.to_radians().cos() * 20f64.to_radians().sin();
    for (hand, rpm, sign) in [
        ("right", "1000 rpm", -1.0),
        ("right", "-1000 rpm", 1.0),
        ("left", "1000 rpm", 1.0),
        ("left", "-1000 rpm", -1.0),
    ] {
        let g = graph(&text(hand, rpm));
        let n = g.meshes[0].line_of_action.unwrap_or_default();
        assert!(
            (n[2] - sign * axial).abs() < 1e-9,
            "{hand} hand at {rpm}: {n:?}"
        );
    }
}

/// A 90-degree bevel pair with the apex at the origin: pinion (20 teeth, m 2 mm, pitch radius
/// 20 mm) on axis +z at z = 40 mm, gear (40 teeth, pitch radius 40 mm) on axis +x at x = 20 mm,
/// so that both pitch circles pass through the pitch point (20, 0, 40) mm, the cone distance is
/// sqrt(20^2 + 40^2) mm and the pinion's pitch cone angle is atan(20/40) = 26.565 deg. Each axis
/// points from the apex to the back of its gear. `spiral` is the spiral angle (0: straight bevel).
fn bevel_pair(spiral_deg: f64, pinion_hand: &str, speed_rpm: f64) -> ElementGraph {
    let (kind, hands, spiral) = if spiral_deg == 0.0 {
        ("bevel", String::new(), String::new())
    } else {
        let other = if pinion_hand == "right" {
            "left"
        } else {
            "right"
        };
        (
            "spiral_bevel",
            format!("hand = {pinion_hand}|hand = {other}"),
            format!("spiral_angle = {spiral_deg} deg"),
        )
    };
    let (ph, gh) = hands.split_once('|').unwrap_or(("", ""));
    let src = format!(
        r#"
material steel {{ E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }}
node np {{ position = [0 mm, 0 mm, 40 mm]  axis = z }}
node ng {{ position = [20 mm, 0 mm, 0 mm]  axis = x }}
gear p {{ at = np  kind = {kind}  {ph}  teeth = 20  module = 2 mm  face_width = 8 mm  material = steel }}
gear w {{ at = ng  kind = {kind}  {gh}  teeth = 40  module = 2 mm  face_width = 8 mm  material = steel }}
mesh m {{ pinion = p  gear = w  pressure_angle = 20 deg  {spiral}  shaft_angle = 90 deg  stiffness = 3e8 N/m }}
bearing bp {{ at = np  kx = 1e8 N/m  ky = 1e8 N/m  kz = 1e8 N/m  krx = 1e5 N*m/rad  kry = 1e5 N*m/rad }}
bearing bg {{ at = ng  kx = 1e8 N/m  ky = 1e8 N/m  kz = 1e8 N/m  krx = 1e5 N*m/rad  kry = 1e5 N*m/rad }}
model bevel {{ reference = p  speed = {speed_rpm} rpm }}
"#
    );
    graph(&src)
}

type V3 = nalgebra::Vector3<f64>;

/// Tangential, axial and radial components of the tooth force on the driving pinion, per unit
/// normal force, from the mesh's line of action `n` (the force of the pinion on the gear):
/// `W_t` along the pinion's pitch-point velocity (the load it transmits), `W_a` on the pinion
/// along its axis, positive away from the cone apex, `W_r` on the pinion, positive when it
/// separates the pinion from the gear. Also the gear's thrust (positive away from the apex).
fn bevel_force_components(g: &ElementGraph, speed_rpm: f64) -> (f64, f64, f64, f64) {
    let m = &g.meshes[0];
    let n = V3::from(m.line_of_action.unwrap());
    let c = V3::from(m.contact.unwrap());
    let (op, og) = (
        V3::from(g.nodes[m.nodes[0]].position),
        V3::from(g.nodes[m.nodes[1]].position),
    );
    let apex = V3::zeros();
    let ea = (op - apex).normalize();
    let er = {
        let r = c - op;
        (r - ea * ea.dot(&r)).normalize()
    };
    let spin = (m.pinion_speed_ratio * speed_rpm).signum();
    let v = ea.cross(&er) * spin;
    let eg = (og - apex).normalize();
    // Force on the pinion is -n; on the gear +n.
    (n.dot(&v), -n.dot(&ea), n.dot(&er), n.dot(&eg))
}

#[test]
fn straight_bevel_forces_match_the_textbook_components() {
    // Straight bevel, 20 deg pressure angle, pinion cone angle delta_1 = atan(20/40):
    // W_r = W_t tan(alpha) cos(delta_1), W_a = W_t tan(alpha) sin(delta_1) on the pinion
    // (Shigley's Mechanical Engineering Design, 10th ed., Sec. 13-15, Eq. 13-38), the pinion
    // thrust pointing away from the apex for either sense of rotation. With 90-degree shafts
    // the gear thrust equals the pinion's separating force.
    let alpha = 20f64.to_radians();
    let delta = (20.0f64 / 40.0).atan();
    for speed in [1000.0, -1000.0] {
        let g = bevel_pair(0.0, "", speed);
        let m = &g.meshes[0];
        let n = m.line_of_action.unwrap();
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{n:?}");
        let c = m.contact.unwrap();
        for (got, want) in c.iter().zip([0.020, 0.0, 0.040]) {
            assert!((got - want).abs() < 1e-12, "contact {c:?}");
        }
        let (wt, wa, wr, wg) = bevel_force_components(&g, speed);
        assert!((wt - alpha.cos()).abs() < 1e-12, "W_t {wt}");
        assert!(
            (wa / wt - alpha.tan() * delta.sin()).abs() < 1e-12,
            "W_a/W_t {}",
            wa / wt
        );
        assert!(
            (wr / wt - alpha.tan() * delta.cos()).abs() < 1e-12,
            "W_r/W_t {}",
            wr / wt
        );
        assert!(
            (wg - wr).abs() < 1e-12,
            "gear thrust {wg} vs pinion radial {wr}"
        );
    }
}

#[test]
fn spiral_bevel_forces_match_the_gleason_components() {
    // Spiral bevel pinion driving, normal pressure angle alpha_n = 20 deg, spiral angle
    // beta = 35 deg, pitch cone angle delta_1 = atan(20/40). Force components on the pinion
    // (Gleason's formulas, as in Dudley's Handbook of Practical Gear Design, Ch. 3, AGMA 2005,
    // and Machinery's Handbook, "Bevel gearing: thrust"):
    //   W_a = W_t / cos(beta) (tan(alpha_n) sin(delta) +- sin(beta) cos(delta)),
    //   W_r = W_t / cos(beta) (tan(alpha_n) cos(delta) -+ sin(beta) sin(delta)),
    // W_a positive away from the apex, W_r positive separating, W_t the transmitted tangential
    // load = W_n cos(alpha_n) cos(beta). Upper signs for a driving pinion with a left-hand
    // spiral turning clockwise or a right-hand spiral turning counterclockwise, rotation viewed
    // from the back of the pinion toward its apex (the automotive rule: a left-hand pinion
    // driving clockwise thrusts out of mesh). Hand as AGMA defines it (outer half of the tooth
    // inclined clockwise from the axial plane, viewed at the face, is right hand). Here the
    // pinion axis +z points from the apex to its back, so a positive speed is
    // counterclockwise viewed from the back. Reversing both hand and rotation keeps the signs.
    let (alpha, beta) = (20f64.to_radians(), 35f64.to_radians());
    let delta = (20.0f64 / 40.0).atan();
    for (hand, speed, upper) in [
        ("right", 1000.0, true),
        ("left", -1000.0, true),
        ("right", -1000.0, false),
        ("left", 1000.0, false),
    ] {
        let g = bevel_pair(35.0, hand, speed);
        let n = g.meshes[0].line_of_action.unwrap();
        let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{n:?}");
        let (wt, wa, wr, wg) = bevel_force_components(&g, speed);
        let pm = if upper { 1.0 } else { -1.0 };
        let want_a = (alpha.tan() * delta.sin() + pm * beta.sin() * delta.cos()) / beta.cos();
        let want_r = (alpha.tan() * delta.cos() - pm * beta.sin() * delta.sin()) / beta.cos();
        let case = format!("{hand} hand, {speed} rpm");
        assert!(
            (wt - alpha.cos() * beta.cos()).abs() < 1e-12,
            "{case}: W_t {wt}"
        );
        assert!(
            (wa / wt - want_a).abs() < 1e-12,
            "{case}: W_a/W_t {} vs {want_a}",
            wa / wt
        );
        assert!(
            (wr / wt - want_r).abs() < 1e-12,
            "{case}: W_r/W_t {} vs {want_r}",
            wr / wt
        );
        // 90-degree shafts: the gear's thrust is the pinion's separating force.
        assert!((wg - wr).abs() < 1e-12, "{case}: gear thrust {wg} vs {wr}");
        // At these angles the upper signs thrust the pinion out of mesh (away from the apex)
        // and the lower ones pull it in.
        assert_eq!(wa > 0.0, upper, "{case}: W_a {wa}");
    }
    // beta -> 0 recovers the straight bevel.
    let (s, b) = (
        bevel_force_components(&bevel_pair(1e-9, "right", 1000.0), 1000.0),
        bevel_force_components(&bevel_pair(0.0, "", 1000.0), 1000.0),
    );
    for (x, y) in [(s.0, b.0), (s.1, b.1), (s.2, b.2)] {
        assert!((x - y).abs() < 1e-9, "{s:?} vs {b:?}");
    }
}

/// `H . q` for a motion of the two mesh nodes given as (translation, rotation) per node.
fn mesh_deflection(m: &MeshElement, q: [(V3, V3); 2]) -> f64 {
    (0..2)
        .map(|a| {
            (0..3)
                .map(|i| m.h[6 * a + i] * q[a].0[i] + m.h[6 * a + 3 + i] * q[a].1[i])
                .sum::<f64>()
        })
        .sum()
}

#[test]
fn bevel_coupling_vector_vanishes_for_rigid_and_kinematic_motion() {
    // H must give no deflection for (a) the kinematic motion of the pair, the pinion turning
    // about its axis and the gear about its own with the checker's speed ratio (pitch cones
    // roll: equal pitch-point velocities), and (b) any rigid motion of both bodies together
    // (translation u, rotation w about the origin: u_i = w x p_i, theta_i = w). A unit
    // rotation of the pinion alone deflects the mesh by its arm, r_1 cos(alpha_n) cos(beta)
    // times the spin sign (the lever arm of the normal force about the axis).
    for (spiral, hand, speed) in [
        (0.0, "", 1000.0),
        (35.0, "right", 1000.0),
        (35.0, "left", 1000.0),
        (35.0, "right", -1000.0),
    ] {
        let g = bevel_pair(spiral, hand, speed);
        let m = &g.meshes[0];
        let (ap, ag) = (
            V3::from(g.nodes[m.nodes[0]].axis),
            V3::from(g.nodes[m.nodes[1]].axis),
        );
        assert!((m.ratio + 0.5).abs() < 1e-12, "ratio {}", m.ratio);
        let kin = mesh_deflection(m, [(V3::zeros(), ap), (V3::zeros(), ag * m.ratio)]);
        assert!(kin.abs() < 1e-14, "kinematic deflection {kin}");
        let (u, w) = (V3::new(0.3, -0.2, 0.7), V3::new(-0.4, 0.9, 0.25));
        let p = |i: usize| V3::from(g.nodes[m.nodes[i]].position);
        let rigid = mesh_deflection(m, [(u + w.cross(&p(0)), w), (u + w.cross(&p(1)), w)]);
        assert!(rigid.abs() < 1e-14, "rigid deflection {rigid}");
        let arm = mesh_deflection(m, [(V3::zeros(), ap), (V3::zeros(), V3::zeros())]);
        let (a, b) = (20f64.to_radians(), spiral.to_radians());
        let want = 0.020 * a.cos() * b.cos() * speed.signum();
        assert!((arm - want).abs() < 1e-14, "arm {arm} vs {want}");
        assert!((m.arms[0] - want).abs() < 1e-14, "arms {:?}", m.arms);
    }
}

#[test]
fn shipped_spiral_bevel_models_have_consistent_torsional_arms() {
    // models/spiral_bevel_{pte,hte}.gear (paper 004): lumped torsional pair, force arms the
    // mean pitch radii r_i = m z_i / 2 - b / 2 sin(delta_i) given as `force_arm` (the base
    // radius in the language; the lever arm of the normal force is then r_i cos(beta_b), with
    // sin(beta_b) = sin(beta) cos(alpha_n), as for helical gears). The rigid rotation of the pair
    // with the tooth-count ratio must deflect the mesh by (almost) nothing: r_1 / r_2 =
    // sin(delta_1) / sin(delta_2) equals z_1 / z_2 only to the rounding of the paper's cone
    // angles (19.5 / 70.5 deg against atan(23/65) = 19.486 deg): 2e-4 relative.
    let (alpha, beta) = (20f64.to_radians(), 25f64.to_radians());
    let (m, b) = (3.9e-3, 37e-3);
    let r1 = m * 23.0 / 2.0 - b / 2.0 * 19.5f64.to_radians().sin();
    let r2 = m * 65.0 / 2.0 - b / 2.0 * 70.5f64.to_radians().sin();
    let cos_bb = (1.0 - (beta.sin() * alpha.cos()).powi(2)).sqrt();
    for file in ["spiral_bevel_pte.gear", "spiral_bevel_hte.gear"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("models")
            .join(file);
        let built = crate::pipeline::build_path(&path, &Default::default(), None).unwrap();
        let g = &built.system.unwrap().graph;
        let me = &g.meshes[0];
        assert_eq!(me.kind, crate::gear_kind::PairKind::SpiralBevel);
        assert!(me.line_of_action.is_none());
        assert!(
            (me.ratio + 23.0 / 65.0).abs() < 1e-12,
            "{file}: ratio {}",
            me.ratio
        );
        assert!(
            (me.arms[0] - r1 * cos_bb).abs() < 1e-12,
            "{file}: {:?}",
            me.arms
        );
        assert!(
            (me.arms[1] - r2 * cos_bb).abs() < 1e-12,
            "{file}: {:?}",
            me.arms
        );
        let kin = me.arms[0] + me.arms[1] * me.ratio;
        assert!(
            kin.abs() < 2e-4 * me.arms[0],
            "{file}: kinematic deflection {kin}"
        );
        assert_eq!(me.h[5], me.arms[0]);
        assert_eq!(me.h[11], me.arms[1]);
    }
}

#[test]
fn node_without_position_is_the_node_at_the_origin() {
    // A sun at the origin with three planets around it, lateral DOFs kept: the sun's node
    // written with `position = [0 mm, 0 mm, 0 mm]` and without it must give the same
    // system (omitting it used to make every sun mesh torsion-only).
    let text = |sun_node: &str| {
        let mut t = format!(
            "
material steel {{ E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }}
model t {{ dofs = [x, y, rz]  reference = sun  speed = 1000 rpm  reference_frame = relative }}
{sun_node}
gear sun {{ at = s  teeth = 20  module = 2 mm  face_width = 20 mm  material = steel }}
bearing bs {{ at = s  kx = 1e8 N/m  ky = 1e8 N/m }}
"
        );
        for (i, angle) in [0, 120, 240].iter().enumerate() {
            t += &format!(
                "
node n{i} {{ position = [60 mm * cos({angle} deg), 60 mm * sin({angle} deg), 0 mm] }}
gear p{i} {{ at = n{i}  teeth = 40  module = 2 mm  face_width = 20 mm  material = steel }}
bearing b{i} {{ at = n{i}  kx = 1e8 N/m  ky = 1e8 N/m }}
mesh m{i} {{ pinion = sun  gear = p{i}  stiffness = 3e8 N/m }}
"
            );
        }
        t
    };
    let system = |sun_node: &str| {
        let g = graph(&text(sun_node));
        assert!(g.meshes.iter().all(|m| m.line_of_action.is_some()));
        match crate::assemble::assemble(&g, None) {
            Ok(s) => s.snapshot(),
            Err(d) => panic!("{d:?}"),
        }
    };
    assert_eq!(
        system("node s { }"),
        system("node s { position = [0 mm, 0 mm, 0 mm] }")
    );
}

#[test]
fn fallback_defaults_are_the_numbers_the_checker_fills_in() {
    // Lowering falls back on `schema::defaults` where a property is missing; the checker
    // fills the schema's default text in. Both come from one literal each, so a mesh that
    // gives none of them must hold exactly the fallback numbers.
    use crate::schema::defaults;
    let model = crate::compile(
        "
        node n1 { position = [0 mm, 0 mm, 0 mm] }
        node n2 { position = [90 mm, 0 mm, 0 mm] }
        gear g1 { at = n1 teeth = 20 module = 3 mm face_width = 30 mm mass = 1 kg polar_inertia = 1e-3 kg*m^2 }
        gear g2 { at = n2 teeth = 40 module = 3 mm face_width = 30 mm mass = 2 kg polar_inertia = 4e-3 kg*m^2 }
        mesh m { pinion = g1 gear = g2 stiffness = iso6336() }
        shaft s { material = steel section = solid(d = 20 mm) stations = [a = 0 mm, b = 100 mm] }
        material steel { E = 206 GPa nu = 0.3 rho = 7850 kg/m^3 }
        ",
    )
    .map_err(|d| d.iter().map(|d| d.message.clone()).collect::<Vec<_>>())
    .expect("checks");
    let close = |got: Option<f64>, want: f64| {
        let got = got.expect("the checker filled the default in");
        assert!((got - want).abs() <= 1e-15 * want.abs(), "{got} vs {want}");
    };
    let mesh = &model.items["m"];
    close(
        mesh.si("pressure_angle"),
        defaults::PRESSURE_ANGLE_DEG.to_radians(),
    );
    close(
        mesh.si("shaft_angle"),
        defaults::SHAFT_ANGLE_DEG.to_radians(),
    );
    let Some(crate::model::Value::Call { args, .. }) = mesh.get("stiffness").map(|c| &c.value)
    else {
        panic!("iso6336() is a call");
    };
    close(args.get("c_m").and_then(|c| c.si()), defaults::ISO_C_M);
    close(args.get("c_r").and_then(|c| c.si()), defaults::ISO_C_R);
    let gear = &model.items["g1"];
    close(gear.si("addendum"), defaults::ADDENDUM);
    close(gear.si("dedendum"), defaults::DEDENDUM);
    close(gear.si("profile_shift"), defaults::PROFILE_SHIFT);
    let shaft = &model.items["s"];
    close(
        shaft.si("elements_per_segment"),
        defaults::ELEMENTS_PER_SEGMENT as f64,
    );
    assert_eq!(
        model.gears["g1"].kind,
        crate::gear_kind::GearKind::default()
    );
}
