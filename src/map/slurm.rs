//! `gear map ... --slurm-script FILE`: an sbatch script that runs the map as a Slurm job
//! array of N shards, and merges them in a job that waits for every shard.
//!
//! `sbatch FILE` submits the array (`#SBATCH --array=1-N`); each task runs the same
//! `gear map` command with `--shard $SLURM_ARRAY_TASK_ID/N --out OUT/shard_I`. Task 1
//! first submits the merge: the same script with the argument `merge`, as a one-task
//! array with `--dependency=afterok:$SLURM_ARRAY_JOB_ID`, which Slurm starts once every
//! task of the array has ended successfully; it runs `gear merge OUT OUT/shard_1 ...`.
//! Slurm's logs go to `OUT/slurm/`.

use std::path::PathBuf;

/// What the script runs and where.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmOptions {
    /// The `gear` binary (absolute).
    pub gear: PathBuf,
    /// The folder the command was given in: the script runs there, so that the model's
    /// path and every relative path mean what they meant.
    pub cwd: PathBuf,
    /// The arguments after `gear map`, without the flags of the script itself
    /// ([`shard_args`]).
    pub map_args: Vec<String>,
    /// The map's folder (absolute): shards in `OUT/shard_I`, the merged map in `OUT`.
    pub out: PathBuf,
    pub shards: usize,
    pub partition: Option<String>,
    pub time: Option<String>,
}

/// A word for the shell, in single quotes.
fn quoted(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:+,@%".contains(c))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The flags a shard does not take over from the command that wrote the script (each
/// takes a value): the script's own, the output folder and the shard.
const SCRIPT_FLAGS: [&str; 6] = [
    "--slurm-script",
    "--shards",
    "--partition",
    "--time",
    "--out",
    "--shard",
];

/// The arguments of `gear map` (after `map`) that every shard repeats: all but
/// [`SCRIPT_FLAGS`] with their values, `--resume` and `--json`, in both the `--flag
/// value` and the `--flag=value` form.
pub fn shard_args(args: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    let mut skip_value = false;
    for a in args {
        if std::mem::take(&mut skip_value) {
            continue;
        }
        let name = a.split('=').next().unwrap_or(a);
        if SCRIPT_FLAGS.contains(&name) {
            skip_value = !a.contains('=');
            continue;
        }
        if matches!(a.as_str(), "--resume" | "--json") {
            continue;
        }
        out.push(a.clone());
    }
    out
}

/// The sbatch script.
pub fn slurm_script(o: &SlurmOptions) -> String {
    let n = o.shards;
    let out = o.out.display().to_string();
    let mut directives = vec![
        "#SBATCH --job-name=gear-map".to_string(),
        format!("#SBATCH --array=1-{n}"),
        format!("#SBATCH --output={}/slurm/shard_%a.log", out),
    ];
    let mut merge_flags = Vec::new();
    if let Some(p) = &o.partition {
        directives.push(format!("#SBATCH --partition={p}"));
        merge_flags.push(format!("--partition={}", quoted(p)));
    }
    if let Some(t) = &o.time {
        directives.push(format!("#SBATCH --time={t}"));
        merge_flags.push(format!("--time={}", quoted(t)));
    }
    let args: Vec<String> = o.map_args.iter().map(|a| quoted(a)).collect();
    let shard_dirs: Vec<String> = (1..=n)
        .map(|i| quoted(&format!("{out}/shard_{i}")))
        .collect();
    format!(
        "#!/bin/bash
{directives}
# Written by `gear map --slurm-script`: the map in {n} shards as a job array, then one
# job that merges them once every shard has ended successfully (afterok).
#   sbatch THIS_FILE
# Shards go to OUT/shard_I, the merged map (map.json, map.csv, heat maps) to OUT,
# Slurm's logs to OUT/slurm/.
set -euo pipefail
GEAR={gear}
OUT={out_q}
cd {cwd}
if [ \"${{1:-}}\" = merge ]; then
  exec \"$GEAR\" merge \"$OUT\" {shard_dirs}
fi
if [ \"${{SLURM_ARRAY_TASK_ID:-}}\" = 1 ]; then
  # The merge: this script again, waiting for every task of this array.
  sbatch --job-name=gear-map-merge --array=1 --output=\"$OUT/slurm/merge.log\" \\
    --dependency=afterok:\"$SLURM_ARRAY_JOB_ID\" {merge_flags}\"$0\" merge
fi
exec \"$GEAR\" map {args} \\
  --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --out \"$OUT/shard_$SLURM_ARRAY_TASK_ID\"
",
        directives = directives.join("\n"),
        gear = quoted(&o.gear.display().to_string()),
        out_q = quoted(&out),
        cwd = quoted(&o.cwd.display().to_string()),
        shard_dirs = shard_dirs.join(" "),
        merge_flags = merge_flags
            .iter()
            .map(|f| format!("{f} "))
            .collect::<String>(),
        args = args.join(" "),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    /// A shard repeats the map's own flags and none of the script's, whichever form
    /// they are written in.
    #[test]
    fn shards_repeat_the_map_flags_only() {
        let a = strings(&[
            "m.gear",
            "--param",
            "speed",
            "--slurm-script",
            "x.sh",
            "--shards=4",
            "--from",
            "-1",
            "--out",
            "o",
            "--json",
            "--time",
            "1:00:00",
            "--set",
            "b=1mm",
        ]);
        assert_eq!(
            shard_args(&a),
            strings(&["m.gear", "--param", "speed", "--from", "-1", "--set", "b=1mm"])
        );
    }

    /// The script is an array of N tasks whose first submits the merge after every task.
    #[test]
    fn the_script_is_an_array_and_a_dependent_merge() {
        let s = slurm_script(&SlurmOptions {
            gear: "/bin/gear".into(),
            cwd: "/w d".into(),
            map_args: strings(&["m.gear", "--set", "n=it's"]),
            out: "/o".into(),
            shards: 3,
            partition: Some("debug".into()),
            time: None,
        });
        assert!(s.starts_with("#!/bin/bash\n#SBATCH --job-name=gear-map\n#SBATCH --array=1-3\n"));
        assert!(s.contains("#SBATCH --partition=debug\n"));
        assert!(s.contains(
            "--dependency=afterok:\"$SLURM_ARRAY_JOB_ID\" --partition=debug \"$0\" merge"
        ));
        assert!(s.contains("exec \"$GEAR\" merge \"$OUT\" /o/shard_1 /o/shard_2 /o/shard_3\n"));
        assert!(s.contains("cd '/w d'\n"));
        assert!(s.contains("map m.gear --set 'n=it'\\''s'"));
        assert!(s.contains("--shard \"$SLURM_ARRAY_TASK_ID/3\""));
    }
}
