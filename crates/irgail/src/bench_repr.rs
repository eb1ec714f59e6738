//! `irgail bench repr`: representation training steps per second on a dataset (the training
//! loop only, after 5 warm-up steps; no I/O), for bench/repr_throughput.sh and
//! bench/repr_settings_cost.sh. `--set` takes `irgail train-repr`'s settings.
use anyhow::Result;
use candle_core::Device;
use irgail_learn::repr::ReprTrainer;
use irgail_robots::Family;
use std::path::PathBuf;
use std::time::Instant;

/// Options of `irgail bench repr`.
#[derive(clap::Args)]
pub struct BenchReprArgs {
    /// A repr.safetensors file (from `irgail collect`).
    #[arg(long)]
    pub data: PathBuf,
    /// Steps per measurement.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 200)]
    pub steps: usize,
    /// Repeats; the median is reported.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 3)]
    pub repeats: usize,
    /// A representation setting, as for `irgail train-repr` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

pub fn run(args: &BenchReprArgs) -> Result<()> {
    let (data, header) = irgail_core::dataset::load(&args.data)?;
    let family: Family = header.family.parse()?;
    let cfg = crate::train_repr::config(&args.sets)?;
    let info = crate::train_repr::data_info(family, &header);
    let mut tr = ReprTrainer::with_info(cfg, &data, &info, 0, &Device::Cpu)?;
    for _ in 0..5 {
        tr.step()?;
    }
    let mut rates = Vec::new();
    for _ in 0..args.repeats.max(1) {
        let t = Instant::now();
        for _ in 0..args.steps {
            tr.step()?;
        }
        rates.push(args.steps as f64 / t.elapsed().as_secs_f64());
    }
    rates.sort_by(f64::total_cmp);
    println!(
        "{{\"impl\": \"irgail\", \"sets\": {}, \"steps\": {}, \"repeats\": {}, \"steps_per_second\": {:.3}, \"robots\": {}, \"batch\": {}}}",
        serde_json::to_string(&args.sets)?,
        args.steps,
        rates.len(),
        rates[rates.len() / 2],
        tr.train.by_robot.len(),
        tr.train.by_robot.len() * tr.model.cfg.batch_per_robot
    );
    Ok(())
}
