//! The library path of docs/snapshots.md: a model compiled through the public API
//! (`gear::pipeline::Compiled`) and its `snapshot()` checked with insta, as a user's own
//! crate does. The snapshots are the review artifacts of the shipped models' compiled
//! systems. And the command-line path: `gear snapshot FILE` prints the same text, and
//! `--check SNAP` passes, fails with a line diff, and `--update` rewrites SNAP.

use std::path::Path;

fn compiled(model: &str) -> gear::pipeline::Compiled {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(model);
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

fn gear(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .output()
        .expect("run gear")
}

#[test]
fn gear_snapshot_prints_the_library_snapshot_and_checks_it() {
    let model = "models/kahraman_spur.gear";
    let out = gear(&["snapshot", model]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(text, compiled("kahraman_spur.gear").snapshot());

    let dir = std::env::temp_dir().join(format!("gear_snapshot_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let snap = dir.join("kahraman.snap");
    let snap_s = snap.to_str().unwrap();

    // A missing SNAP is an I/O error without --update, written with it.
    assert_eq!(
        gear(&["snapshot", model, "--check", snap_s]).status.code(),
        Some(2)
    );
    let made = gear(&["snapshot", model, "--check", snap_s, "--update"]);
    assert_eq!(made.status.code(), Some(0), "{made:?}");
    assert_eq!(std::fs::read_to_string(&snap).unwrap(), text);

    // Unchanged: exit 0, nothing printed.
    let same = gear(&["snapshot", model, "--check", snap_s]);
    assert_eq!(same.status.code(), Some(0));
    assert!(same.stdout.is_empty());

    // A stiffer mesh: exit 1 with a unified diff naming the stored file and the lines.
    let stiffer = gear(&["snapshot", model, "--check", snap_s, "--set", "k0=4e8N/m"]);
    assert_eq!(stiffer.status.code(), Some(1));
    let diff = String::from_utf8_lossy(&stiffer.stdout).into_owned();
    assert!(diff.contains(&format!("--- {snap_s}")), "{diff}");
    assert!(
        diff.lines()
            .any(|l| l.starts_with('-') && l.contains("k_mean 3.2075e8 N/m")),
        "{diff}"
    );
    assert!(
        diff.lines()
            .any(|l| l.starts_with('+') && l.contains("k_mean 4e8 N/m")),
        "{diff}"
    );
    // The stored file is untouched by --check alone; --update rewrites it.
    assert_eq!(std::fs::read_to_string(&snap).unwrap(), text);
    let updated = gear(&[
        "snapshot",
        model,
        "--check",
        snap_s,
        "--update",
        "--set",
        "k0=4e8N/m",
    ]);
    assert_eq!(updated.status.code(), Some(0));
    assert!(std::fs::read_to_string(&snap)
        .unwrap()
        .contains("k_mean 4e8 N/m"));
    let again = gear(&["snapshot", model, "--check", snap_s, "--set", "k0=4e8N/m"]);
    assert_eq!(again.status.code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gear_snapshot_of_a_model_with_errors_exits_1() {
    let dir = std::env::temp_dir().join(format!("gear_snapshot_bad_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.gear");
    std::fs::write(&bad, "node a { }\nmesh m { pinion = nothing }\n").unwrap();
    let out = gear(&["snapshot", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    assert!(!out.stderr.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
