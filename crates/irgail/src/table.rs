//! `irgail table DIR...`: experiments' results in the layout of the paper's Table 1, as Markdown
//! and LaTeX, with the paper's numbers beside ours and the ablation rows below.
use crate::experiment::results::Results;
use crate::experiment::{Mode, Variant};
use anyhow::{bail, Context, Result};
use irgail_robots::{Family, ObsMode};
use std::path::PathBuf;

/// Options of `irgail table`.
#[derive(clap::Args)]
pub struct TableArgs {
    /// Experiment directories (each with a results.json).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Print only this format.
    #[arg(long)]
    pub format: Option<Format>,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// GitHub Markdown.
    Markdown,
    /// A LaTeX tabular.
    Latex,
}

/// The paper's columns: label, family, observation mode.
pub const COLUMNS: [(&str, Family, ObsMode); 8] = [
    ("IPend (K)", Family::InvertedPendulum, ObsMode::Keypoint),
    ("IDPend", Family::InvertedDoublePendulum, ObsMode::Angle),
    ("Swimmer", Family::Swimmer, ObsMode::Angle),
    ("Hopper", Family::Hopper, ObsMode::Angle),
    ("Walker", Family::Walker2d, ObsMode::Angle),
    ("Cheetah (K)", Family::HalfCheetah, ObsMode::Keypoint),
    ("IPend (A)", Family::InvertedPendulum, ObsMode::Angle),
    ("Cheetah (A)", Family::HalfCheetah, ObsMode::Angle),
];

/// Table 1 of the paper (normalised return, mean and std), rows in the order
/// Int GAIL, Int TPIL, Int IR-GAIL, Ext GAIL, Ext TPIL, Ext IR-GAIL; columns as [`COLUMNS`].
pub const PAPER: [[(f64, f64); 8]; 6] = [
    [
        (1.00, 0.00),
        (0.82, 0.26),
        (0.72, 0.10),
        (0.90, 0.02),
        (0.58, 0.04),
        (0.49, 0.25),
        (1.00, 0.00),
        (0.76, 0.09),
    ],
    [
        (1.00, 0.00),
        (0.85, 0.13),
        (0.86, 0.05),
        (0.93, 0.02),
        (0.64, 0.04),
        (0.58, 0.21),
        (1.00, 0.00),
        (0.85, 0.04),
    ],
    [
        (1.00, 0.00),
        (0.96, 0.04),
        (0.98, 0.02),
        (0.99, 0.01),
        (0.83, 0.08),
        (0.91, 0.04),
        (1.00, 0.00),
        (0.86, 0.06),
    ],
    [
        (0.53, 0.52),
        (0.04, 0.01),
        (0.65, 0.11),
        (0.78, 0.05),
        (0.45, 0.12),
        (0.22, 0.14),
        (1.00, 0.00),
        (0.71, 0.10),
    ],
    [
        (0.78, 0.43),
        (0.05, 0.01),
        (0.77, 0.06),
        (0.80, 0.04),
        (0.57, 0.06),
        (0.46, 0.15),
        (1.00, 0.00),
        (0.81, 0.08),
    ],
    [
        (1.00, 0.00),
        (0.72, 0.18),
        (0.91, 0.03),
        (0.92, 0.02),
        (0.71, 0.06),
        (0.80, 0.21),
        (1.00, 0.00),
        (0.79, 0.11),
    ],
];

/// The paper's L_dyn ablation, as it states it (per environment, not per observation mode).
pub const PAPER_NO_DYN: &str = "removing L_dyn leaves InvertedPendulum and Hopper unchanged and costs Walker 12 %, Swimmer 19 %, Cheetah 26 %, InvertedDoublePendulum 43 %";

