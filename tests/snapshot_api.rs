//! The library path of docs/snapshots.md: a model compiled through the public API
//! (`gear::pipeline::Compiled`) and its `snapshot()` checked with insta, as a user's own
//! crate does. The snapshots are the review artifacts of the shipped models' compiled
//! systems; `gear snapshot FILE` prints the same text (tests/cli.rs checks that).

use std::path::Path;

fn compiled(model: &str) -> gear::pipeline::Compiled {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(model);
    match gear::pipeline::Compiled::from_path(&path, &gear::Options::default()) {
        Ok(Ok(c)) => c,
        Ok(Err(f)) => panic!("{model}: {:?}", f.diagnostics),
        Err(e) => panic!("{model}: {e}"),
    }
}

#[test]
fn kahraman_spur_compiles_to_the_reviewed_system() {
    insta::assert_snapshot!("kahraman_spur", compiled("kahraman_spur.gear").snapshot());
}

#[test]
fn ross_rotor_compiles_to_the_reviewed_system() {
    insta::assert_snapshot!("ross_rotor", compiled("ross_rotor.gear").snapshot());
}

#[test]
fn the_snapshot_is_the_same_on_every_compile() {
    let a = compiled("split_torque_face_gear.gear").snapshot();
    let b = compiled("split_torque_face_gear.gear").snapshot();
    assert_eq!(a, b);
}
