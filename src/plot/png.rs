//! PNG output: the SVG figures rasterised with resvg (pure Rust), for people who paste
//! figures into documents. Text is set in a sans-serif face of the system's fonts (DejaVu
//! Sans, Liberation Sans, Arial or Helvetica, the first found); the SVG stays the exact
//! record, the PNG is its picture at [`PNG_SCALE`] times the figure's size.

use std::path::{Path, PathBuf};

use resvg::{tiny_skia, usvg};

/// Pixels per figure pixel: 2 gives 1440 x 960 for the 720 x 480 figures, sharp when a
/// report prints the figure at column width.
pub const PNG_SCALE: f32 = 2.0;

/// The sans-serif families tried in order for the figures' `sans-serif` text.
const SANS: [&str; 4] = ["DejaVu Sans", "Liberation Sans", "Arial", "Helvetica"];

fn options() -> usvg::Options<'static> {
    let mut opt = usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_system_fonts();
    let families: Vec<String> = db
        .faces()
        .flat_map(|f| f.families.iter().map(|(name, _)| name.clone()))
        .collect();
    let chosen = SANS
        .iter()
        .find(|want| families.iter().any(|f| f == *want))
        .map(|s| s.to_string())
        .or_else(|| families.first().cloned());
    if let Some(family) = chosen {
        db.set_sans_serif_family(family);
    }
    opt
}

/// The PNG bytes of an SVG document, at [`PNG_SCALE`] times its size.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, String> {
    let opt = options();
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| format!("cannot read the SVG: {e}"))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * PNG_SCALE).ceil() as u32,
        (size.height() * PNG_SCALE).ceil() as u32,
    );
    let mut pixmap =
        tiny_skia::Pixmap::new(w, h).ok_or_else(|| format!("cannot make a {w} x {h} picture"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("cannot encode the PNG: {e}"))
}

/// The SVG files under `dir` (recursively), sorted.
fn svg_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    entries.sort();
    for p in entries {
        if p.is_dir() {
            svg_files(&p, out)?;
        } else if p.extension().is_some_and(|e| e == "svg") {
            out.push(p);
        }
    }
    Ok(())
}

/// Writes a PNG beside every SVG figure under `dir` (`rms.svg` -> `rms.png`), each file
/// atomically; the number written.
pub fn png_beside_svgs(dir: &Path) -> std::io::Result<usize> {
    let mut files = Vec::new();
    svg_files(dir, &mut files)?;
    for svg_path in &files {
        let svg = std::fs::read_to_string(svg_path)?;
        let png = svg_to_png(&svg)
            .map_err(|e| std::io::Error::other(format!("{}: {e}", svg_path.display())))?;
        crate::post::write_atomic(&svg_path.with_extension("png"), &png)?;
    }
    Ok(files.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_becomes_a_png_of_twice_its_size() {
        let fig = crate::plot::Figure::new("t", "x (s)", "y (µm)");
        let tr = crate::plot::Trace {
            name: "a".into(),
            t: vec![0.0, 1.0, 2.0],
            y: vec![0.0, 1.0, 0.5],
        };
        let svg = match crate::plot::time_history(&fig, &[tr]) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let png = match svg_to_png(&svg) {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        };
        // The PNG signature, then the IHDR chunk: width and height, big-endian.
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let w = u32::from_be_bytes([png[16], png[17], png[18], png[19]]);
        let h = u32::from_be_bytes([png[20], png[21], png[22], png[23]]);
        assert_eq!((w, h), (2 * fig.width, 2 * fig.height));
    }
}
