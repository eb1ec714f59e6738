//! Where an experiment's jobs run: one after another in this process (the default), up to N
//! at once in child processes (`--jobs N`), or as Slurm job arrays (`--executor slurm`). Every
//! executor runs a job with the same command, `irgail experiment --out DIR --job ID`, so results
//! do not depend on the executor; `--status` reads the jobs' completion markers and exit files.
//!
//! Files under the experiment folder: `plan.json` (`--plan`), `jobs/<id>.log` and
//! `jobs/<id>.exit` (the exit code, written when a child process or Slurm task ends),
//! `slurm/<stage>.sbatch`, `slurm/<stage>.jobs` (the array's job ids, one per task) and
//! `slurm/submitted.json` (the arrays last submitted).
use super::jobs::{self, Job, Stage};
use super::results::Results;
use super::{load_setup, partial_results, write_json, ExperimentArgs, Setup};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Where jobs run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Executor {
    /// On this machine (`--jobs N` at once).
    Local,
    /// Slurm job arrays, one per stage, chained with `afterok` dependencies.
    Slurm,
}

/// `plan.json`.
#[derive(Serialize)]
struct Plan<'a> {
    experiment: PathBuf,
    jobs: &'a [Job],
    /// Environment steps of all jobs (experts and imitation runs; the other jobs count 0).
    total_cost_steps: u64,
}

/// Writes `plan.json` into `out`; returns its path.
pub fn write_plan(out: &Path, s: &Setup) -> Result<PathBuf> {
    let all = jobs::jobs(out, s);
    let path = out.join("plan.json");
    write_json(
        &path,
        &Plan {
            experiment: out.to_path_buf(),
            total_cost_steps: all.iter().map(|j| j.cost_steps).sum(),
            jobs: &all,
        },
    )?;
    Ok(path)
}

fn exit_path(out: &Path, id: &str) -> PathBuf {
    out.join("jobs").join(format!("{id}.exit"))
}

fn log_path(out: &Path, id: &str) -> PathBuf {
    out.join("jobs").join(format!("{id}.log"))
}

/// Runs `job` in this process, recording it for `--status` as the other executors do: a log
/// file when it starts (naming where its output went) and its exit code when it ends.
pub fn run_in_process(
    out: &Path,
    s: &Setup,
    job: &Job,
    quiet: bool,
    overall: &indicatif::ProgressBar,
) -> Result<()> {
    if job.is_done() {
        return jobs::run_job(out, s, job, quiet, overall);
    }
    std::fs::create_dir_all(out.join("jobs"))?;
    std::fs::write(
        log_path(out, &job.id),
        format!(
            "run by the sequential executor (process {}); its output went to that process's terminal\n",
            std::process::id()
        ),
    )?;
    let ran = jobs::run_job(out, s, job, quiet, overall);
    let code = if ran.is_ok() { "0" } else { "1" };
    irgail_learn::checkpoint::write_atomic(&exit_path(out, &job.id), code.as_bytes())?;
    ran
}

/// `irgail experiment --out DIR --job ID`: runs one job whose dependencies are done.
pub fn run_one(out: &Path, id: &str, quiet: bool) -> Result<()> {
    let s = load_setup(out)?;
    let all = jobs::jobs(out, &s);
    let job = all.iter().find(|j| j.id == id).with_context(|| {
        format!(
            "{} has no job '{id}'; its jobs are {} ... {} ({} in all; see --plan)",
            out.display(),
            all[0].id,
            all[all.len() - 1].id,
            all.len()
        )
    })?;
    let missing: Vec<&str> = job
        .deps
        .iter()
        .filter(|d| !all.iter().any(|j| &j.id == *d && j.is_done()))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        bail!(
            "job '{id}' waits for {} unfinished job(s): {}",
            missing.len(),
            missing.join(", ")
        );
    }
    let bar = crate::progress::bar(job.cost_steps.max(1), true);
    jobs::run_job(out, &s, job, quiet, &bar)?;
    if !job.is_done() {
        bail!(
            "job '{id}' ended without its completion marker {}",
            job.done_marker.display()
        );
    }
    Ok(())
}

/// The state of a job, from its marker and its exit file.
#[derive(Debug, Clone, PartialEq)]
pub enum State {
    /// Its completion marker exists.
    Done,
    /// Its process ended with this exit code (or was killed) without finishing.
    Failed(String),
    /// It has a log but no exit file: running, or killed with its executor.
    Started,
    /// Not started.
    Pending,
}

