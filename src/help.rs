//! The examples that end every command's `--help` (clap's `after_help`), each on a shipped
//! model and short enough to try at once. `tests/cli_help.rs` runs every one of them.

/// The examples of `gear --help`.
pub(crate) const TOP: &str = "\
Examples:
  gear check models/split_torque_face_gear.gear --explain
  gear modes models/split_torque_face_gear.gear --count 12
  gear campbell models/ross_rotor.gear --from 0rpm --to 10000rpm --steps 21 --plot campbell.svg

Every command's --help ends with examples; `gear man` prints the manual page.";

pub(crate) const CHECK: &str = "\
Examples:
  gear check models/kahraman_spur.gear
  gear check models/split_torque_face_gear.gear --explain
  gear check models/helical_pair.gear --explain --format json";

pub(crate) const FMT: &str = "\
Examples:
  gear fmt --check models/kahraman_spur.gear
  gear fmt --check models/split_torque_face_gear.gear models/ross_rotor.gear";

pub(crate) const BUILD: &str = "\
Examples:
  gear build models/ross_rotor.gear
  gear build models/kahraman_spur.gear --emit dot
  gear build models/ross_rotor.gear --emit mtx --out ross_matrices";

pub(crate) const STATIC: &str = "\
Examples:
  gear static models/split_torque_face_gear.gear
  gear static models/star_gearbox_lateral.gear --json
  gear static models/kahraman_spur.gear --set T=200N*m";

pub(crate) const MODES: &str = "\
Examples:
  gear modes models/split_torque_face_gear.gear --count 12
  gear modes models/ross_rotor.gear --speed 5000rpm --json
  gear modes models/helical_pair.gear --undamped";

pub(crate) const CAMPBELL: &str = "\
Examples:
  gear campbell models/ross_rotor.gear --from 0rpm --to 10000rpm --steps 21 --plot campbell.svg
  gear campbell models/ross_rotor.gear --from 0Hz --to 150Hz --steps 11 --plot campbell.png
  gear campbell models/kahraman_spur.gear --from 0rpm --to 6000rpm --steps 7 --csv campbell.csv";

pub(crate) const SIMULATE: &str = "\
Examples:
  gear simulate models/kahraman_spur.gear --speed 3000rpm --cycles 60 --keep 20 --out sim
  gear simulate models/kahraman_spur.gear --speed 3000rpm --cycles 40 --keep 10 --json
  gear simulate models/spiral_bevel_pte.gear --cycles 40 --keep 10 --out bevel --format png";

pub(crate) const SWEEP: &str = "\
Examples:
  gear sweep models/kahraman_spur.gear --param speed --from 2000rpm --to 4000rpm --steps 5 --cycles 40 --discard 30
  gear sweep models/kahraman_spur.gear --param backlash_total --from 0.05mm --to 0.2mm --steps 4 --cycles 40 --discard 30
  gear sweep models/kahraman_spur.gear --param frequency_ratio --from 0.5 --to 1.5 --steps 3 --cycles 40 --discard 30 --out sweep";

pub(crate) const RUN: &str = "\
Examples:
  gear run models/star_gearbox_lateral.gear --out star
  gear run models/star_gearbox_lateral.gear --json";

pub(crate) const DIFF: &str = "\
Examples:
  gear diff models/spiral_bevel_pte.gear models/spiral_bevel_hte.gear
  gear diff models/kahraman_spur.gear models/kahraman_spur.gear --json

Exit 0 when the models are the same, 1 when they differ, 2 on trouble.";

pub(crate) const SNAPSHOT: &str = "\
Examples:
  gear snapshot models/kahraman_spur.gear
  gear snapshot models/kahraman_spur.gear --check kahraman_spur.snap --update
  gear snapshot models/kahraman_spur.gear --check kahraman_spur.snap

docs/snapshots.md shows the check in CI and the same snapshot in a Rust test with insta.";

pub(crate) const COMPLETIONS: &str = "\
Examples:
  gear completions bash > ~/.local/share/bash-completion/completions/gear
  gear completions zsh > ~/.zfunc/_gear
  gear completions fish > ~/.config/fish/completions/gear.fish";

pub(crate) const MAN: &str = "\
Examples:
  gear man > gear.1
  gear man | man -l -";