fn rows() -> Vec<(Mode, Variant, Option<usize>)> {
    let mut out = Vec::new();
    for (m, mode) in [Mode::Interpolation, Mode::Extrapolation]
        .into_iter()
        .enumerate()
    {
        for (k, v) in [Variant::Gail, Variant::Tpil, Variant::Irgail]
            .into_iter()
            .enumerate()
        {
            out.push((mode, v, Some(3 * m + k)));
        }
    }
    for mode in [Mode::Interpolation, Mode::Extrapolation] {
        for v in [Variant::IrgailNoDyn, Variant::IrgailNoMiGrad] {
            out.push((mode, v, None));
        }
    }
    out
}

fn find(results: &[Results], col: usize) -> Option<&Results> {
    let (_, family, obs) = COLUMNS[col];
    results.iter().find(|r| r.family == family && r.obs == obs)
}

/// The experiment whose (mode, method) cell column `col` shows: the first one named for the
/// column, or, where it did not run that method, the first later one of the column with the
/// same references (the same demonstrations, targets and target experts), so that an A/B arm
/// of one method and the column it was run on fill one column together.
fn source(results: &[Results], col: usize, mode: Mode, v: Variant) -> Option<&Results> {
    let first = find(results, col)?;
    if first.cell(mode, v).is_some() {
        return Some(first);
    }
    results
        .iter()
        .filter(|r| column_of(r) == Some(col) && r.reference == first.reference)
        .find(|r| r.cell(mode, v).is_some())
}

fn mode_label(m: Mode) -> &'static str {
    match m {
        Mode::Interpolation => "Int.",
        Mode::Extrapolation => "Ext.",
    }
}

/// Which reference a score is normalised by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Norm {
    /// Each target's own expert (PPO with the true reward on the target).
    Target,
    /// The experts' pooled demonstrations on their own robots (the paper's).
    Pooled,
}

fn cell_text(r: &Results, mode: Mode, v: Variant, norm: Norm) -> Option<(f64, f64)> {
    let c = r.cell(mode, v)?;
    match norm {
        Norm::Pooled => Some((c.mean, c.std)),
        Norm::Target => c.target,
    }
}

/// The paper's Table 1 column an experiment fills (index into [`COLUMNS`]), if any.
pub fn column_of(r: &Results) -> Option<usize> {
    COLUMNS
        .iter()
        .position(|(_, f, o)| *f == r.family && *o == r.obs)
}

/// One experiment's own table: every method it ran, per mode, normalised by each target's own
/// expert and by the pooled demonstrations; then, if it is a Table 1 column, the paper's
/// layout ([`markdown`]).
pub fn experiment_markdown(r: &Results) -> String {
    let col = column_of(r);
    let mut s = format!(
        "{} ({} observations), budget {}, {} seed(s) × {} + {} targets, {} runs:\n\n| mode | algorithm | per-target reference | pooled demonstrations (the paper's) |{}\n|---|---|---|---|{}\n",
        r.family,
        r.obs,
        r.budget,
        r.seeds,
        r.reference.target_expert_interpolation.len(),
        r.reference.target_expert_extrapolation.len(),
        r.runs.len(),
        if col.is_some() { " paper |" } else { "" },
        if col.is_some() { "---|" } else { "" },
    );
    let f =
        |x: Option<(f64, f64)>| x.map_or("–".to_string(), |(m, sd)| format!("{m:.2} ± {sd:.2}"));
    for mode in [Mode::Interpolation, Mode::Extrapolation] {
        for v in Variant::ALL {
            if r.cell(mode, v).is_none() {
                continue;
            }
            s.push_str(&format!(
                "| {} | {} | {} | {} |",
                mode_label(mode),
                v.label(),
                f(cell_text(r, mode, v, Norm::Target)),
                f(cell_text(r, mode, v, Norm::Pooled))
            ));
            if let Some(c) = col {
                let paper = rows()
                    .into_iter()
                    .find(|(m, w, _)| *m == mode && *w == v)
                    .and_then(|(_, _, row)| row)
                    .map(|row| PAPER[row][c]);
                s.push_str(&format!(
                    " {} |",
                    paper.map_or("–".into(), |(m, sd)| format!("{m:.2} ± {sd:.2}"))
                ));
            }
            s.push('\n');
        }
    }
    s.push_str("\nScores: (R − R_random)/(R_ref − R_random), mean ± std over seeds × targets; 1 = the reference's return, 0 = random actions.\n");
    if col.is_some() {
        s.push('\n');
        s.push_str(&markdown(std::slice::from_ref(r)));
    } else {
        s.push_str(&format!(
            "({} with {} observations is not a column of the paper's Table 1.)\n",
            r.family, r.obs
        ));
    }
    s
}

