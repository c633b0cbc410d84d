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
  gear simulate models/spiral_bevel_pte.gear --cycles 40 --keep 10 --out bevel --format png
  gear simulate models/split_torque_face_gear.gear --cycles 20 --keep 5 --reduction craig_bampton:20

--reduction craig_bampton:20 (or 'craig_bampton(20)', modal:N, none) integrates the
model reduced (docs/language.md, `model { reduction = ... }`) and prints on stderr how
far its frequencies are from the full model's.";

pub(crate) const SWEEP: &str = "\
Examples:
  gear sweep models/kahraman_spur.gear --param speed --from 2000rpm --to 4000rpm --steps 5 --cycles 40 --discard 30
  gear sweep models/kahraman_spur.gear --param backlash_total --from 0.05mm --to 0.2mm --steps 4 --cycles 40 --discard 30
  gear sweep models/kahraman_spur.gear --param frequency_ratio --from 0.5 --to 1.5 --steps 4 --no-continuation --cycles 40 --discard 30 --out shard1 --shard 1/2
  gear sweep models/split_torque_face_gear.gear --from 7000rpm --to 9000rpm --steps 3 --cycles 20 --discard 10 --reduction craig_bampton:20";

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

pub(crate) const MAP: &str = "\
Examples:
  gear map models/kahraman_spur.gear --param speed --from 2000rpm --to 3000rpm --steps 3 --over backlash_total --over-from 0.05mm --over-to 0.1mm --over-steps 2 --cycles 20 --discard 10 --out map
  gear map models/kahraman_spur.gear --param speed --from 2000rpm --to 3000rpm --steps 3 --over backlash_total --over-from 0.05mm --over-to 0.1mm --over-steps 2 --cycles 20 --discard 10 --out shard1 --shard 1/2
  gear map models/kahraman_spur.gear --param speed --from 500rpm --to 5000rpm --steps 400 --over backlash_total --over-from 0.05mm --over-to 0.3mm --over-steps 50 --out map --slurm-script map.sbatch --shards 16
  gear map models/split_torque_face_gear.gear --param speed --from 7000rpm --to 9000rpm --steps 2 --over backlash --over-from 0.05mm --over-to 0.07mm --over-steps 2 --cycles 10 --discard 5 --out map --reduction craig_bampton:20

docs/maps.md shows a worked example and the Slurm job array.";

pub(crate) const MERGE: &str = "\
Examples:
  gear merge map shard1 shard2
  gear merge map shard1 shard2 --json
  gear merge sweep sweep1 sweep2

shard1 and shard2 are the --out folders of `gear map ... --shard 1/2` and `--shard 2/2`;
sweep1 and sweep2 those of `gear sweep ... --shard 1/2` and `--shard 2/2` (a sweep's
shards merge into the files of the unsharded sweep).";

pub(crate) const LSP: &str = "\
Examples:
  gear lsp
  nvim models/kahraman_spur.gear   (with the nvim-lspconfig snippet of README's Editors section)
  code models/kahraman_spur.gear   (with editors/vscode installed)

An editor starts `gear lsp` and speaks the Language Server Protocol with it on stdin and
stdout; README's Editors section shows VS Code, Neovim and Helix set-ups.";

pub(crate) const CONTINUE: &str = "\
Examples:
  gear continue models/kahraman_spur.gear --param speed --from 3000rpm --to 3100rpm --max-points 5 --points-per-cycle 32 --integrator newmark
  gear continue models/kahraman_spur.gear --param speed --from 3000rpm --to 3100rpm --max-points 5 --points-per-cycle 32 --integrator newmark --out branch
  gear continue models/kahraman_spur.gear --param speed --from 3000rpm --to 3100rpm --max-points 5 --points-per-cycle 32 --integrator newmark --reduction craig_bampton:0
  gear continue models/kahraman_spur.gear --param frequency_ratio --from 0.63 --to 0.66 --max-points 30 --switch";

pub(crate) const RESPONSE: &str = "\
Examples:
  gear response models/helical_pair.gear --from 1000rpm --to 5000rpm --steps 20 --probe n1
  gear response models/helical_pair.gear --speed 3000rpm --probe n1.x --json
  gear response models/helical_pair.gear --from 1000rpm --to 5000rpm --steps 20 --out response";

pub(crate) const FIT: &str = "\
Examples:
  gear fit examples/two_mass_fit.gear
  gear fit examples/two_mass_fit.gear --json
  gear fit examples/two_mass_fit.gear --write two_mass_fitted.gear";
