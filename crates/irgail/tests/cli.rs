//! The command line: valid runs produce what they claim; bad input gives a clear message and a
//! non-zero exit, never a panic.
use std::process::{Command, Output};

fn irgail(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_irgail"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn fails_with(args: &[&str], needle: &str) {
    let o = irgail(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} succeeded");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: expected '{needle}' in: {err}"
    );
}

/// `--version` names the commit the binary was built from, the same string every run's metadata
/// records as `code_version`, so a binary can be matched to the results it made.
#[test]
fn version_names_the_commit_of_the_build() {
    let o = irgail(&["--version"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = String::from_utf8(o.stdout).unwrap();
    let commit = env!("IRGAIL_COMMIT");
    assert_eq!(
        line.trim(),
        format!("irgail {} ({commit})", env!("CARGO_PKG_VERSION"))
    );
    assert!(
        commit == "unknown"
            || (commit.len() == 12 && commit.chars().all(|c| c.is_ascii_hexdigit())),
        "{commit}"
    );
}

#[test]
fn replay_prints_one_json_object_per_step() {
    let dir = std::env::temp_dir().join(format!("irgail-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let state = write(
        &dir,
        "s.json",
        r#"{"qpos": [0, 1.25, 0, 0, 0, 0], "qvel": [0, 0, 0, 0, 0, 0]}"#,
    );
    let actions = write(&dir, "a.json", "[[0.1, 0.2, 0.3], [0, 0, 0], [-1, 1, 0.5]]");
    let o = irgail(&[
        "replay",
        "--robot",
        "hopper",
        "--config",
        "thigh_length=1.5",
        "--state",
        &state,
        "--actions",
        &actions,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    for l in &lines {
        assert_eq!(l["obs"].as_array().unwrap().len(), 11);
        assert!(l["reward"].as_f64().unwrap().is_finite());
        assert_eq!(l["terminated"], false);
    }
    // The state was set exactly: the torso starts at its given height 1.25 and the scaled robot's
    // healthy range (z > 0.7·1.475/1.25) still holds, so it falls without terminating at once.
    assert!((lines[0]["obs"][0].as_f64().unwrap() - 1.25).abs() < 0.05);

    let k = irgail(&[
        "replay",
        "--robot",
        "hopper",
        "--obs",
        "keypoint",
        "--state",
        &state,
        "--actions",
        &actions,
    ]);
    let first: serde_json::Value =
        serde_json::from_str(String::from_utf8(k.stdout).unwrap().lines().next().unwrap()).unwrap();
    assert_eq!(first["obs"].as_array().unwrap().len(), 24);

    let short = write(
        &dir,
        "short.json",
        r#"{"qpos": [0, 1.25], "qvel": [0, 0, 0, 0, 0, 0]}"#,
    );
    fails_with(
        &[
            "replay",
            "--robot",
            "hopper",
            "--state",
            &short,
            "--actions",
            &actions,
        ],
        "qpos has 2 entries, this robot has 6",
    );
    let bad_len = write(&dir, "bad_len.json", "[[0.1, 0.2]]");
    fails_with(
        &[
            "replay",
            "--robot",
            "hopper",
            "--state",
            &state,
            "--actions",
            &bad_len,
        ],
        "action has 2 entries",
    );
    let nan = write(&dir, "nan.json", "[[0.1, NaN, 0.0]]");
    fails_with(
        &[
            "replay",
            "--robot",
            "hopper",
            "--state",
            &state,
            "--actions",
            &nan,
        ],
        "is not a valid actions file",
    );
    fails_with(
        &[
            "replay",
            "--robot",
            "hopper",
            "--state",
            "/nonexistent/s.json",
            "--actions",
            &actions,
        ],
        "cannot read state file",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_robots_and_configurations_are_named() {
    fails_with(
        &["mjcf", "--robot", "ant"],
        "unknown robot 'ant'; valid robots: inverted_pendulum",
    );
    fails_with(
        &[
            "mjcf",
            "--robot",
            "walker2d",
            "--config",
            "thigh_length=2.5",
        ],
        "walker2d.thigh_length = 2.5 is outside the configuration space [0.5, 2]",
    );
    fails_with(
        &["mjcf", "--robot", "walker2d", "--config", "torso_length=1"],
        "has no parameter 'torso_length'; its parameters: thigh_length, shank_length",
    );
    fails_with(
        &["mjcf", "--robot", "swimmer", "--config", "head_length=big"],
        "cannot parse configuration item 'head_length=big'",
    );
    fails_with(
        &["demo", "--obs", "pixels"],
        "unknown observation mode 'pixels'",
    );
}

#[test]
fn mjcf_of_a_scaled_robot_compiles_to_what_it_says() {
    let o = irgail(&["mjcf", "--robot", "swimmer", "--config", "head_length=2"]);
    assert!(o.status.success());
    let xml = String::from_utf8(o.stdout).unwrap();
    // Head of 2 m in front of the root at x1 = 0.5: fromto 2.5 → 0.5.
    assert!(xml.contains(r#"fromto="2.5 0 0 0.5 0 0""#), "{xml}");
}

/// Bad experiment settings and targets are refused before any stage runs (nothing is written).
#[test]
fn experiment_refuses_bad_settings_and_targets_before_running() {
    let out = std::env::temp_dir().join(format!("irgail-cli-exp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.to_str().unwrap();
    let exp = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["experiment", "--budget", "smoke", "--quiet", "--out", o]
            .map(String::from)
            .to_vec();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    for (extra, needle) in [
        (
            &["--targets", "int:pole_length=4.9"][..],
            "an interpolation target must lie in B",
        ),
        (
            &["--targets", "ext:pole_length=2.875,gear=1.25"],
            "must lie outside B",
        ),
        (&["--targets", "ext:pole_length=9"], "pole_length"),
        (
            &["--targets", "ext:pole_length=2.9", "--target-draw", "1"],
            "cannot be used with '--target-draw",
        ),
        (&["--set", "repr.no_such_field=1"], "no_such_field"),
        (&["--set", "disc.reward=sometimes"], "disc"),
        (&["--set", "data.random_region=moon"], "data"),
        (&["--set", "xyz.a=1"], "unknown prefix 'xyz'"),
    ] {
        let args = exp(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        fails_with(&args, needle);
        assert!(
            !out.join("experts").exists(),
            "{extra:?}: a stage ran before the check"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Zero counts are refused with the argument's name, for every command that takes one; a
/// parameter given twice is refused.
#[test]
fn zero_counts_and_repeated_parameters_are_refused() {
    let cases: &[&[&str]] = &[
        &["evaluate", "--policy", "x", "--episodes", "0"],
        &[
            "train-expert",
            "--robot",
            "hopper",
            "--steps",
            "0",
            "--out",
            "x",
        ],
        &[
            "train-expert",
            "--robot",
            "hopper",
            "--checkpoint-every",
            "0",
            "--out",
            "x",
        ],
        &[
            "imitate", "--method", "gail", "--robot", "hopper", "--data", "x", "--steps", "0",
            "--out", "x",
        ],
        &[
            "imitate",
            "--method",
            "gail",
            "--robot",
            "hopper",
            "--data",
            "x",
            "--eval-episodes",
            "0",
            "--out",
            "x",
        ],
        &[
            "collect",
            "--robot",
            "hopper",
            "--experts",
            "x",
            "--out",
            "x",
            "--trajectories",
            "0",
        ],
        &[
            "collect",
            "--robot",
            "hopper",
            "--experts",
            "x",
            "--out",
            "x",
            "--random-robots",
            "0",
        ],
        &[
            "collect",
            "--robot",
            "hopper",
            "--experts",
            "x",
            "--out",
            "x",
            "--random-steps",
            "0",
        ],
        &[
            "collect",
            "--robot",
            "hopper",
            "--experts",
            "x",
            "--out",
            "x",
            "--negative-steps",
            "0",
        ],
        &[
            "train-repr",
            "--data",
            "x",
            "--out",
            "x",
            "--checkpoint-every",
            "0",
        ],
        &["demo", "--episodes", "0"],
        &["experiment", "--seeds", "0"],
        &["experiment", "--jobs", "0"],
        &["experiment", "--cpus-per-task", "0"],
        &["bench", "env", "--steps", "0"],
        &["bench", "env", "--vec-envs", "0"],
        &["render", "--policy", "x", "--frames", "0", "--out", "x.png"],
    ];
    for args in cases {
        let zero = args.iter().position(|a| *a == "0").unwrap();
        let flag = args[zero - 1];
        let o = irgail(args);
        assert!(!o.status.success(), "{args:?} was accepted");
        let err = stderr(&o);
        assert!(
            err.contains("invalid value '0' for") && err.contains(flag),
            "{args:?}: {err}"
        );
    }
    fails_with(
        &[
            "mjcf",
            "--robot",
            "inverted_pendulum",
            "--config",
            "gear=1.0,gear=1.5",
        ],
        "parameter 'gear' is given twice (values 1 and 1.5)",
    );
}

/// An empty scratch folder named `tag` and the committed compact copies of experiments
/// (`docs/results`) to copy from.
fn table_scratch(tag: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/results");
    (dir, fixture)
}

/// An experiment's three table files copied from `from` to `to` (created).
fn copy(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for f in ["experiment.json", "reference.json", "results.json"] {
        std::fs::copy(from.join(f), to.join(f)).unwrap();
    }
}

/// `irgail table --format markdown` on the folders `names` under `dir`, which must succeed:
/// (stdout, stderr).
fn table_of(dir: &std::path::Path, names: &[&str]) -> (String, String) {
    let paths: Vec<String> = names
        .iter()
        .map(|n| dir.join(n).display().to_string())
        .collect();
    let mut all = vec!["table", "--format", "markdown"];
    all.extend(paths.iter().map(String::as_str));
    let o = irgail(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    (String::from_utf8_lossy(&o.stdout).to_string(), stderr(&o))
}

/// `irgail table docs/results/*`: a file, a folder of A/B arms and an extra (non-column)
/// experiment are named and skipped; the columns' experiments are read.
#[test]
fn table_reads_a_results_folder_glob() {
    let (dir, fixture) = table_scratch("irgail-table");
    copy(&fixture.join("readme_default"), &dir.join("readme_default"));
    copy(&fixture.join("readme_default"), &dir.join("ab/arm_1"));
    copy(
        &fixture.join("swimmer_keypoint_small"),
        &dir.join("swimmer_keypoint_small"),
    );
    std::fs::write(dir.join("notes.md"), "text").unwrap();
    let (out, err) = table_of(
        &dir,
        &["ab", "notes.md", "readme_default", "swimmer_keypoint_small"],
    );
    assert!(err.contains("holds 1 experiments (A/B arms)"), "{err}");
    assert!(err.contains("notes.md: a file"), "{err}");
    assert!(err.contains("not a column of the paper's Table 1"), "{err}");
    // The IPend (K) column is filled (the README default scored 1.00 everywhere).
    let row = out
        .lines()
        .find(|l| l.starts_with("| Int. | IR-GAIL |"))
        .unwrap();
    assert!(row.contains("| 1.00±0.00 (1.00±0.00)"), "{row}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An A/B arm that ran IR-GAIL only, named before its column: the column's Hopper cells take
/// IR-GAIL from the arm and GAIL/TPIL from the column, whose references are the arm's; a column
/// with other references fills nothing.
#[test]
fn table_fills_a_column_from_an_arm_with_the_same_references() {
    let (dir, fixture) = table_scratch("irgail-table-fill");
    copy(&fixture.join("ab/hopper_rs8"), &dir.join("arm"));
    copy(&fixture.join("hopper_angle_small"), &dir.join("column"));
    copy(&fixture.join("hopper_angle_small"), &dir.join("other"));
    // The same column with another pooled reference: other demonstrations.
    let p = dir.join("other/results.json");
    let mut r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    r["reference"]["expert_return"] = serde_json::json!(1234.5);
    std::fs::write(&p, r.to_string()).unwrap();
    // The Hopper cell (the table's 4th column) of row `label` in the pooled table.
    let cell = |out: &str, label: &str| -> String {
        let pooled = out.split("the paper's normalisation").nth(1).unwrap();
        let row = pooled
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no row {label} in {pooled}"));
        row.split('|').nth(6).unwrap().trim().to_string()
    };
    let table = |names: &[&str]| table_of(&dir, names);
    // The compact copies' pooled scores (docs/results.md): the arm's IR-GAIL 1.57 ± 0.35, the
    // column's GAIL 1.10 ± 0.45 and IR-GAIL 1.51 ± 0.34.
    let (out, err) = table(&["arm", "column"]);
    assert!(err.contains("same references"), "{err}");
    assert_eq!(cell(&out, "| Int. | IR-GAIL |"), "1.57±0.35 (0.99±0.01)");
    assert_eq!(cell(&out, "| Int. | GAIL |"), "1.10±0.45 (0.90±0.02)");
    // The column named first keeps its own IR-GAIL.
    let (out, _) = table(&["column", "arm"]);
    assert_eq!(cell(&out, "| Int. | IR-GAIL |"), "1.51±0.34 (0.99±0.01)");
    // Other references: nothing is combined.
    let (out, err) = table(&["arm", "other"]);
    assert!(err.contains("other references"), "{err}");
    assert_eq!(cell(&out, "| Int. | IR-GAIL |"), "1.57±0.35 (0.99±0.01)");
    assert_eq!(cell(&out, "| Int. | GAIL |"), "– (0.90±0.02)");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A smoke-budget pendulum experiment with one seed: the start of the tests' command lines.
const SMOKE_PENDULUM: [&str; 7] = [
    "experiment",
    "--robot",
    "inverted_pendulum",
    "--budget",
    "smoke",
    "--seeds",
    "1",
];

/// An empty temporary folder named after `name` and this process.
fn fresh_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("irgail-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn plan_overrides_and_expert_tries_reach_the_plan() {
    let dir = fresh_dir("plan");
    let d = dir.to_str().unwrap();
    let args = [
        &SMOKE_PENDULUM[..],
        &[
            "--set",
            "plan.imitation_steps=12345",
            "--set",
            "expert.tries=2",
            "--out",
            d,
            "--plan",
        ],
    ]
    .concat();
    let o = irgail(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    let jobs = plan["jobs"].as_array().unwrap();
    let cost = |stage: &str| -> Vec<u64> {
        jobs.iter()
            .filter(|j| j["stage"] == stage)
            .map(|j| j["cost_steps"].as_u64().unwrap())
            .collect()
    };
    let imitation = cost("imitate");
    assert!(!imitation.is_empty(), "no imitation jobs in {plan}");
    assert!(imitation.iter().all(|&c| c == 12_345), "{imitation:?}");
    // The smoke budget's pendulum experts train 80k steps; two tries each.
    let experts = cost("experts");
    assert!(!experts.is_empty());
    assert!(experts.iter().all(|&c| c == 2 * 80_000), "{experts:?}");
    // The same folder with other settings is refused, naming what differs (here what the
    // default protocol collects).
    let other = [&args[..], &["--set", "data.target_rollouts=false"]].concat();
    fails_with(
        &other,
        "settings.data.target_rollouts (true in the folder, false asked));",
    );
    let _ = std::fs::remove_dir_all(&dir);
    for (bad, needle) in [
        (
            "plan.imitation_steps=0",
            "plan.imitation_steps=0: the plan needs at least 1",
        ),
        ("plan.no_such=3", "unknown field 'no_such'"),
    ] {
        fails_with(
            &[
                "experiment",
                "--robot",
                "inverted_pendulum",
                "--budget",
                "smoke",
                "--set",
                bad,
                "--out",
                d,
                "--plan",
            ],
            needle,
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn expert_seed_offset_moves_the_experts_seeds_and_not_the_references() {
    let dir = fresh_dir("offset");
    let d = dir.to_str().unwrap();
    let setup = [
        &SMOKE_PENDULUM[..],
        &[
            "--set",
            "plan.expert_steps=2048",
            "--set",
            "expert.seed_offset=5000",
            "--out",
            d,
            "--quiet",
        ],
    ]
    .concat();
    let o = irgail(&[&setup[..], &["--plan"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let seed = |job: &str, sub: &str| -> u64 {
        let o = irgail(&["experiment", "--out", d, "--quiet", "--job", job]);
        assert!(o.status.success(), "{job}: {}", stderr(&o));
        let run: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(sub).join("run.json")).unwrap())
                .unwrap();
        run["seed"].as_u64().unwrap()
    };
    assert_eq!(seed("expert_1", "experts/expert_1"), 5101);
    assert_eq!(seed("target_expert_int_0", "references/int_0"), 300);
    // Another offset is another experiment: the folder refuses it.
    let other = [&setup[..], &["--set", "expert.seed_offset=7", "--plan"]].concat();
    fails_with(&other, "seed_offset");
    let too_big = [
        &SMOKE_PENDULUM[..],
        &[
            "--set",
            "expert.seed_offset=1000000001",
            "--out",
            d,
            "--plan",
        ],
    ]
    .concat();
    fails_with(
        &too_big,
        "expert.seed_offset=1000000001: must be 0 to 1000000000",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
