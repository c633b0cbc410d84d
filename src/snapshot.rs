//! `gear snapshot`: a stable, reviewable text of a compiled system, and its check against a
//! stored copy.
//!
//! The text names what a reviewer wants to see change: the DOF map, the elements with the
//! items they come from, the mesh table, the checker's derived values, the loads, M, C, G and
//! K summarised (size, non-zeros, Frobenius norm, largest entry, a content hash) and the
//! lowest undamped frequencies. Every number is printed to a fixed count of significant
//! digits, and the hashes are taken over those printed digits, not over the raw bits, so
//! that two platforms whose last bits differ print the same snapshot.
//!
//! [`System::snapshot`](crate::assemble::System::snapshot) is the other, longer form: every
//! matrix entry, for small systems and insta snapshots in Rust.

use std::fmt::Write;

use sha2::{Digest, Sha256};

use crate::assemble::System;
use crate::lower::DOF_NAMES;
use crate::model::Model;
use crate::render::significant;
use crate::solve::modes::{modes, ModesOptions};

/// Significant digits of every number in the snapshot (and in the hashed matrix entries).
/// Six are well above what a model change moves and well below the round-off of the
/// eigensolver and of `sin`/`cos` on another platform.
pub(crate) const DIGITS: usize = 6;
/// Matrix entries below this fraction of the matrix's largest one are taken as zero (the
/// round-off of a rotation by 90 degrees is `1e-16` of the entry it moves).
const NEGLIGIBLE: f64 = 1e-9;
/// Flexible modes listed.
const FREQUENCIES: usize = 10;
/// The first line of every snapshot: the format's version, so that a stored snapshot of
/// another format reads as a change, never as a silent pass.
pub(crate) const HEADER: &str = "gear snapshot 1";

fn num(v: f64) -> String {
    significant(v, DIGITS)
}

/// A 16-hex-digit content hash (the first 64 bits of SHA-256) of `text`.
fn hash(text: &str) -> String {
    let d = Sha256::digest(text.as_bytes());
    d.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// The snapshot text of `sys` compiled from `model`.
pub(crate) fn snapshot(model: &Model, sys: &System) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{HEADER}");
    let g = &sys.graph;
    let _ = writeln!(s, "model {}", g.title.as_deref().unwrap_or("(no title)"));
    let _ = writeln!(
        s,
        "reference {} at {} rpm",
        g.reference.as_deref().unwrap_or("(none)"),
        num(sys.speed * 60.0 / (2.0 * std::f64::consts::PI))
    );
    dof_map(&mut s, sys);
    elements(&mut s, sys);
    meshes(&mut s, sys);
    derived(&mut s, model);
    loads(&mut s, sys);
    matrices(&mut s, sys);
    frequencies(&mut s, sys);
    let _ = writeln!(s, "snapshot hash {}", hash(&s));
    s
}

fn dof_map(s: &mut String, sys: &System) {
    let g = &sys.graph;
    let kept: Vec<&str> = g.dofs.kept.iter().map(|&d| DOF_NAMES[d]).collect();
    let _ = writeln!(
        s,
        "\ndofs {} ({} nodes x {}: {})",
        sys.n(),
        g.nodes.len(),
        kept.len(),
        kept.join(" ")
    );
    for (i, n) in g.nodes.iter().enumerate() {
        let p: Vec<String> = n.position.iter().map(|v| num(v * 1e3)).collect();
        let first = i * kept.len();
        let _ = writeln!(
            s,
            "  {first:>4}  {:<28} owner {:<24} at [{}] mm  speed ratio {}",
            n.name,
            n.owner,
            p.join(", "),
            num(n.speed_ratio)
        );
    }
}

fn elements(s: &mut String, sys: &System) {
    let g = &sys.graph;
    let _ = writeln!(s, "\nelements {}", g.elements.len());
    for e in &g.elements {
        let nodes: Vec<&str> = e.nodes.iter().map(|&i| g.nodes[i].name.as_str()).collect();
        let _ = writeln!(
            s,
            "  {:<9} {:<28} from {:<24} nodes {}",
            e.kind.name(),
            e.name,
            e.source,
            nodes.join(", ")
        );
    }
}

