//! The experiment pipeline end to end at the smoke budget: killed in the middle and started
//! again, it resumes without redoing finished stages, it produces both tables (per-target and
//! pooled reference) with every cell of its column filled, and its report has the figures.
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

fn experiment(out: &Path, quiet: bool) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_irgail"));
    c.args(["experiment", "--budget", "smoke", "--seeds", "1", "--out"])
        .arg(out)
        .env_remove("RUST_BACKTRACE");
    if quiet {
        c.arg("--quiet");
    }
    c
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn smoke_experiment_resumes_after_a_kill_and_fills_its_table() {
    let out = std::env::temp_dir().join(format!("irgail-experiment-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // First session: killed as soon as the second imitation run has written a checkpoint.
    let victim = out.join("runs/int_0/tpil/seed_1");
    let mut child = experiment(&out, true)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !victim.join("checkpoint.json").exists() {
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        assert!(t.elapsed() < Duration::from_secs(1200), "no checkpoint");
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let first = out.join("runs/int_0/gail/seed_1/result.json");
    assert!(first.exists(), "the first run finished before the kill");
    assert!(!victim.join("result.json").exists(), "killed mid-run");
    let kept = [
        out.join("experts/expert_0/policy.json"),
        out.join("experts/expert_3/policy.json"),
        out.join("references/int_0/policy.json"),
        out.join("references/ext_0/policy.json"),
        out.join("data/demos.safetensors"),
        out.join("repr/full/seed_1/repr.json"),
        out.join("repr/no_mi_grad/seed_1/repr.json"),
        first.clone(),
    ];
    let before: Vec<SystemTime> = kept.iter().map(|p| mtime(p)).collect();

    // --status shows how far the killed run got (the last step its log holds) and the share of
    // the whole experiment's work done.
    let status = |out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_irgail"))
            .args(["experiment", "--status", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let log = std::fs::read_to_string(victim.join("progress.csv")).unwrap();
    let logged = log.lines().last().unwrap().split(',').nth(1).unwrap();
    let text = status(&out);
    let line = text
        .lines()
        .find(|l| l.starts_with("imitate_int_0_tpil_seed_1"))
        .unwrap();
    assert!(
        line.ends_with(&format!(": {logged} of 30000 steps")),
        "{line}"
    );
    let share = |text: &str| -> f64 {
        let work = text.lines().find(|l| l.starts_with("work")).unwrap();
        let pct = work.split('(').nth(1).unwrap().split(' ').next().unwrap();
        pct.parse().unwrap()
    };
    assert!(share(&text) > 0.0 && share(&text) < 100.0, "{text}");

    // Second session, with progress bars (stage bars inside the overall one): completes.
    let o = experiment(&out, false).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for (p, t) in kept.iter().zip(&before) {
        assert_eq!(mtime(p), *t, "{} was redone", p.display());
    }
    assert_eq!(share(&status(&out)), 100.0);
    // The interrupted run resumed: its log has every update exactly once, in order.
    let log = std::fs::read_to_string(victim.join("progress.csv")).unwrap();
    let updates: Vec<usize> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(updates, (1..=updates.len()).collect::<Vec<_>>());
    assert_eq!(updates.len(), 15, "30k steps in 2048-step iterations");

    // The tables (per-target reference, then pooled demonstrations): the IPend (K) column
    // filled in all ten rows of each with finite scores.
    assert!(stdout.contains("each target's own expert"), "{stdout}");
    // First the experiment's own table: every method per mode, both normalisations, the paper.
    let (own, layout) = stdout
        .split_once("Normalised by each target's own expert")
        .unwrap();
    let own_rows: Vec<&str> = own
        .lines()
        .filter(|l| l.starts_with("| Int.") || l.starts_with("| Ext."))
        .collect();
    assert_eq!(own_rows.len(), 10, "{own}");
    for row in own_rows {
        for k in [3, 4] {
            let cell = row.split('|').nth(k).unwrap().trim();
            let mean: f64 = cell.split('±').next().unwrap().trim().parse().unwrap();
            assert!(mean.is_finite() && mean > -1.0 && mean < 1.5, "{row}");
        }
    }
    let rows: Vec<&str> = layout
        .lines()
        .filter(|l| l.starts_with("| Int.") || l.starts_with("| Ext."))
        .collect();
    assert_eq!(rows.len(), 20, "{stdout}");
    for row in rows {
        let cell = row.split('|').nth(3).unwrap().trim();
        let mean: f64 = cell.split('±').next().unwrap().parse().unwrap_or_else(|_| {
            panic!("empty cell in: {row}");
        });
        assert!(mean.is_finite() && mean > -1.0 && mean < 1.5, "{row}");
    }
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(results["runs"].as_array().unwrap().len(), 10);
    // The CPU kind is recorded (runs are bit-identical only between hosts of one kind).
    let host = results["host"].as_str().unwrap();
    assert!(host.starts_with(std::env::consts::ARCH), "{host}");
    assert!((results["reference"]["expert_return"].as_f64().unwrap() - 1000.0).abs() < 200.0);
    // The per-target reference exists, comes from the target's own expert, and is used.
    let reference = &results["reference"];
    let target_expert = reference["target_expert_interpolation"][0]
        .as_f64()
        .unwrap();
    let random = reference["random_interpolation"][0].as_f64().unwrap();
    assert!(
        target_expert > 500.0,
        "the target's expert balances: {target_expert}"
    );
    for run in results["runs"].as_array().unwrap() {
        if run["mode"] != "interpolation" {
            continue;
        }
        let r = run["return_mean"].as_f64().unwrap();
        let want = (r - random) / (target_expert - random);
        let got = run["normalized_target"].as_f64().unwrap();
        assert!((got - want).abs() < 1e-9, "{run}");
    }

    // The report: table, three figures that are not blank, settings.
    let o = Command::new(env!("CARGO_BIN_EXE_irgail"))
        .args(["report", "--experiment"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    for needle in [
        "## Table",
        "| Int. | IR-GAIL |",
        "curves.png",
        "latent.png",
        "coupling.png",
        "## Settings",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle}");
    }
    for png in ["curves", "latent", "coupling"] {
        let img = tiny_skia::Pixmap::load_png(out.join(format!("report/{png}.png"))).unwrap();
        let colours: std::collections::HashSet<[u8; 4]> = img
            .pixels()
            .iter()
            .map(|p| [p.red(), p.green(), p.blue(), p.alpha()])
            .collect();
        assert!(
            img.width() > 500 && colours.len() > 5,
            "{png}.png looks blank"
        );
    }

    // Resumed runs are the uninterrupted runs, bit for bit (their checkpoints hold the episodes
    // under way). The TPIL run killed above, run again from scratch without a kill:
    let weights = |d: &Path| std::fs::read(d.join("policy.safetensors")).unwrap();
    let resumed = weights(&victim);
    std::fs::remove_dir_all(&victim).unwrap();
    let o = job(&out, "imitate_int_0_tpil_seed_1").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(weights(&victim) == resumed, "the resumed TPIL run differs");
    // An IR-GAIL run (sampled codes: its generator draws every iteration), killed after its
    // checkpoint and resumed, against the experiment's own uninterrupted run.
    let irgail = out.join("runs/int_0/irgail/seed_1");
    let whole = weights(&irgail);
    std::fs::remove_dir_all(&irgail).unwrap();
    let mut child = job(&out, "imitate_int_0_irgail_seed_1")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    while !irgail.join("checkpoint.json").exists() {
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!irgail.join("result.json").exists(), "killed mid-run");
    let o = job(&out, "imitate_int_0_irgail_seed_1").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(weights(&irgail) == whole, "the resumed IR-GAIL run differs");
    let _ = std::fs::remove_dir_all(&out);
}

/// One job of the experiment in `out`, alone.
fn job(out: &Path, name: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_irgail"));
    c.args(["experiment", "--quiet", "--job", name, "--out"])
        .arg(out)
        .env_remove("RUST_BACKTRACE");
    c
}