/// The state of `job`.
pub fn state(out: &Path, job: &Job) -> State {
    if job.is_done() {
        return State::Done;
    }
    match std::fs::read_to_string(exit_path(out, &job.id)) {
        Ok(code) if code.trim() != "0" => State::Failed(code.trim().to_string()),
        // Finished once, its output removed since: to be run again.
        Ok(_) => State::Pending,
        Err(_) if log_path(out, &job.id).exists() => State::Started,
        Err(_) => State::Pending,
    }
}

/// `--status`: every job's state, and a summary per stage.
pub fn print_status(out: &Path) -> Result<()> {
    let s = load_setup(out)?;
    let all = jobs::jobs(out, &s);
    println!("{:<44} {:<10} state", "job", "stage");
    let mut counts: Vec<(Stage, [usize; 4])> = Stage::ALL.iter().map(|&st| (st, [0; 4])).collect();
    // Environment steps (the jobs' estimated costs): done, in all.
    let mut work = [0u64; 2];
    for j in &all {
        let st = state(out, j);
        let logged = matches!(st, State::Started)
            .then(|| steps_logged(j))
            .flatten();
        let (k, text) = match &st {
            State::Done => (0, "done".to_string()),
            State::Failed(code) => (
                1,
                format!(
                    "FAILED (exit {code}; log {})",
                    log_path(out, &j.id).display()
                ),
            ),
            State::Started => (
                2,
                match logged {
                    Some(n) if j.cost_steps > 0 => format!(
                        "started (running, or killed with its executor): {n} of {} steps",
                        j.cost_steps
                    ),
                    _ => "started (running, or killed with its executor)".into(),
                },
            ),
            State::Pending => (3, "pending".into()),
        };
        work[1] += j.cost_steps;
        work[0] += match st {
            State::Done => j.cost_steps,
            _ => logged.unwrap_or(0).min(j.cost_steps),
        };
        if let Some(c) = counts.iter_mut().find(|(stage, _)| *stage == j.stage) {
            c.1[k] += 1;
        }
        println!("{:<44} {:<10} {text}", j.id, j.stage.key());
    }
    println!();
    for (stage, [d, f, st, p]) in counts {
        println!(
            "{:<10} {d} done, {f} failed, {st} started, {p} pending",
            stage.key()
        );
    }
    println!(
        "work       {} of {} environment steps done ({:.1} %; jobs' estimated costs)",
        work[0],
        work[1],
        100.0 * work[0] as f64 / work[1].max(1) as f64
    );
    Ok(())
}

/// The environment steps a started job has logged so far: the last `global_step` of the
/// `progress.csv` in its output folder, summed over `try_<k>/` folders (best-of-K experts).
fn steps_logged(job: &Job) -> Option<u64> {
    fn last_step(csv: &Path) -> Option<u64> {
        let text = std::fs::read_to_string(csv).ok()?;
        let mut lines = text.lines();
        let col = lines.next()?.split(',').position(|h| h == "global_step")?;
        let last = lines.rev().find(|l| !l.trim().is_empty())?;
        last.split(',').nth(col)?.trim().parse().ok()
    }
    let dir = job.outputs.first()?;
    let mut files = vec![dir.join("progress.csv")];
    if let Ok(entries) = std::fs::read_dir(dir) {
        files.extend(
            entries
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with("try_"))
                .map(|e| e.path().join("progress.csv")),
        );
    }
    let steps: Vec<u64> = files.iter().filter_map(|f| last_step(f)).collect();
    (!steps.is_empty()).then(|| steps.iter().sum())
}

fn job_command(exe: &Path, out: &Path, id: &str) -> Command {
    let mut c = Command::new(exe);
    c.args(["experiment", "--out"])
        .arg(out)
        .args(["--job", id, "--quiet"]);
    c
}