fn meshes(s: &mut String, sys: &System) {
    let g = &sys.graph;
    let _ = writeln!(s, "\nmeshes {}", g.meshes.len());
    for m in &g.meshes {
        let eps = m.contact_ratio.map(num).unwrap_or_else(|| "unknown".into());
        let _ = writeln!(
            s,
            "  {} {} {} -> {}  teeth {}:{}  ratio {}  k_mean {} N/m  damping {} N*s/m  \
             half backlash {} um  contact ratio {}",
            m.name,
            m.kind,
            m.pinion,
            m.gear,
            m.teeth[0],
            m.teeth[1],
            num(m.ratio),
            num(m.k_mean),
            num(m.damping),
            num(m.half_backlash * 1e6),
            eps
        );
    }
}

fn derived(s: &mut String, model: &Model) {
    let _ = writeln!(s, "\nderived values {}", model.derivations.len());
    for d in &model.derivations {
        let _ = writeln!(s, "  {}.{} = {}", d.item, d.quantity, d.value);
    }
}

fn loads(s: &mut String, sys: &System) {
    let nonzero: Vec<(usize, f64)> = sys
        .f
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, v)| (i, *v))
        .collect();
    let _ = writeln!(s, "\nloads {}", nonzero.len());
    for (i, v) in nonzero {
        let _ = writeln!(s, "  {} {}", sys.dof_label(i), num(v));
    }
}

/// One matrix's summary line: size, non-zeros, Frobenius norm, largest entry and the hash of
/// its entries as printed (`row col value` at [`DIGITS`], entries below [`NEGLIGIBLE`] of the
/// largest left out).
fn matrix_line(name: &str, m: faer::MatRef<'_, f64>, unit: &str) -> String {
    let (rows, cols) = (m.nrows(), m.ncols());
    let mut max = 0.0f64;
    let mut sum2 = 0.0f64;
    for j in 0..cols {
        for i in 0..rows {
            let v = m[(i, j)];
            max = max.max(v.abs());
            sum2 += v * v;
        }
    }
    let mut entries = String::new();
    let mut nonzero = 0usize;
    for i in 0..rows {
        for j in 0..cols {
            let v = m[(i, j)];
            if v != 0.0 && v.abs() > NEGLIGIBLE * max {
                nonzero += 1;
                let _ = writeln!(entries, "{i} {j} {}", num(v));
            }
        }
    }
    format!(
        "  {name} {rows}x{cols}  non-zeros {nonzero}  norm {} {unit}  largest {} {unit}  hash {}",
        num(sum2.sqrt()),
        num(max),
        hash(&entries)
    )
}

fn matrices(s: &mut String, sys: &System) {
    let _ = writeln!(
        s,
        "\nmatrices (Frobenius norm; hash of the entries to {DIGITS} digits)"
    );
    let g = sys.g();
    for (name, m, unit) in [
        ("M", sys.m.as_ref(), "SI"),
        ("C", sys.c.as_ref(), "SI"),
        ("G", g.as_ref(), "SI"),
        ("K", sys.k.as_ref(), "SI"),
    ] {
        let _ = writeln!(s, "{}", matrix_line(name, m, unit));
    }
}

fn frequencies(s: &mut String, sys: &System) {
    let opts = ModesOptions {
        count: Some(FREQUENCIES),
        undamped: true,
    };
    match modes(sys, &opts) {
        Ok(r) => {
            let rigid = r.modes.iter().filter(|m| m.rigid_body).count();
            let _ = writeln!(
                s,
                "\nlowest undamped frequencies ({rigid} rigid-body mode{})",
                if rigid == 1 { "" } else { "s" }
            );
            for m in r.modes.iter().filter(|m| !m.rigid_body) {
                let _ = writeln!(s, "  {:>3}  {} Hz", m.index, num(m.frequency_hz));
            }
        }
        Err(e) => {
            let _ = writeln!(s, "\nlowest undamped frequencies: not found ({e})");
        }
    }
}

