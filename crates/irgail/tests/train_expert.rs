//! `irgail train-expert` and `irgail evaluate` end to end on real MuJoCo: PPO learns the
//! inverted pendulum, a killed run resumes without losing or repeating an update, and bad
//! options or checkpoints are refused with a clear message.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_irgail"));
    c.env_remove("RUST_BACKTRACE");
    c
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("irgail-te-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn updates_in_log(dir: &Path) -> Vec<usize> {
    let text = std::fs::read_to_string(dir.join("progress.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

/// Mean return printed by `irgail evaluate`.
fn evaluated_return(out: &Output) -> f64 {
    let s = String::from_utf8_lossy(&out.stdout);
    let after = s
        .split("return ")
        .nth(1)
        .unwrap_or_else(|| panic!("no return in: {s} {}", String::from_utf8_lossy(&out.stderr)));
    after.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn ppo_reaches_900_on_the_inverted_pendulum() {
    let dir = tmp("ip");
    let d = dir.to_str().unwrap();
    let o = run(&[
        "train-expert",
        "--robot",
        "inverted_pendulum",
        "--steps",
        "81920",
        "--seed",
        "1",
        "--out",
        d,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "policy.safetensors",
        "policy.json",
        "checkpoint.json",
        "progress.csv",
        "learning_curve.png",
        "run.json",
    ] {
        assert!(dir.join(f).exists(), "missing {f}");
    }
    assert_eq!(updates_in_log(&dir), (1..=40).collect::<Vec<_>>());
    // The plain command trains `--preset auto`, which is `fast` on this family: 8 envs.
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(info["preset"], "fast");
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("policy.json")).unwrap()).unwrap();
    assert_eq!(meta["ppo"]["cfg"]["num_envs"], 8);
    let e = run(&[
        "evaluate",
        "--policy",
        d,
        "--episodes",
        "5",
        "--deterministic",
    ]);
    assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
    let r = evaluated_return(&e);
    assert!(r >= 900.0, "deterministic return {r} after 81920 steps");
    // `--json` holds every episode: the same mean as the summary line, and, since episode i
    // resets from seed + i and the mean action ignores the sampler, the first five of seven
    // episodes are the five above.
    let json_of = |episodes: &str| -> serde_json::Value {
        let o = run(&[
            "evaluate",
            "--policy",
            d,
            "--episodes",
            episodes,
            "--deterministic",
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).expect("one JSON object")
    };
    let (five, seven) = (json_of("5"), json_of("7"));
    let returns = |v: &serde_json::Value| -> Vec<f64> {
        v["returns"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (r5, r7) = (returns(&five), returns(&seven));
    assert_eq!((r5.len(), r7.len()), (5, 7));
    assert_eq!(r5[..], r7[..5]);
    let mean5 = r5.iter().sum::<f64>() / 5.0;
    assert!((five["return_mean"].as_f64().unwrap() - mean5).abs() < 1e-9);
    assert!((mean5 - r).abs() < 0.006, "{mean5} against the line's {r}");
    assert_eq!(five["lengths"].as_array().unwrap().len(), 5);
    assert_eq!(
        (five["seed"].as_u64(), five["deterministic"].as_bool()),
        (Some(1000), Some(true))
    );
    // The policy runs on another instance of the family, and refuses another family.
    let other = run(&[
        "evaluate",
        "--policy",
        d,
        "--config",
        "pole_length=1.2",
        "--episodes",
        "2",
    ]);
    assert!(
        other.status.success(),
        "{}",
        String::from_utf8_lossy(&other.stderr)
    );
    let bad = run(&["evaluate", "--policy", d, "--config", "thigh_length=1.2"]);
    assert!(
        !bad.status.success()
            && String::from_utf8_lossy(&bad.stderr).contains("has no parameter 'thigh_length'")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_killed_run_resumes_without_losing_or_repeating_updates_bit_for_bit() {
    let dir = tmp("resume");
    let d = dir.to_str().unwrap().to_string();
    let args = [
        "train-expert",
        "--robot",
        "inverted_pendulum",
        "--steps",
        "15360",
        "--seed",
        "3",
        "--out",
        &d,
        "--quiet",
        "--checkpoint-every",
        "2",
        "--set",
        "num_steps=512",
        "--set",
        "num_minibatches=8",
        "--preset",
        "default",
    ];
    let mut child = bin()
        .args(args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a checkpoint beyond update 4 exists, mid-run.
    let start = Instant::now();
    loop {
        let ckpt = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap_or_default();
        let update = serde_json::from_str::<serde_json::Value>(&ckpt)
            .ok()
            .and_then(|v| v["ppo"]["update"].as_u64())
            .unwrap_or(0);
        if update >= 4 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!dir.join("policy.json").exists(), "killed before the end");
    // Resuming with other options is refused; with the same ones it completes.
    let mut other = args.to_vec();
    other[6] = "4";
    let o = run(&other);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("holds a different run")
    );
    // Without --preset (auto: fast on this family) the run started with `default` is refused
    // with the option that resumes it.
    let o = run(&args[..args.len() - 2]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && err.contains(
                "--preset auto chose fast here; to resume this run, pass --preset default"
            ),
        "{err}"
    );
    let o = run(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        updates_in_log(&dir),
        (1..=30).collect::<Vec<_>>(),
        "every update exactly once"
    );
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("policy.json")).unwrap()).unwrap();
    assert_eq!(meta["ppo"]["global_step"], 15360);
    // The checkpoint held the episodes under way, so the resumed run is the run that was never
    // killed, bit for bit: the same weights and the same logged returns.
    let whole_dir = tmp("resume_whole");
    let mut whole = args.to_vec();
    let w = whole_dir.to_str().unwrap().to_string();
    whole[8] = &w;
    let o = run(&whole);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let weights = |d: &Path| std::fs::read(d.join("policy.safetensors")).unwrap();
    assert!(
        weights(&dir) == weights(&whole_dir),
        "the resumed run's weights differ"
    );
    let logged = |d: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(d.join("progress.csv")).unwrap();
        let mut rows = text
            .lines()
            .map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
        let header = rows.next().unwrap();
        let timing = |h: &str| h.ends_with("_seconds") || h == "steps_per_second";
        rows.map(|r| {
            r.iter()
                .zip(&header)
                .filter(|(_, h)| !timing(h))
                .map(|(v, _)| v.as_str())
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
    };
    assert_eq!(logged(&dir), logged(&whole_dir));
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&whole_dir).unwrap();
}

#[test]
fn bad_options_and_checkpoints_are_refused() {
    let dir = tmp("bad");
    let d = dir.to_str().unwrap();
    let fails = |args: &[&str], needle: &str| {
        let o = run(args);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(
            !o.status.success() && err.contains(needle) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    };
    fails(
        &[
            "train-expert",
            "--robot",
            "hopper",
            "--out",
            d,
            "--preset",
            "fastest",
        ],
        "--preset fastest: auto (the default) is valid too: invalid configuration: preset = fastest (valid presets: default, fast,",
    );
    fails(
        &[
            "train-expert",
            "--robot",
            "hopper",
            "--out",
            d,
            "--set",
            "learning_rate=-3",
        ],
        "learning_rate = -3",
    );
    fails(
        &[
            "train-expert",
            "--robot",
            "hopper",
            "--out",
            d,
            "--set",
            "num_minibatches=99999",
        ],
        "a minibatch would be empty",
    );
    fails(
        &[
            "train-expert",
            "--robot",
            "hopper",
            "--out",
            d,
            "--set",
            "gamm=0.9",
        ],
        "unknown field",
    );
    fails(
        &["evaluate", "--policy", "/nonexistent/run"],
        "holds no policy",
    );
    // A truncated checkpoint.
    std::fs::create_dir_all(&dir).unwrap();
    let o = run(&[
        "train-expert",
        "--robot",
        "inverted_pendulum",
        "--steps",
        "2048",
        "--out",
        d,
        "--quiet",
    ]);
    assert!(o.status.success());
    let w = dir.join("policy.safetensors");
    let bytes = std::fs::read(&w).unwrap();
    std::fs::write(&w, &bytes[..bytes.len() / 2]).unwrap();
    fails(&["evaluate", "--policy", d], "truncated");
    std::fs::remove_dir_all(&dir).unwrap();
}
