//! Where each diagnostic of a model points: the byte span of its primary label and the
//! text under it, through the public API (`gear::check_source`).
fn main() {
    let text = "param speed = 3000 rpm // the speed\nparam b = 1 m + 2 s\nnode n { mass = b }\n";
    let out = gear::check_source(text, &gear::Options::default());
    for d in &out.diagnostics {
        for label in d.labels.iter().filter(|l| l.primary) {
            let gear::diagnostics::Span { start, end } = label.span;
            println!(
                "{} {start}..{end} {:?}: {}",
                d.code,
                &text[start..end],
                d.message
            );
        }
    }
}