/// The outcome of comparing a fresh snapshot with a stored one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Check {
    Unchanged,
    /// A unified line diff, stored (`-`) against fresh (`+`), with three lines of context.
    Changed(String),
}

/// Compare `fresh` with `stored` (the file named `stored_name`), line by line.
pub(crate) fn check(stored: &str, fresh: &str, stored_name: &str) -> Check {
    if stored == fresh {
        return Check::Unchanged;
    }
    let diff = similar::TextDiff::from_lines(stored, fresh);
    let text = diff
        .unified_diff()
        .context_radius(3)
        .header(stored_name, "compiled now")
        .to_string();
    Check::Changed(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::Compiled;

    fn compiled(text: &str) -> Compiled {
        match Compiled::from_source("t.gear", text, &crate::Options::default()) {
            Ok(c) => c,
            Err(f) => panic!("{:?}", f.diagnostics),
        }
    }

    const PAIR: &str = "
node a { }
node b { }
gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
mesh m { pinion = p  gear = w  stiffness = 3e8 N/m }
model pair { title = \"torsional pair\"  dofs = torsional  reference = p  speed = 1000 rpm }
";

    #[test]
    fn pair_snapshot_lists_the_mesh_mode_from_its_closed_form() {
        let c = compiled(PAIR);
        let text = snapshot(&c.model, &c.system);
        // omega^2 = k (r_b1^2 / J_1 + r_b2^2 / J_2), r_b = r cos 20 deg: the one mesh mode
        // of a free torsional pair (closed form).
        let (rb1, rb2) = (
            0.020 * 20f64.to_radians().cos(),
            0.040 * 20f64.to_radians().cos(),
        );
        let f =
            (3e8 * (rb1 * rb1 / 1e-4 + rb2 * rb2 / 1.6e-3)).sqrt() / (2.0 * std::f64::consts::PI);
        let line = format!("    2  {} Hz", num(f));
        assert!(text.contains(&line), "{line}\n{text}");
        assert!(text.contains("(1 rigid-body mode)"), "{text}");
        assert!(
            text.starts_with("gear snapshot 1\nmodel torsional pair\n"),
            "{text}"
        );
        assert!(text.contains("  M 2x2  non-zeros 2  norm "), "{text}");
        assert!(text.contains("m spur p -> w  teeth 20:40"), "{text}");
    }

    #[test]
    fn same_model_same_text_and_a_change_shows_in_the_diff() {
        let a = compiled(PAIR);
        let first = snapshot(&a.model, &a.system);
        let again = compiled(PAIR);
        assert_eq!(first, snapshot(&again.model, &again.system));
        assert_eq!(check(&first, &first, "pair.snap"), Check::Unchanged);
        let stiffer = compiled(&PAIR.replace("3e8 N/m", "4e8 N/m"));
        let changed = snapshot(&stiffer.model, &stiffer.system);
        match check(&first, &changed, "pair.snap") {
            Check::Changed(d) => {
                assert!(d.contains("--- pair.snap"), "{d}");
                assert!(d.contains("-  m spur p -> w"), "{d}");
                assert!(d.contains("+  m spur p -> w"), "{d}");
                assert!(d.contains("k_mean 4e8 N/m"), "{d}");
            }
            Check::Unchanged => panic!("a stiffer mesh must change the snapshot"),
        }
    }

    #[test]
    fn the_hash_is_of_the_printed_digits() {
        // Two matrices that differ below the sixth digit print and hash the same.
        let a = faer::Mat::<f64>::from_fn(2, 2, |i, j| 1.0 + (i + 2 * j) as f64);
        let b = faer::Mat::<f64>::from_fn(2, 2, |i, j| (1.0 + (i + 2 * j) as f64) * (1.0 + 1e-12));
        assert_eq!(
            matrix_line("K", a.as_ref(), "SI"),
            matrix_line("K", b.as_ref(), "SI")
        );
        let c = faer::Mat::<f64>::from_fn(2, 2, |i, j| (1.0 + (i + 2 * j) as f64) * (1.0 + 1e-4));
        assert_ne!(
            matrix_line("K", a.as_ref(), "SI"),
            matrix_line("K", c.as_ref(), "SI")
        );
    }
}
