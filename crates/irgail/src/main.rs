//! `irgail`: cross-domain robot imitation with invariant representations.
//!
//! Run without arguments for the built-in default job (`experiment::ExperimentArgs::default`:
//! Swimmer with keypoint observations, one interpolation and one extrapolation target, GAIL,
//! TPIL and IR-GAIL, 3 seeds, 2 jobs at once); `irgail --help` lists the commands.
use anyhow::Result;
use clap::{Parser, Subcommand};
use irgail::{
    bench_env, bench_repr, collect, demo, evaluate, experiment, figures, imitate, replay, separate,
    table, train_expert, train_repr, RobotArgs,
};
use irgail_robots::{Family, ObsMode, RobotConfig};

/// mimalloc instead of glibc's allocator: candle allocates a fresh buffer for every tensor op, and
/// the env and update threads free each other's buffers (docs/benchmarks.md, "PPO's update on both threads, and the physics floor").
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "irgail",
    version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("IRGAIL_COMMIT"), ")"),
    about = "Cross-domain robot imitation with invariant representations (IR-GAIL)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Every robot family at a few configurations under a random policy: a table of returns.
    Demo(demo::DemoArgs),
    /// List the robot families, their configuration spaces and observation sizes.
    Robots,
    /// Print the MJCF generated for a robot instance.
    Mjcf(RobotArgs),
    /// Set a state exactly, apply actions, print one JSON object per step.
    Replay(replay::ReplayArgs),
    /// Train a PPO expert on one robot instance with the true reward (resumable).
    TrainExpert(train_expert::TrainExpertArgs),
    /// Mean ± std return of a trained policy, on its robot or another instance of the family.
    Evaluate(evaluate::EvaluateArgs),
    /// Expert demonstrations and representation training data (random robots in the ball B).
    Collect(collect::CollectArgs),
    /// Train the invariant representation module on data from `collect` (resumable).
    TrainRepr(train_repr::TrainReprArgs),
    /// Imitate other robots' demonstrations on a target robot: GAIL, TPIL or IR-GAIL (resumable).
    Imitate(imitate::ImitateArgs),
    /// The paper's protocol end to end: experts, data, representations, every algorithm on
    /// interpolation and extrapolation targets, the table (resumable, cached per stage).
    Experiment(experiment::ExperimentArgs),
    /// Print experiments' results in the layout of the paper's Table 1 (Markdown and LaTeX).
    Table(table::TableArgs),
    /// A robot in a given state, or a filmstrip of a policy's rollout, as PNG.
    Render(figures::render_cmd::RenderArgs),
    /// Figures of an experiment: coupling, latent, curves.
    #[command(subcommand)]
    Figure(figures::FigureCommand),
    /// A Markdown + PNG report of an experiment: table, curves, latent and coupling figures, settings.
    Report(figures::ReportArgs),
    /// How well a fresh discriminator tells two datasets apart on raw features or a
    /// representation's codes (a diagnostic of what the codes keep).
    Separate(separate::SeparateArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Env step against raw mj_step, and the vectorised env on 2 threads against 1.
    Env(bench_env::BenchEnvArgs),
    /// Representation training steps per second on a dataset.
    Repr(bench_repr::BenchReprArgs),
}

fn main() {
    // Exit quietly when stdout is closed early (e.g. `irgail robots | head`), like other CLIs.
    #[cfg(unix)]
    // SAFETY: restoring the default SIGPIPE disposition at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    irgail_learn::single_threaded_numerics();
    let cli = Cli::parse();
    let result = match cli
        .command
        .unwrap_or(Command::Experiment(experiment::ExperimentArgs::default()))
    {
        Command::Demo(a) => demo::run(&a),
        Command::Robots => list_robots(),
        Command::Mjcf(a) => print_mjcf(&a),
        Command::Replay(a) => replay::run(&a),
        Command::TrainExpert(a) => train_expert::run(&a),
        Command::Evaluate(a) => evaluate::run(&a),
        Command::Collect(a) => collect::run(&a),
        Command::TrainRepr(a) => train_repr::run(&a),
        Command::Imitate(a) => imitate::run(&a),
        Command::Experiment(a) => experiment::main(&a),
        Command::Table(a) => table::run(&a),
        Command::Render(a) => figures::render_cmd::run(&a),
        Command::Figure(c) => figures::run(&c),
        Command::Report(a) => figures::report(&a),
        Command::Separate(a) => separate::run(&a),
        Command::Bench(BenchCommand::Env(a)) => bench_env::run(&a),
        Command::Bench(BenchCommand::Repr(a)) => bench_repr::run(&a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}

fn print_mjcf(args: &RobotArgs) -> Result<()> {
    println!(
        "{}",
        irgail_robots::mjcf::generate(&args.robot_config()?)?.xml
    );
    Ok(())
}

fn list_robots() -> Result<()> {
    use irgail_core::Env;
    for family in Family::ALL {
        let env = irgail_robots::RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle)?;
        let kp = irgail_robots::keypoints::obs_dim(family);
        println!(
            "{family} ({}): obs angle {} / keypoint {kp}, action {}",
            family.gym_id(),
            env.obs_dim(),
            env.act_dim()
        );
        for p in family.params() {
            println!("  {:<16} [{}, {}]  {}", p.name, p.low, p.high, p.doc);
        }
        println!(
            "  keypoints: {}",
            irgail_robots::keypoints::names(family).join(", ")
        );
    }
    Ok(())
}