/// Both Markdown tables: against each target's own expert (where the experiments have it),
/// then against the pooled demonstrations as in the paper.
pub fn markdown(results: &[Results]) -> String {
    let mut s = String::new();
    if results
        .iter()
        .any(|r| r.cells.iter().any(|c| c.target.is_some()))
    {
        s.push_str("Normalised by each target's own expert (PPO with the true reward on the target, the experts' budget):\n\n");
        s.push_str(&markdown_norm(results, Norm::Target));
        s.push_str("\nNormalised by the experts' pooled demonstrations on their own robots (the paper's normalisation):\n\n");
    }
    s.push_str(&markdown_norm(results, Norm::Pooled));
    s.push_str(&format!("\nCells: ours as mean ± std of the normalised return over seeds × targets; the paper's Table 1 in parentheses. The paper's ablation: {PAPER_NO_DYN}.\n"));
    for r in results {
        s.push_str(&format!(
            "\n{} ({}), budget {}, {} seed(s), {} runs: R_expert {:.1} (pooled), target experts {} (int.) / {} (ext.), R_random {} (int.) / {} (ext.); {}.",
            r.family,
            r.obs,
            r.budget,
            r.seeds,
            r.runs.len(),
            r.reference.expert_return,
            fmt_list(&r.reference.target_expert_interpolation),
            fmt_list(&r.reference.target_expert_extrapolation),
            fmt_list(&r.reference.random_interpolation),
            fmt_list(&r.reference.random_extrapolation),
            if r.host.is_empty() {
                r.code_version.clone()
            } else {
                format!("{}, on {}", r.code_version, r.host)
            }
        ));
    }
    s.push('\n');
    s
}

/// One Markdown table: each cell "ours (paper)", ours as mean ± std over seeds × targets.
pub fn markdown_norm(results: &[Results], norm: Norm) -> String {
    let mut s = String::from("| mode | algorithm |");
    for (label, ..) in COLUMNS {
        s.push_str(&format!(" {label} |"));
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(COLUMNS.len()));
    s.push('\n');
    for (mode, v, paper_row) in rows() {
        s.push_str(&format!("| {} | {} |", mode_label(mode), v.label()));
        #[allow(clippy::needless_range_loop)]
        for col in 0..COLUMNS.len() {
            let ours = source(results, col, mode, v)
                .and_then(|r| cell_text(r, mode, v, norm))
                .map(|(m, sd)| format!("{m:.2}±{sd:.2}"))
                .unwrap_or_else(|| "–".into());
            let paper = paper_row
                .map(|r| {
                    let (m, sd) = PAPER[r][col];
                    format!(" ({m:.2}±{sd:.2})")
                })
                .unwrap_or_default();
            s.push_str(&format!(" {ours}{paper} |"));
        }
        s.push('\n');
    }
    s
}

