//! The experiment's executors give the sequential run's results: `--jobs 2` (child processes)
//! here, and `--executor slurm` against a real one-node Slurm cluster (ignored by default: it
//! needs `scripts/slurm_local.sh start`; `.ci/run` starts the cluster and runs it). `--plan`
//! lists every job in dependency order; `--status` shows a failed job, and running again
//! redoes only the unfinished jobs.
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

fn irgail() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_irgail"));
    c.env_remove("RUST_BACKTRACE");
    c
}

/// The smoke experiment with one seed and two methods (one with a representation).
fn experiment(out: &Path, extra: &[&str]) -> std::process::Output {
    irgail()
        .args([
            "experiment",
            "--budget",
            "smoke",
            "--seeds",
            "1",
            "--variants",
            "gail,irgail",
        ])
        .args(["--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("irgail-exec-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// results.json without its timings (wall-clock seconds differ between any two runs).
fn results(out: &Path) -> Value {
    results_in(&out.join("results.json"))
}

/// A results file without its timings.
fn results_in(file: &Path) -> Value {
    fn strip(v: &mut Value) {
        match v {
            Value::Object(m) => {
                m.remove("wall_seconds");
                m.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let text = std::fs::read_to_string(file).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    strip(&mut v);
    v
}

/// `irgail experiment --status` of `out`: its printout (the command must succeed).
fn status(out: &Path) -> String {
    let o = irgail()
        .args(["experiment", "--status", "--out"])
        .arg(out)
        .output()
        .unwrap();
    ok(&o);
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

fn ok(o: &std::process::Output) {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn parallel_jobs_give_the_sequential_results_and_failures_are_retried_alone() {
    let (seq, par) = (tmp("seq"), tmp("par"));
    ok(&experiment(&seq, &[]));
    // The plan: every job once, dependencies listed before their dependants.
    ok(&experiment(&par, &["--plan"]));
    let plan: Value =
        serde_json::from_str(&std::fs::read_to_string(par.join("plan.json")).unwrap()).unwrap();
    let jobs = plan["jobs"].as_array().unwrap();
    let ids: Vec<&str> = jobs.iter().map(|j| j["id"].as_str().unwrap()).collect();
    for (k, j) in jobs.iter().enumerate() {
        for d in j["deps"].as_array().unwrap() {
            let at = ids.iter().position(|i| *i == d.as_str().unwrap()).unwrap();
            assert!(at < k, "{} depends on the later {}", ids[k], ids[at]);
        }
        let cmd: Vec<&str> = j["command"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .collect();
        assert_eq!(&cmd[cmd.len() - 2..], ["--job", ids[k]]);
    }
    // 4 experts + 1+1 target experts, collect, 1 representation, reference, 2 × 2 runs, results.
    assert_eq!(jobs.len(), 4 + 2 + 1 + 1 + 1 + 4 + 1, "{ids:?}");
    assert!(!par.join("experts").exists(), "--plan runs nothing");

    let o = experiment(&par, &["--jobs", "2"]);
    ok(&o);
    assert_eq!(results(&par), results(&seq), "--jobs 2 changed the results");
    // --quiet: one line per job that ended, the last one counting all of them.
    let log = String::from_utf8_lossy(&o.stderr);
    let ended: Vec<&str> = log.lines().filter(|l| l.contains(" done ")).collect();
    assert_eq!(ended.len(), ids.len(), "{log}");
    assert!(
        ended.iter().any(|l| l.contains("done collect in ")),
        "{log}"
    );
    assert!(
        ended
            .last()
            .unwrap()
            .ends_with(&format!("({n}/{n} jobs done)", n = ids.len())),
        "{log}"
    );
    // The sequential run's jobs are visible to --status too.
    let text = status(&seq);
    for stage in [
        "experts",
        "collect",
        "repr",
        "reference",
        "imitate",
        "results",
    ] {
        let summary = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(stage) && l.contains(" done, "))
            .unwrap_or_else(|| panic!("no {stage} summary in {text}"));
        assert!(
            summary.contains(" 0 failed, 0 started, 0 pending"),
            "{text}"
        );
    }
    assert_eq!(
        std::fs::read_to_string(seq.join("jobs/collect.exit")).unwrap(),
        "0"
    );
    let text = status(&par);
    assert!(
        text.contains("imitate    4 done, 0 failed, 0 started, 0 pending"),
        "{text}"
    );

    // A job that fails: its folder is a file, so the run cannot write there.
    let broken = par.join("runs/ext_0/gail/seed_1");
    let kept = par.join("runs/int_0/irgail/seed_1/result.json");
    let kept_time = mtime(&kept);
    std::fs::remove_dir_all(&broken).unwrap();
    std::fs::write(&broken, "not a folder").unwrap();
    std::fs::remove_file(par.join("table.md")).unwrap();
    let failed = experiment(&par, &["--jobs", "2"]);
    assert!(!failed.status.success());
    let err = String::from_utf8_lossy(&failed.stderr);
    assert!(err.contains("imitate_ext_0_gail_seed_1 (exit"), "{err}");
    let text = status(&par);
    let line = text
        .lines()
        .find(|l| l.starts_with("imitate_ext_0_gail_seed_1"))
        .unwrap();
    assert!(line.contains("FAILED (exit"), "{text}");
    assert!(
        text.contains("results    0 done, 0 failed, 0 started, 1 pending"),
        "{text}"
    );
    // Repaired and run again: only the failed job (and the table) are redone.
    std::fs::remove_file(&broken).unwrap();
    ok(&experiment(&par, &["--jobs", "2"]));
    assert_eq!(mtime(&kept), kept_time, "a finished job was redone");
    assert_eq!(results(&par), results(&seq));

    // One job alone: a finished one is a no-op, an unknown id and a missing dependency are errors.
    let one = |id: &str, dir: &Path| {
        irgail()
            .args(["experiment", "--out"])
            .arg(dir)
            .args(["--job", id])
            .output()
            .unwrap()
    };
    ok(&one("imitate_int_0_irgail_seed_1", &par));
    assert_eq!(mtime(&kept), kept_time);
    let e = one("imitate_int_9_gail_seed_1", &par);
    assert!(String::from_utf8_lossy(&e.stderr).contains("has no job 'imitate_int_9_gail_seed_1'"));
    let fresh = tmp("fresh");
    ok(&experiment(&fresh, &["--plan"]));
    let e = one("collect", &fresh);
    let msg = String::from_utf8_lossy(&e.stderr);
    assert!(
        msg.contains("job 'collect' waits for 4 unfinished job(s): expert_0, expert_1"),
        "{msg}"
    );

    // Extended by a method: only its runs are new, the table holds all three methods, and the
    // earlier runs' records are unchanged. Dropping a method is refused and changes nothing.
    let before = results(&par);
    let table_before = std::fs::read_to_string(par.join("table.md")).unwrap();
    let more = |variants: &str, seeds: &str, extra: &[&str]| {
        irgail()
            .args(["experiment", "--budget", "smoke", "--seeds", seeds])
            .args(["--variants", variants, "--quiet", "--out"])
            .arg(&par)
            .args(extra)
            .output()
            .unwrap()
    };
    // A refused extension: it fails naming every one of `needles`.
    let refused = |o: std::process::Output, needles: &[&str]| {
        let msg = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{msg}");
        for n in needles {
            assert!(msg.contains(n), "{msg}");
        }
    };
    let extended = more("gail,tpil,irgail", "1", &["--jobs", "2"]);
    ok(&extended);
    assert!(
        String::from_utf8_lossy(&extended.stderr)
            .contains("methods gail,irgail -> gail,tpil,irgail"),
        "{}",
        String::from_utf8_lossy(&extended.stderr)
    );
    assert_eq!(mtime(&kept), kept_time, "a finished job was redone");
    // The table before the extension is kept beside the new one.
    assert_eq!(
        std::fs::read_to_string(par.join("table.previous.md")).unwrap(),
        table_before
    );
    let after = results(&par);
    let runs = |v: &Value, variant: &str| -> Vec<Value> {
        v["runs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["variant"] == variant)
            .cloned()
            .collect()
    };
    assert_eq!(runs(&after, "tpil").len(), 2, "{after}");
    for v in ["gail", "irgail"] {
        assert_eq!(runs(&after, v), runs(&before, v));
    }
    assert!(std::fs::read_to_string(par.join("table.md"))
        .unwrap()
        .contains("TPIL"));
    let setup = std::fs::read_to_string(par.join("experiment.json")).unwrap();
    refused(
        more("gail,tpil", "1", &[]),
        &["would drop irgail", "holds gail,tpil,irgail"],
    );
    assert_eq!(
        std::fs::read_to_string(par.join("experiment.json")).unwrap(),
        setup
    );
    // Extended by a seed (planned only): the seed-1 jobs stay done, seed 2's representation and
    // runs and the table are pending; fewer seeds than the folder holds are refused.
    let table_three = std::fs::read_to_string(par.join("table.md")).unwrap();
    ok(&more("gail,tpil,irgail", "2", &["--plan"]));
    // Until the new table exists, the last one stays readable under its kept names.
    assert!(!par.join("table.md").exists() && !par.join("results.json").exists());
    assert_eq!(
        std::fs::read_to_string(par.join("table.previous.md")).unwrap(),
        table_three
    );
    assert_eq!(results_in(&par.join("results.previous.json")), after);
    let text = status(&par);
    for summary in [
        "repr       1 done, 0 failed, 0 started, 1 pending",
        "imitate    6 done, 0 failed, 0 started, 6 pending",
        "results    0 done, 0 failed, 0 started, 1 pending",
    ] {
        assert!(text.contains(summary), "{text}");
    }
    assert_eq!(mtime(&kept), kept_time);
    refused(
        more("gail,tpil,irgail", "1", &[]),
        &["--seeds 1 would drop seeds", "holds 2 seeds"],
    );
    for d in [seq, par, fresh] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Needs a running Slurm (`scripts/slurm_local.sh start`, which also prints the SLURM_CONF to
/// export); `.ci/run` does both and runs this with `--ignored`.
#[test]
#[ignore]
fn slurm_executor_gives_the_local_results() {
    assert!(
        std::env::var_os("SLURM_CONF").is_some(),
        "SLURM_CONF is not set: start the cluster with scripts/slurm_local.sh start"
    );
    let (seq, sl) = (tmp("slurm-seq"), tmp("slurm"));
    ok(&experiment(&seq, &[]));
    let dry = experiment(&sl, &["--executor", "slurm", "--dry-run"]);
    ok(&dry);
    let printed = String::from_utf8_lossy(&dry.stdout);
    assert_eq!(
        printed.lines().filter(|l| l.starts_with("sbatch")).count(),
        6,
        "{printed}"
    );
    assert!(
        printed.contains("--dependency=afterok:<experts>"),
        "{printed}"
    );
    assert!(!sl.join("experts").exists(), "--dry-run submits nothing");
    ok(&experiment(&sl, &["--executor", "slurm"]));
    let started = Instant::now();
    while !sl.join("table.md").exists() {
        assert!(
            started.elapsed() < Duration::from_secs(1200),
            "Slurm jobs did not finish in 20 min"
        );
        std::thread::sleep(Duration::from_secs(2));
    }
    assert_eq!(results(&sl), results(&seq), "Slurm changed the results");
    let table = irgail().arg("table").arg(&sl).output().unwrap();
    ok(&table);
    assert!(String::from_utf8_lossy(&table.stdout).contains("IR-GAIL"));
    for d in [seq, sl] {
        let _ = std::fs::remove_dir_all(d);
    }
}