/// `--jobs N`: runs up to `n` ready jobs at once, each in a child process with its log in
/// `jobs/<id>.log`. Stops launching after a failure, waits for the running ones, and reports the
/// failed jobs. Results equal the sequential run's (each job is the same deterministic work).
pub fn run_parallel(out: &Path, s: &Setup, n: usize, quiet: bool) -> Result<Results> {
    let started = Instant::now();
    let all = jobs::jobs(out, s);
    let exe = std::env::current_exe().context("cannot find the irgail executable")?;
    std::fs::create_dir_all(out.join("jobs"))?;
    // Each job steps its envs on `env_threads` threads (1 unless set).
    let env_threads = s
        .settings
        .ppo
        .iter()
        .rev()
        .find_map(|l| l.strip_prefix("env_threads=")?.trim().parse::<usize>().ok())
        .unwrap_or(1);
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    if n * env_threads > cores {
        eprintln!(
            "warning: --jobs {n} with env_threads={env_threads} runs {} threads on {cores} cores; jobs will slow each other down",
            n * env_threads
        );
    }
    let total: u64 = all.iter().map(|j| j.cost_steps.max(1)).sum();
    let bar = crate::progress::styled(
        total,
        quiet,
        "{elapsed_precise} experiment [{wide_bar}] {percent}%  ETA {eta}  {msg}",
    );
    let mut done: HashSet<String> = HashSet::new();
    let ran_any = all.iter().any(|j| !j.is_done());
    for j in all.iter().filter(|j| j.is_done()) {
        done.insert(j.id.clone());
        bar.inc(j.cost_steps.max(1));
    }
    // With --quiet (no bars, e.g. a background run into a log), one line per job that ends.
    let say = |line: String| {
        if quiet {
            eprintln!("{} {line}", utc_clock());
        }
    };
    let mut running: Vec<(usize, Child, Instant)> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    loop {
        let mut i = 0;
        while i < running.len() {
            let (k, child, since) = &mut running[i];
            match child.try_wait()? {
                None => i += 1,
                Some(status) => {
                    let job = &all[*k];
                    let code = status
                        .code()
                        .map_or_else(|| "killed by a signal".to_string(), |c| c.to_string());
                    std::fs::write(exit_path(out, &job.id), &code)?;
                    let secs = since.elapsed().as_secs_f64();
                    if status.success() && job.is_done() {
                        done.insert(job.id.clone());
                        bar.inc(job.cost_steps.max(1));
                        say(format!(
                            "done {} in {secs:.0} s ({}/{} jobs done)",
                            job.id,
                            done.len(),
                            all.len()
                        ));
                    } else {
                        failed.push(format!(
                            "{} (exit {code}; log {})",
                            job.id,
                            log_path(out, &job.id).display()
                        ));
                        say(format!(
                            "FAILED {} after {secs:.0} s",
                            failed.last().unwrap()
                        ));
                    }
                    running.swap_remove(i);
                }
            }
        }
        if failed.is_empty() {
            for (k, j) in all.iter().enumerate() {
                if running.len() >= n {
                    break;
                }
                let busy = running.iter().any(|(r, _, _)| *r == k);
                if busy || done.contains(&j.id) || !j.deps.iter().all(|d| done.contains(d)) {
                    continue;
                }
                let _ = std::fs::remove_file(exit_path(out, &j.id));
                let log = std::fs::File::create(log_path(out, &j.id))?;
                let child = job_command(&exe, out, &j.id)
                    .stdout(Stdio::from(log.try_clone()?))
                    .stderr(Stdio::from(log))
                    .spawn()
                    .with_context(|| format!("cannot start job {}", j.id))?;
                running.push((k, child, Instant::now()));
            }
            let names: Vec<&str> = running
                .iter()
                .map(|(k, _, _)| all[*k].id.as_str())
                .collect();
            bar.set_message(format!(
                "{}/{} jobs done; running {}",
                done.len(),
                all.len(),
                names.join(", ")
            ));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    bar.finish_and_clear();
    if !failed.is_empty() {
        bail!(
            "{} job(s) failed: {}; finished jobs are kept, run the same command again to retry",
            failed.len(),
            failed.join(", ")
        );
    }
    if done.len() != all.len() {
        bail!(
            "{} of {} jobs could not run (a dependency cycle?)",
            all.len() - done.len(),
            all.len()
        );
    }
    finish(out, started, ran_any)
}

/// The time of day in UTC, `HH:MM:SS` (for log lines).
fn utc_clock() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!(
        "{:02}:{:02}:{:02}",
        secs / 3600 % 24,
        secs / 60 % 60,
        secs % 60
    )
}

/// The results after a run: `results.json` with this session's wall time if it ran any job,
/// else as they were (a rerun of a finished experiment keeps the time that produced it).
pub fn finish(out: &Path, started: Instant, ran_any: bool) -> Result<Results> {
    if !ran_any {
        if let Ok(text) = std::fs::read_to_string(out.join("results.json")) {
            if let Ok(r) = serde_json::from_str::<Results>(&text) {
                return Ok(r);
            }
        }
    }
    let mut results = partial_results(out)?.context("reference.json vanished")?;
    results.wall_seconds = started.elapsed().as_secs_f64();
    write_json(&out.join("results.json"), &results)?;
    Ok(results)
}

/// `slurm/submitted.json`: the arrays of the last submission.
#[derive(Serialize, Deserialize)]
struct Submitted {
    arrays: Vec<(String, String)>,
}

fn sbatch_script(exe: &Path, out: &Path, stage: Stage, n: usize, args: &ExperimentArgs) -> String {
    let q = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
    let partition = args
        .partition
        .as_ref()
        .map(|p| format!("#SBATCH --partition={p}\n"))
        .unwrap_or_default();
    format!(
        "#!/bin/bash
# irgail experiment, stage '{stage}': {n} job(s), one per array task (ids in {stage}.jobs).
#SBATCH --job-name=irgail-{stage}
#SBATCH --array=0-{last}
#SBATCH --cpus-per-task={cpus}
#SBATCH --output={slurm_out}
{partition}set -u
ID=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {jobs_file})
{exe} experiment --out {out} --job \"$ID\" --quiet > {jobs_dir}/\"$ID\".log 2>&1
rc=$?
echo $rc > {jobs_dir}/\"$ID\".exit
exit $rc
",
        stage = stage.key(),
        last = n - 1,
        cpus = args.cpus_per_task,
        slurm_out = out.join("slurm").join("slurm-%A_%a.out").display(),
        jobs_file = q(&out.join("slurm").join(format!("{}.jobs", stage.key()))),
        exe = q(exe),
        out = q(out),
        jobs_dir = q(&out.join("jobs")),
    )
}