fn fmt_list(x: &[f64]) -> String {
    x.iter()
        .map(|v| format!("{v:.1}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The LaTeX table (booktabs), ours with the paper's value beneath in grey.
pub fn latex(results: &[Results]) -> String {
    let mut s = String::from("\\begin{tabular}{ll");
    s.push_str(&"c".repeat(COLUMNS.len()));
    s.push_str("}\n\\toprule\nmode & algorithm");
    for (label, ..) in COLUMNS {
        s.push_str(&format!(" & {label}"));
    }
    s.push_str(" \\\\\n\\midrule\n");
    let mut last_paper = true;
    for (mode, v, paper_row) in rows() {
        if last_paper && paper_row.is_none() {
            s.push_str("\\midrule\n");
        }
        last_paper = paper_row.is_some();
        s.push_str(&format!(
            "{} & {}",
            mode_label(mode),
            v.label().replace('_', "\\_")
        ));
        #[allow(clippy::needless_range_loop)]
        for col in 0..COLUMNS.len() {
            let ours = source(results, col, mode, v)
                .and_then(|r| r.cell(mode, v))
                .map(|c| format!("${:.2}\\pm{:.2}$", c.mean, c.std))
                .unwrap_or_else(|| "--".into());
            let paper = paper_row
                .map(|r| {
                    let (m, sd) = PAPER[r][col];
                    format!(" {{\\color{{gray}}\\scriptsize ${m:.2}\\pm{sd:.2}$}}")
                })
                .unwrap_or_default();
            s.push_str(&format!(" & {ours}{paper}"));
        }
        s.push_str(" \\\\\n");
    }
    s.push_str("\\bottomrule\n\\end{tabular}\n");
    s
}

/// `irgail table`.
pub fn run(args: &TableArgs) -> Result<()> {
    let mut results: Vec<Results> = Vec::new();
    for d in &args.dirs {
        // `irgail table docs/results/*`: files and folders of several experiments (A/B arms)
        // are named and skipped; the experiments are read.
        if d.is_file() {
            eprintln!("{}: a file, not an experiment folder; skipped", d.display());
            continue;
        }
        let is_experiment = d.join("results.json").exists() || d.join("experiment.json").exists();
        if d.is_dir() && !is_experiment {
            let inner = std::fs::read_dir(d)?
                .filter_map(|e| e.ok())
                .filter(|e| e.path().join("results.json").exists())
                .count();
            if inner > 0 {
                eprintln!(
                    "{}: holds {inner} experiments (A/B arms), not one; skipped (name them to include them)",
                    d.display()
                );
            } else {
                eprintln!("{}: no experiment here; skipped", d.display());
            }
            continue;
        }
        let p = d.join("results.json");
        let r = if let Ok(text) = std::fs::read_to_string(&p) {
            serde_json::from_str::<Results>(&text)
                .with_context(|| format!("{} is not an experiment's results", p.display()))?
        } else {
            // Not finished: the runs done so far.
            match crate::experiment::partial_results(d)? {
                Some(r) => {
                    eprintln!(
                        "{}: unfinished; the table shows the {} runs done so far",
                        d.display(),
                        r.runs.len()
                    );
                    r
                }
                None => bail!(
                    "{} has no results yet (run `irgail experiment --out {}` first)",
                    d.display(),
                    d.display()
                ),
            }
        };
        if let Some(first) = results
            .iter()
            .find(|o| o.family == r.family && o.obs == r.obs)
        {
            if first.reference == r.reference {
                eprintln!(
                    "{}: a second {} ({}) experiment with the same references; it fills only the methods the first one named did not run",
                    d.display(),
                    r.family,
                    r.obs
                );
            } else {
                eprintln!(
                    "{}: a second {} ({}) experiment (budget {}) with other references (demonstrations, targets or target experts); not combined, the table shows the first one named (budget {})",
                    d.display(),
                    r.family,
                    r.obs,
                    r.budget,
                    first.budget
                );
            }
        }
        if column_of(&r).is_none() {
            eprintln!(
                "{}: {} with {} observations is not a column of the paper's Table 1; not shown",
                d.display(),
                r.family,
                r.obs
            );
        }
        results.push(r);
    }
    if args.format != Some(Format::Latex) {
        println!("{}", markdown(&results));
    }
    if args.format != Some(Format::Markdown) {
        println!("{}", latex(&results));
    }
    Ok(())
}
