//! Rendering: robot pixels lie where the geometry says, at the family's fixed scale.
use irgail_robots::render::{self, Shape, View, BACKGROUND};
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv};

/// The pole: the segment reaching highest.
fn pole(env: &RobotEnv) -> (usize, [f64; 3], [f64; 3]) {
    render::shapes(env)
        .into_iter()
        .enumerate()
        .filter_map(|(g, s)| match s {
            Shape::Segment { a, b, .. } => Some((g, a, b)),
            _ => None,
        })
        .max_by(|x, y| x.2[2].max(x.1[2]).total_cmp(&y.2[2].max(y.1[2])))
        .unwrap()
}

#[test]
fn the_pendulum_is_drawn_where_its_pole_is_and_scales_with_it() {
    for (factor, expect_top) in [(1.0, 0.6), (2.0, 1.2)] {
        let config =
            RobotConfig::parse(Family::InvertedPendulum, &format!("pole_length={factor}")).unwrap();
        let mut env = RobotEnv::new(&config, ObsMode::Angle).unwrap();
        let state = env.init_state();
        let img = render::render(&mut env, &state).unwrap();
        let view = View::of(Family::InvertedPendulum);
        assert_eq!((img.width(), img.height()), view.size());
        let (g, a, b) = pole(&env);
        let top = a[2].max(b[2]);
        // Upright pole of length 0.6 × factor above the cart (Gymnasium's pole: 0 → 0.6 m).
        assert!((top - expect_top).abs() < 1e-6, "pole top {top}");
        let colour = render::geom_colour(g);
        // Pixels along the pole's axis (x = 0): 100 px per metre, window 4 m wide, top at 3.3 m.
        for z in [0.25 * top, 0.5 * top, 0.9 * top] {
            let (u, v) = (200, ((3.3 - z) * 100.0).round() as u32);
            assert_eq!(render::pixel(&img, u, v), colour, "pole pixel at z = {z}");
        }
        // Beside the pole (0.3 m away) and above its top (radius 0.049 m + 0.1 m): background.
        let v_mid = ((3.3 - 0.5 * top) * 100.0).round() as u32;
        assert_eq!(render::pixel(&img, 230, v_mid), BACKGROUND);
        let v_above = ((3.3 - top - 0.15) * 100.0).round() as u32;
        assert_eq!(render::pixel(&img, 200, v_above), BACKGROUND);
    }
}

#[test]
fn a_hopper_torso_lies_where_its_end_points_project() {
    let config = RobotConfig::default_for(Family::Hopper);
    let mut env = RobotEnv::new(&config, ObsMode::Angle).unwrap();
    let state = env.init_state();
    let img = render::render(&mut env, &state).unwrap();
    let view = View::of(Family::Hopper);
    // Gymnasium's torso: a capsule from z = 1.45 to 1.05 at x = 0, radius 0.05.
    let shapes = render::shapes(&env);
    let (g, a, b) = shapes
        .iter()
        .enumerate()
        .find_map(|(g, s)| match s {
            Shape::Segment { a, b, .. } if (a[2].max(b[2]) - 1.45).abs() < 1e-9 => {
                Some((g, *a, *b))
            }
            _ => None,
        })
        .expect("a segment ending at z = 1.45");
    assert!((a[2].min(b[2]) - 1.05).abs() < 1e-9 && a[0].abs() < 1e-9);
    let cx = render::centre_x(&env, &view);
    // Just inside both ends (the thigh, radius 0.05, joins at 1.05 and is drawn over it) and the middle.
    for p in [[0.0, 0.0, 1.42], [0.0, 0.0, 1.13], [0.0, 0.0, 1.25]] {
        let (u, v) = view.project(cx, p);
        assert_eq!(
            render::pixel(&img, u.round() as u32, v.round() as u32),
            render::geom_colour(g),
            "torso pixel at {p:?}"
        );
    }
    // Below the floor line: floor colour; far above the robot: background.
    let (u, v) = view.project(cx, [1.5, 0.0, -0.1]);
    assert_eq!(render::pixel(&img, u as u32, v as u32), render::FLOOR);
    let (u, v) = view.project(cx, [1.5, 0.0, 3.0]);
    assert_eq!(render::pixel(&img, u as u32, v as u32), BACKGROUND);
}

#[test]
fn every_family_renders_its_largest_robot_inside_the_window() {
    for family in Family::ALL {
        let high: Vec<String> = family
            .params()
            .iter()
            .map(|p| format!("{}={}", p.name, p.high))
            .collect();
        let config = RobotConfig::parse(family, &high.join(",")).unwrap();
        let mut env = RobotEnv::new(&config, ObsMode::Angle).unwrap();
        let state = env.init_state();
        let img = render::render(&mut env, &state).unwrap();
        let view = View::of(family);
        let cx = render::centre_x(&env, &view);
        for s in render::shapes(&env) {
            if let Shape::Segment { a, b, .. } = s {
                for p in [a, b] {
                    let (u, v) = view.project(cx, p);
                    let inside =
                        u >= 0.0 && v >= 0.0 && u < img.width() as f32 && v < img.height() as f32;
                    // The pendulums' rail is longer than the window on purpose.
                    let rail = matches!(
                        family,
                        Family::InvertedPendulum | Family::InvertedDoublePendulum
                    ) && (a[2] - b[2]).abs() < 1e-9
                        && a[2].abs() < 1e-9;
                    assert!(
                        inside || rail,
                        "{family}: {p:?} at ({u}, {v}) outside the image"
                    );
                }
            }
        }
    }
}
