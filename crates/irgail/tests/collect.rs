//! `irgail collect` on real MuJoCo: demonstrations and representation data with the documented
//! counts and provenance, readable back with the dataset loader; mismatched experts are refused.
use irgail_core::dataset;
use irgail_robots::sampling::Ball;
use irgail_robots::{Family, RobotConfig};
use std::process::Command;

fn irgail(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_irgail"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap()
}

#[test]
fn collect_writes_demonstrations_and_representation_data() {
    let root = std::env::temp_dir().join(format!("irgail-collect-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let (e1, e2, out) = (root.join("e1"), root.join("e2"), root.join("data"));
    for (dir, cfg) in [
        (&e1, "pole_length=2.5,gear=1.2"),
        (&e2, "pole_length=3,gear=1.4"),
    ] {
        let o = irgail(&[
            "train-expert",
            "--robot",
            "inverted_pendulum",
            "--config",
            cfg,
            "--steps",
            "8192",
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let experts = format!("{},{}", e1.display(), e2.display());
    let o = irgail(&[
        "collect",
        "--robot",
        "inverted_pendulum",
        "--experts",
        &experts,
        "--out",
        out.to_str().unwrap(),
        "--trajectories",
        "5",
        "--random-robots",
        "4",
        "--random-steps",
        "300",
        "--space-robots",
        "2",
        "--random-robot",
        "pole_length=4.5,gear=0.6",
        "--expert-repr-steps",
        "100",
        "--seed",
        "3",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (demos, h) = dataset::load(&out.join("demos.safetensors")).unwrap();
    assert_eq!(
        (
            h.family.as_str(),
            h.robots.len(),
            demos.obs_dim,
            demos.act_dim,
            demos.cfg_dim
        ),
        ("inverted_pendulum", 2, 4, 1, 2)
    );
    let episodes: std::collections::BTreeSet<_> = demos.episode.iter().collect();
    assert_eq!(episodes.len(), 5, "5 demonstrations in total");
    // Expert 0 gets 3 episodes, expert 1 gets 2; each episode ends (terminated or truncated).
    let per_robot = |r: u32| {
        demos
            .robot
            .iter()
            .zip(&demos.episode)
            .filter(|(x, _)| **x == r)
            .map(|(_, e)| e)
            .collect::<std::collections::BTreeSet<_>>()
            .len()
    };
    assert_eq!((per_robot(0), per_robot(1)), (3, 2));
    assert_eq!(
        demos
            .terminated
            .iter()
            .zip(&demos.truncated)
            .filter(|(a, b)| **a || **b)
            .count(),
        5
    );
    // Each row carries its robot's configuration.
    for (k, &r) in demos.robot.iter().enumerate() {
        let want = &h.robots[r as usize].config;
        assert!(
            (demos.c[2 * k] as f64 - want[0]).abs() < 1e-6
                && (demos.c[2 * k + 1] as f64 - want[1]).abs() < 1e-6
        );
    }
    let (repr, h) = dataset::load(&out.join("repr.safetensors")).unwrap();
    assert_eq!(repr.len(), (4 + 2 + 1) * 300 + 2 * 100);
    let ball = Ball::default_for(Family::InvertedPendulum);
    for src in &h.robots[..4] {
        assert_eq!(src.policy_kind, "random");
        assert!(
            ball.contains(&RobotConfig::new(Family::InvertedPendulum, src.config.clone()).unwrap())
        );
    }
    // The two robots from the whole configuration space, drawn with seed + 1.
    let space = Ball::sample_space(Family::InvertedPendulum, 2, 4).unwrap();
    for (src, want) in h.robots[4..6].iter().zip(&space) {
        assert_eq!(src.policy_kind, "random");
        assert_eq!(src.config, want.values());
    }
    // The robot named with --random-robot (e.g. a target), then the experts.
    assert_eq!(
        (
            h.robots[6].policy_kind.as_str(),
            h.robots[6].config.as_slice()
        ),
        ("random", &[4.5, 0.6][..])
    );
    assert_eq!(h.robots[7].policy_kind, "expert");
    // s_next of a non-final step is the next row's s.
    let od = repr.obs_dim;
    assert_eq!(&repr.s_next[..od], &repr.s[od..2 * od]);
    // train-repr on that data, killed after a checkpoint and resumed: every step logged once.
    let rep = root.join("repr");
    let r = rep.to_str().unwrap().to_string();
    let d = out.to_str().unwrap().to_string();
    let args = [
        "train-repr",
        "--data",
        &d,
        "--out",
        &r,
        "--set",
        "steps=160",
        // The settings that read the header: the family's bounds and the policy kinds.
        "--set",
        "c_scaling=space",
        "--set",
        "mine_rows=random",
        "--checkpoint-every",
        "40",
        "--quiet",
    ];
    let mut child = Command::new(env!("CARGO_BIN_EXE_irgail"))
        .args(args)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    loop {
        let meta = std::fs::read_to_string(rep.join("checkpoint.json")).unwrap_or_default();
        let step = serde_json::from_str::<serde_json::Value>(&meta)
            .ok()
            .and_then(|v| v["trainer"]["step"].as_u64())
            .unwrap_or(0);
        if step >= 80 {
            break;
        }
        assert!(start.elapsed().as_secs() < 300, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let o = irgail(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let steps: Vec<usize> = std::fs::read_to_string(rep.join("losses.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(steps, (1..=160).collect::<Vec<_>>());
    // The resumed run is the uninterrupted one, bit for bit.
    let whole = root.join("repr_whole");
    let w = whole.to_str().unwrap().to_string();
    let mut uninterrupted = args.to_vec();
    uninterrupted[4] = &w;
    let o = irgail(&uninterrupted);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let weights = |d: &std::path::Path| std::fs::read(d.join("repr.safetensors")).unwrap();
    assert!(
        weights(&rep) == weights(&whole),
        "the resumed representation differs"
    );
    let inv: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("invariance.json")).unwrap())
            .unwrap();
    assert!(
        inv["r2_c_from_state"].as_f64().unwrap().is_finite()
            && inv["rec_state"].as_f64().unwrap() >= 0.0
    );
    // With mine_rows=random the report also probes the random robots' held-out rows alone:
    // fewer than all (the expert's are left out), and some.
    let (all_rows, random_rows) = (
        inv["holdout_transitions"].as_u64().unwrap(),
        inv["random_rows"]["transitions"].as_u64().unwrap(),
    );
    assert!(
        0 < random_rows && random_rows < all_rows,
        "{random_rows} of {all_rows}"
    );
    assert!(inv["random_rows"]["r2_c_from_mean_z_state"]
        .as_f64()
        .unwrap()
        .is_finite());
    // A checkpoint written before a setting existed (its field missing) resumes as that
    // setting's default; a different value of it is refused.
    let ck = rep.join("checkpoint.json");
    let mut meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ck).unwrap()).unwrap();
    let cfg = meta["trainer"]["cfg"].as_object_mut().unwrap();
    for field in ["hsic", "hsic_codes", "hsic_kernel"] {
        assert!(cfg.remove(field).is_some(), "{field} in the checkpoint");
    }
    std::fs::write(&ck, serde_json::to_string(&meta).unwrap()).unwrap();
    let o = irgail(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let changed = [&args[..], &["--set", "hsic=1"]].concat();
    let o = irgail(&changed);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("holds a different run"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A setting that acts after the last step (the per-robot alignment) resumes the finished
    // run instead of refusing it: the same networks (reconstruction to every digit, no step
    // trained again), the codes aligned to the 7 random-policy robots and the 2 experts' robots
    // (from the TPIL negatives).
    let before: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("invariance.json")).unwrap())
            .unwrap();
    let aligned = [&args[..], &["--set", "align_robots=true"]].concat();
    let o = irgail(&aligned);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("invariance.json")).unwrap())
            .unwrap();
    assert_eq!(after["aligned_robots"], 9, "{after}");
    assert!(before.get("aligned_robots").is_none());
    for k in ["rec_state", "rec_action", "dynamics", "r2_c_from_state"] {
        assert_eq!(after[k], before[k], "{k}");
    }
    let logged = std::fs::read_to_string(rep.join("losses.csv")).unwrap();
    assert_eq!(logged.lines().count(), 161, "no step trained again");
    // c was scaled to the family's space: lower bounds to 0, ranges to 1.
    let repr_meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("repr.json")).unwrap()).unwrap();
    let c_norm = &repr_meta["trainer"]["norm"][2];
    let spec = Family::InvertedPendulum.params();
    for (k, p) in spec.iter().enumerate() {
        let (m, s) = (
            c_norm["mean"][k].as_f64().unwrap(),
            c_norm["std"][k].as_f64().unwrap(),
        );
        assert!(
            (m - p.low).abs() < 1e-6 && (s - (p.high - p.low)).abs() < 1e-6,
            "{c_norm}"
        );
    }
    // An expert of another family is refused.
    let o = irgail(&[
        "collect",
        "--robot",
        "hopper",
        "--experts",
        &experts,
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("was trained on inverted_pendulum"),
        "{err}"
    );
    std::fs::remove_dir_all(&root).unwrap();
}