fn run_tool(cmd: &[String]) -> Result<String> {
    let o = Command::new(&cmd[0])
        .args(&cmd[1..])
        .output()
        .with_context(|| {
            format!(
                "cannot run {} (is Slurm installed and SLURM_CONF set?)",
                cmd[0]
            )
        })?;
    if !o.status.success() {
        bail!(
            "`{}` failed: {}",
            cmd.join(" "),
            String::from_utf8_lossy(&o.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// `--executor slurm`: one sbatch job array per stage for the jobs not yet done, chained with
/// `--dependency=afterok`, submitted (or, with `--dry-run`, only written and printed). Arrays of
/// an earlier submission that are still queued are cancelled first, so resubmitting after a
/// failure redoes only unfinished jobs.
pub fn submit_slurm(out: &Path, s: &Setup, args: &ExperimentArgs) -> Result<()> {
    let out = std::path::absolute(out)?;
    let exe = std::env::current_exe().context("cannot find the irgail executable")?;
    let all = jobs::jobs(&out, s);
    let dir = out.join("slurm");
    std::fs::create_dir_all(&dir)?;
    std::fs::create_dir_all(out.join("jobs"))?;
    let record = dir.join("submitted.json");
    if !args.dry_run {
        if let Ok(text) = std::fs::read_to_string(&record) {
            if let Ok(prev) = serde_json::from_str::<Submitted>(&text) {
                let ids: Vec<String> = prev.arrays.iter().map(|(_, id)| id.clone()).collect();
                if !ids.is_empty() {
                    // Finished arrays are no longer known to scancel; that is fine.
                    let _ = Command::new("scancel").args(&ids).output();
                }
            }
        }
    }
    let mut prev: Option<String> = None;
    let mut submitted = Vec::new();
    for stage in Stage::ALL {
        let pending: Vec<&Job> = all
            .iter()
            .filter(|j| j.stage == stage && !j.is_done())
            .collect();
        if pending.is_empty() {
            continue;
        }
        let ids: String = pending.iter().map(|j| format!("{}\n", j.id)).collect();
        std::fs::write(dir.join(format!("{}.jobs", stage.key())), ids)?;
        for j in &pending {
            let _ = std::fs::remove_file(exit_path(&out, &j.id));
        }
        let script = dir.join(format!("{}.sbatch", stage.key()));
        std::fs::write(
            &script,
            sbatch_script(&exe, &out, stage, pending.len(), args),
        )?;
        let mut cmd = vec!["sbatch".to_string(), "--parsable".into()];
        if let Some(p) = &prev {
            cmd.push(format!("--dependency=afterok:{p}"));
        }
        cmd.push(script.display().to_string());
        if args.dry_run {
            println!("{}", cmd.join(" "));
            prev = Some(format!("<{}>", stage.key()));
        } else {
            let id = run_tool(&cmd)?;
            let id = id.split(';').next().unwrap_or_default().to_string();
            println!(
                "submitted stage {}: job array {id} ({} task(s))",
                stage.key(),
                pending.len()
            );
            submitted.push((stage.key().to_string(), id.clone()));
            prev = Some(id);
        }
    }
    if prev.is_none() {
        println!("every job of {} is done; nothing to submit", out.display());
        return Ok(());
    }
    if !args.dry_run {
        write_json(&record, &Submitted { arrays: submitted })?;
    }
    println!(
        "follow with `irgail experiment --out {0} --status`; when done, `irgail table {0}`",
        out.display()
    );
    Ok(())
}
