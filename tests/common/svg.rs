//! Reading the SVG figures `gear` writes, for the figure tests (tests/figures.rs,
//! tests/eigen_trust.rs): attributes, numbers, elements with their text, polyline points.

/// Attribute `name` of an SVG element's text `el`.
pub fn attr<'a>(el: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let at = el.find(&key)? + key.len();
    el[at..].split('"').next()
}

/// Attribute `name` as a number (NaN when absent or not a number).
pub fn num(el: &str, name: &str) -> f64 {
    attr(el, name)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

/// The elements `<tag .../>` or `<tag ...>text</tag>` of an SVG document, with their text.
pub fn elements<'a>(svg: &'a str, tag: &str) -> Vec<(&'a str, &'a str)> {
    let open = format!("<{tag} ");
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(at) = rest.find(&open) {
        rest = &rest[at..];
        let end = rest.find('>').unwrap_or(rest.len());
        let el = &rest[..end];
        let text = if el.ends_with('/') {
            ""
        } else {
            let close = format!("</{tag}>");
            rest[end + 1..].split(close.as_str()).next().unwrap_or("")
        };
        out.push((el, text.trim()));
        rest = &rest[end..];
    }
    out
}

/// The points of a polyline.
pub fn points(el: &str) -> Vec<(f64, f64)> {
    attr(el, "points")
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|xy| {
            let (x, y) = xy.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}
