//! The pipeline's stages called as a library (no binary, no stdout): each typed config goes in,
//! each stage's typed output comes back and agrees with the files it wrote. Real MuJoCo,
//! InvertedPendulum, small budgets.
use irgail::collect::{self, CollectArgs};
use irgail::imitate::{self, ImitateArgs, LatentInput};
use irgail::train_expert::{self, TrainExpertArgs};
use irgail::train_repr::{self, TrainReprArgs};
use irgail::RobotArgs;
use irgail_core::dataset;
use irgail_learn::imitation::Method;
use irgail_robots::{Family, ObsMode};

fn robot(config: &str) -> RobotArgs {
    RobotArgs {
        robot: Family::InvertedPendulum,
        config: config.into(),
        obs: ObsMode::Angle,
    }
}

#[test]
fn expert_collect_representation_and_imitation_return_what_they_wrote() {
    let root = std::env::temp_dir().join(format!("irgail-stages-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let mut experts = Vec::new();
    for (k, config) in ["pole_length=1.5,gear=1.2", "pole_length=2,gear=0.8"]
        .into_iter()
        .enumerate()
    {
        let dir = root.join(format!("expert_{k}"));
        let e = train_expert::train(
            &TrainExpertArgs {
                robot: robot(config),
                steps: 30_000,
                seed: 1 + k as u64,
                out: dir.clone(),
                preset: "default".into(),
                ppo_config: None,
                sets: vec![],
                checkpoint_every: 10,
                quiet: true,
            },
            None,
        )
        .unwrap();
        // 15 rollouts of 2048 steps: the first 2048-step rollout past 30 000.
        assert_eq!(e.steps, 30_720);
        assert_eq!(e.family, Family::InvertedPendulum);
        assert!(e.dir.join("policy.safetensors").exists());
        experts.push(dir);
    }

    let data = collect::collect(&CollectArgs {
        robot: Family::InvertedPendulum,
        obs: ObsMode::Angle,
        experts: experts.clone(),
        out: root.join("data"),
        trajectories: 5,
        random_robots: 3,
        random_steps: 200,
        space_robots: 0,
        extra_robots: vec![],
        expert_repr_steps: 100,
        negative_steps: 100,
        seed: 0,
    })
    .unwrap();
    // 5 demonstrations over 2 experts: 3 and 2.
    let episodes: Vec<usize> = data.experts.iter().map(|e| e.episodes).collect();
    assert_eq!(episodes, [3, 2]);
    assert_eq!(data.demo_episodes, 5);
    // Experts trained this long balance (the return is the episode length, 1000 at most).
    for e in &data.experts {
        assert!(
            e.return_mean >= 500.0,
            "demonstration return {}",
            e.return_mean
        );
    }
    let (demos, _) = dataset::load(&data.demos).unwrap();
    assert_eq!(demos.len(), data.demo_transitions);
    let (repr, header) = dataset::load(&data.repr).unwrap();
    assert_eq!(repr.len(), data.repr_transitions);
    assert_eq!(data.random_robots, 3);
    assert_eq!(data.repr_experts, 2);
    assert_eq!(header.robots.len(), 3 + 2);
    assert_eq!(data.repr_transitions, 3 * 200 + 2 * 100);

    let rep = train_repr::train(&TrainReprArgs {
        data: root.join("data"),
        out: root.join("repr"),
        sets: vec!["steps=40".into()],
        seed: 1,
        checkpoint_every: 20,
        quiet: true,
    })
    .unwrap();
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("repr/invariance.json")).unwrap())
            .unwrap();
    assert_eq!(
        written["holdout_transitions"].as_u64(),
        Some(rep.holdout_transitions as u64)
    );
    assert!(rep.holdout_transitions > 0 && rep.rec_state.is_finite());

    // Three tries of the representation: try 0 is the single-seed one, each try's record is its
    // own selection report, the chosen try is `choose`'s and its files are the directory's.
    use irgail::repr_tries;
    let tries_args = TrainReprArgs {
        data: root.join("data"),
        out: root.join("repr_tries"),
        sets: vec!["steps=40".into()],
        seed: 1,
        checkpoint_every: 20,
        quiet: true,
    };
    let t = repr_tries::train(&tries_args, 3)
        .unwrap()
        .expect("three tries");
    assert_eq!(
        t.tries.iter().map(|x| x.seed).collect::<Vec<_>>(),
        [1, 1001, 2001]
    );
    let json = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    for (k, x) in t.tries.iter().enumerate() {
        let sel = json(root.join(format!("repr_tries/try_{k}/selection.json")));
        assert_eq!(
            sel["r2_c_from_mean_z_state"].as_f64(),
            Some(x.r2_c_from_mean_z_state)
        );
        assert_eq!(
            sel["r2_c_from_mean_z_action"].as_f64(),
            Some(x.r2_c_from_mean_z_action)
        );
        let rec = sel["rec_state"].as_f64().unwrap() + sel["rec_action"].as_f64().unwrap();
        assert_eq!(rec, x.reconstruction);
        // The selection probes are not the reported ones.
        let inv = json(root.join(format!("repr_tries/try_{k}/invariance.json")));
        assert_ne!(sel["r2_c_from_mean_z_state"], inv["r2_c_from_mean_z_state"]);
    }
    assert_eq!(t.chosen, repr_tries::choose(&t.tries));
    let chosen = root.join(format!("repr_tries/try_{}", t.chosen));
    for f in [
        "repr.safetensors",
        "repr.json",
        "losses.csv",
        "invariance.json",
    ] {
        assert_eq!(
            std::fs::read(root.join("repr_tries").join(f)).unwrap(),
            std::fs::read(chosen.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_eq!(
        std::fs::read(root.join("repr_tries/try_0/repr.safetensors")).unwrap(),
        std::fs::read(root.join("repr/repr.safetensors")).unwrap(),
        "try 0 is the single-seed representation"
    );
    let on_disk: repr_tries::Tries =
        serde_json::from_value(json(root.join("repr_tries/tries.json"))).unwrap();
    assert_eq!(on_disk, t);
    // Finished tries are found, not retrained.
    let stamp = |k: usize| {
        std::fs::metadata(root.join(format!("repr_tries/try_{k}/repr.safetensors")))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = (0..3).map(stamp).collect();
    assert_eq!(repr_tries::train(&tries_args, 3).unwrap(), Some(t));
    assert_eq!((0..3).map(stamp).collect::<Vec<_>>(), before);
    assert!(repr_tries::train(&tries_args, 0).is_err());
    assert!(repr_tries::train(&tries_args, 9).is_err());

    let args = ImitateArgs {
        method: Method::Irgail,
        robot: robot("pole_length=1.75,gear=1"),
        data: root.join("data"),
        repr: Some(root.join("repr")),
        steps: 4096,
        seed: 1,
        out: root.join("run"),
        preset: "default".into(),
        sets: vec![],
        disc_sets: vec![],
        latent: LatentInput::Sample,
        encode: irgail_learn::imitation::EncodedParts::Both,
        confuse_domains: false,
        eval_episodes: 3,
        checkpoint_every: 10,
        quiet: true,
    };
    let run = imitate::train(&args, None).unwrap();
    assert_eq!((run.steps, run.returns.len()), (4096, 3));
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("run/result.json")).unwrap())
            .unwrap();
    assert_eq!(written["return_mean"].as_f64(), Some(run.return_mean));

    // --confuse-domains: the same IR-GAIL run with TPIL's domain head (2 expert robots + the
    // learner's: 3 classes) trained on the negatives; GAIL refuses the flag.
    let confused = ImitateArgs {
        out: root.join("run_confused"),
        confuse_domains: true,
        ..args.clone()
    };
    imitate::train(&confused, None).unwrap();
    let t = candle_core::safetensors::load(
        root.join("run_confused/checkpoint.safetensors"),
        &candle_core::Device::Cpu,
    )
    .unwrap();
    assert_eq!(t["disc.domain_head.0.weight"].dims()[0], 3);
    assert!(!candle_core::safetensors::load(
        root.join("run/checkpoint.safetensors"),
        &candle_core::Device::Cpu
    )
    .unwrap()
    .contains_key("disc.domain_head.0.weight"));
    let log = std::fs::read_to_string(root.join("run_confused/progress.csv")).unwrap();
    let col = log
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "domain_loss")
        .unwrap();
    let first: f64 = log
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(col)
        .unwrap()
        .parse()
        .unwrap();
    // Cross-entropy over 3 classes starts near ln 3 = 1.10.
    assert!((first - 3f64.ln()).abs() < 0.5, "domain loss {first}");
    let gail = ImitateArgs {
        method: Method::Gail,
        repr: None,
        out: root.join("run_gail_confused"),
        ..confused
    };
    let e = imitate::train(&gail, None).unwrap_err().to_string();
    assert!(e.contains("--confuse-domains") && e.contains("gail"), "{e}");

    // Two tries: the chosen one is the lowest discriminator accuracy, its files are the run's.
    use irgail::imitation_tries;
    let two = ImitateArgs {
        out: root.join("run_tries"),
        ..args.clone()
    };
    let r = imitation_tries::train(&two, 2, None).unwrap();
    let t: imitation_tries::Tries =
        serde_json::from_str(&std::fs::read_to_string(root.join("run_tries/tries.json")).unwrap())
            .unwrap();
    assert_eq!(
        t.tries.iter().map(|x| x.seed).collect::<Vec<_>>(),
        [1, 1001]
    );
    let scores: Vec<f64> = (0..2)
        .map(|k| {
            imitation_tries::confusion_score(&root.join(format!("run_tries/try_{k}/progress.csv")))
                .unwrap()
        })
        .collect();
    assert_eq!(t.tries.iter().map(|x| x.score).collect::<Vec<_>>(), scores);
    assert_ne!(scores[0], scores[1], "two seeds should differ");
    let want = if scores[1] < scores[0] { 1 } else { 0 };
    assert_eq!(t.chosen, want);
    let chosen = root.join(format!("run_tries/try_{want}"));
    for f in ["result.json", "progress.csv", "policy.safetensors"] {
        assert_eq!(
            std::fs::read(root.join("run_tries").join(f)).unwrap(),
            std::fs::read(chosen.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_eq!(r.seed, [1, 1001][want]);
    // Try 0 is the single-seed run itself.
    assert_eq!(t.tries[0].return_mean, run.return_mean);
    // Finished: found, not retrained.
    let again = imitation_tries::train(&two, 2, None).unwrap();
    assert_eq!(again.return_mean, r.return_mean);
    assert!(imitation_tries::train(&two, 9, None).is_err());
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn an_expert_of_several_tries_is_the_best_of_them_and_is_not_retrained() {
    use irgail::best_of;
    let root = std::env::temp_dir().join(format!("irgail-best-of-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let args = TrainExpertArgs {
        robot: robot("pole_length=1.5"),
        steps: 8192,
        seed: 7,
        out: root.join("expert"),
        preset: "default".into(),
        ppo_config: None,
        sets: vec![],
        checkpoint_every: 10,
        quiet: true,
    };
    let t = best_of::train(&args, 3, 3, None)
        .unwrap()
        .expect("three tries");
    let seeds: Vec<u64> = t.tries.iter().map(|x| x.seed).collect();
    assert_eq!(seeds, vec![7, 1007, 2007]);
    assert_eq!(t.episodes, 3);
    // Each try's return, evaluated again from its own directory, is what was recorded, and
    // the chosen one is the largest.
    let again: Vec<f64> = (0..3)
        .map(|k| {
            best_of::selection_return(&args.out.join(format!("try_{k}")), ObsMode::Angle, 3)
                .unwrap()
        })
        .collect();
    let recorded: Vec<f64> = t.tries.iter().map(|x| x.selection_return).collect();
    assert_eq!(again, recorded);
    let best = recorded.iter().cloned().fold(f64::MIN, f64::max);
    assert_eq!(recorded[t.chosen], best);
    assert!(
        recorded.iter().any(|r| *r != best),
        "three seeds after 8192 steps should differ: {recorded:?}"
    );
    // The expert directory holds the chosen try's policy and provenance, and tries.json.
    let chosen = args.out.join(format!("try_{}", t.chosen));
    for f in [
        "policy.safetensors",
        "policy.json",
        "run.json",
        "progress.csv",
    ] {
        assert_eq!(
            std::fs::read(args.out.join(f)).unwrap(),
            std::fs::read(chosen.join(f)).unwrap(),
            "{f}"
        );
    }
    let e = irgail::expert::load_dir(&args.out).unwrap();
    assert_eq!(e.run.seed, seeds[t.chosen]);
    let on_disk: best_of::Tries =
        serde_json::from_str(&std::fs::read_to_string(args.out.join("tries.json")).unwrap())
            .unwrap();
    assert_eq!(on_disk, t);
    // Run again: every try is finished, nothing is retrained, the same one is chosen.
    let stamp = |k: usize| {
        std::fs::metadata(args.out.join(format!("try_{k}/checkpoint.safetensors")))
            .unwrap()
            .modified()
            .unwrap()
    };
    let before: Vec<_> = (0..3).map(stamp).collect();
    let t2 = best_of::train(&args, 3, 3, None).unwrap().unwrap();
    assert_eq!(t2, t);
    assert_eq!((0..3).map(stamp).collect::<Vec<_>>(), before);
    // One try is the plain expert in the directory itself.
    let one = TrainExpertArgs {
        out: root.join("single"),
        ..args.clone()
    };
    assert!(best_of::train(&one, 1, 3, None).unwrap().is_none());
    assert_eq!(
        std::fs::read(one.out.join("policy.safetensors")).unwrap(),
        std::fs::read(args.out.join("try_0/policy.safetensors")).unwrap(),
        "try 0 is the single-seed expert"
    );
    assert!(!one.out.join("tries.json").exists());
    assert!(best_of::train(&args, 0, 3, None).is_err());
    let _ = std::fs::remove_dir_all(&root);
}
