//! Pictures of robots without a GPU or display: the MuJoCo model's geoms (capsules, spheres,
//! cylinders, boxes, the floor plane) projected orthographically onto the robot's plane of motion
//! and rasterised with tiny-skia.
//!
//! Side view (x right, z up) for every family but Swimmer, which moves in the horizontal plane
//! and is drawn from above (x right, y up). The scale (pixels per metre) and the visible window
//! are fixed per family, so robots of different sizes drawn side by side are comparable. The
//! window follows the root body horizontally for the locomotion robots; the pendulums' window is
//! fixed on the rail.
use crate::{Family, RobotEnv, RobotError, RobotState};
use tiny_skia::{Color, FillRule, LineCap, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

/// Pixels per metre, and the window of a family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Scale.
    pub px_per_m: f64,
    /// Window width in metres.
    pub width_m: f64,
    /// Lowest visible height (or y for the top view), metres.
    pub bottom_m: f64,
    /// Highest visible height, metres.
    pub top_m: f64,
    /// Top view (x, y) instead of side view (x, z).
    pub top_view: bool,
    /// Centre the window on the root body's x.
    pub follow: bool,
}

impl View {
    /// The fixed view of a family: big enough for its largest configuration.
    pub fn of(family: Family) -> Self {
        let (width_m, bottom_m, top_m, top_view, follow) = match family {
            Family::InvertedPendulum => (4.0, -0.5, 3.3, false, false),
            Family::InvertedDoublePendulum => (5.0, -0.5, 4.0, false, false),
            Family::Hopper => (5.0, -0.3, 4.2, false, true),
            Family::Walker2d => (4.0, -0.3, 3.2, false, true),
            Family::HalfCheetah => (5.0, -0.4, 2.2, false, true),
            Family::Swimmer => (7.0, -2.5, 2.5, true, true),
        };
        Self {
            px_per_m: 100.0,
            width_m,
            bottom_m,
            top_m,
            top_view,
            follow,
        }
    }

    /// Image size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (
            (self.width_m * self.px_per_m).round() as u32,
            ((self.top_m - self.bottom_m) * self.px_per_m).round() as u32,
        )
    }

    /// Pixel coordinates of world point `p` with the window centred on x = `centre_x`.
    pub fn project(&self, centre_x: f64, p: [f64; 3]) -> (f32, f32) {
        let up = if self.top_view { p[1] } else { p[2] };
        let u = (p[0] - centre_x + self.width_m / 2.0) * self.px_per_m;
        let v = (self.top_m - up) * self.px_per_m;
        (u as f32, v as f32)
    }
}

/// Colour of the robot's k-th geom: a fixed palette, so that the same part has the same colour
/// on every instance of a family.
pub fn geom_colour(k: usize) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 8] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [23, 190, 207],
    ];
    PALETTE[k % PALETTE.len()]
}

/// Background and floor colours.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// The floor (below z = 0 in side views).
pub const FLOOR: [u8; 3] = [205, 205, 205];

/// A geom as drawn: its type and shape in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A segment with round ends (capsule) or flat ends (cylinder), radius in metres.
    Segment {
        /// End points.
        a: [f64; 3],
        /// End points.
        b: [f64; 3],
        /// Radius.
        radius: f64,
        /// Round (capsule) or flat (cylinder) ends.
        round: bool,
    },
    /// A sphere (ellipsoids are drawn as their largest sphere).
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// A box: its 8 corners.
    Box {
        /// Corners.
        corners: Vec<[f64; 3]>,
    },
    /// The floor plane.
    Plane,
}

/// The shapes of `env`'s geoms in its current (forwarded) state, in geom order.
pub fn shapes(env: &RobotEnv) -> Vec<Shape> {
    let (m, d) = (env.model(), env.data());
    let (types, sizes) = (m.geom_type(), m.geom_size());
    let (pos, mat) = (d.geom_xpos(), d.geom_xmat());
    (0..types.len())
        .map(|g| {
            let (p, r, s) = (pos[g], mat[g], sizes[g]);
            // Column k of the row-major rotation matrix is the geom's k-th axis in world frame.
            let axis = |k: usize| [r[k], r[3 + k], r[6 + k]];
            let at = |c: [f64; 3], w: f64| [p[0] + w * c[0], p[1] + w * c[1], p[2] + w * c[2]];
            match types[g] as i32 {
                0 => Shape::Plane,
                2 => Shape::Sphere {
                    centre: p,
                    radius: s[0],
                },
                4 => Shape::Sphere {
                    centre: p,
                    radius: s[0].max(s[1]).max(s[2]),
                },
                3 | 5 => Shape::Segment {
                    a: at(axis(2), -s[1]),
                    b: at(axis(2), s[1]),
                    radius: s[0],
                    round: types[g] as i32 == 3,
                },
                _ => {
                    let mut corners = Vec::with_capacity(8);
                    for sx in [-1.0, 1.0] {
                        for sy in [-1.0, 1.0] {
                            for sz in [-1.0, 1.0] {
                                let (ax, ay, az) = (axis(0), axis(1), axis(2));
                                corners.push([
                                    p[0] + sx * s[0] * ax[0]
                                        + sy * s[1] * ay[0]
                                        + sz * s[2] * az[0],
                                    p[1] + sx * s[0] * ax[1]
                                        + sy * s[1] * ay[1]
                                        + sz * s[2] * az[1],
                                    p[2] + sx * s[0] * ax[2]
                                        + sy * s[1] * ay[2]
                                        + sz * s[2] * az[2],
                                ]);
                            }
                        }
                    }
                    Shape::Box { corners }
                }
            }
        })
        .collect()
}

/// The x on which the window is centred for `env`'s current state.
pub fn centre_x(env: &RobotEnv, view: &View) -> f64 {
    if view.follow {
        env.data().xpos()[1][0]
    } else {
        0.0
    }
}

fn paint(rgb: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(rgb[0], rgb[1], rgb[2], 255));
    p.anti_alias = true;
    p
}

fn convex_hull(mut pts: Vec<(f32, f32)>) -> Vec<(f32, f32)> {
    pts.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    let cross = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f32, f32)> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f32, f32)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// Draws `env` in `state` (set exactly, as `set_state` does) onto a new image of the family's
/// view.
pub fn render(env: &mut RobotEnv, state: &RobotState) -> Result<Pixmap, RobotError> {
    env.set_state(state)?;
    Ok(render_current(env))
}

/// Draws `env`'s current state.
pub fn render_current(env: &RobotEnv) -> Pixmap {
    let view = View::of(env.family());
    let (w, h) = view.size();
    let mut pm = Pixmap::new(w, h).expect("non-empty image");
    pm.fill(Color::from_rgba8(
        BACKGROUND[0],
        BACKGROUND[1],
        BACKGROUND[2],
        255,
    ));
    let cx = centre_x(env, &view);
    let shapes = shapes(env);
    if !view.top_view && shapes.contains(&Shape::Plane) {
        let (_, floor_v) = view.project(cx, [0.0, 0.0, 0.0]);
        if let Some(r) = Rect::from_xywh(0.0, floor_v, w as f32, (h as f32 - floor_v).max(1.0)) {
            pm.fill_rect(r, &paint(FLOOR), Transform::identity(), None);
        }
    }
    // Far geoms first: in a side view depth is y (Gymnasium's cameras look along +y).
    let depth = |s: &Shape| -> f64 {
        if view.top_view {
            return 0.0;
        }
        match s {
            Shape::Segment { a, b, .. } => -(a[1] + b[1]) / 2.0,
            Shape::Sphere { centre, .. } => -centre[1],
            Shape::Box { corners } => -corners.iter().map(|c| c[1]).sum::<f64>() / 8.0,
            Shape::Plane => f64::INFINITY,
        }
    };
    let mut order: Vec<usize> = (0..shapes.len()).collect();
    order.sort_by(|&i, &j| depth(&shapes[j]).total_cmp(&depth(&shapes[i])));
    let k = view.px_per_m as f32;
    for &g in &order {
        let colour = paint(geom_colour(g));
        match &shapes[g] {
            Shape::Plane => {}
            Shape::Segment {
                a,
                b,
                radius,
                round,
            } => {
                let (pa, pb) = (view.project(cx, *a), view.project(cx, *b));
                let mut pb_ = PathBuilder::new();
                pb_.move_to(pa.0, pa.1);
                // A zero-length segment still needs a path of two points to get its caps.
                pb_.line_to(pb.0 + 1e-3, pb.1);
                if let Some(path) = pb_.finish() {
                    let stroke = Stroke {
                        width: (2.0 * *radius as f32 * k).max(1.0),
                        line_cap: if *round {
                            LineCap::Round
                        } else {
                            LineCap::Butt
                        },
                        ..Stroke::default()
                    };
                    pm.stroke_path(&path, &colour, &stroke, Transform::identity(), None);
                }
            }
            Shape::Sphere { centre, radius } => {
                let c = view.project(cx, *centre);
                if let Some(path) =
                    PathBuilder::from_circle(c.0, c.1, (*radius as f32 * k).max(0.5))
                {
                    pm.fill_path(
                        &path,
                        &colour,
                        FillRule::Winding,
                        Transform::identity(),
                        None,
                    );
                }
            }
            Shape::Box { corners } => {
                let hull = convex_hull(corners.iter().map(|c| view.project(cx, *c)).collect());
                let mut pb_ = PathBuilder::new();
                for (i, p) in hull.iter().enumerate() {
                    if i == 0 {
                        pb_.move_to(p.0, p.1);
                    } else {
                        pb_.line_to(p.0, p.1);
                    }
                }
                pb_.close();
                if let Some(path) = pb_.finish() {
                    pm.fill_path(
                        &path,
                        &colour,
                        FillRule::Winding,
                        Transform::identity(),
                        None,
                    );
                }
            }
        }
    }
    pm
}

/// Frames side by side in one image (a filmstrip), with a gap of `gap` pixels.
pub fn strip(frames: &[Pixmap], gap: u32) -> Option<Pixmap> {
    let h = frames.iter().map(|f| f.height()).max()?;
    let w: u32 = frames.iter().map(|f| f.width()).sum::<u32>() + gap * (frames.len() as u32 - 1);
    let mut out = Pixmap::new(w, h)?;
    out.fill(Color::from_rgba8(255, 255, 255, 255));
    let mut x = 0;
    for f in frames {
        out.draw_pixmap(
            x as i32,
            0,
            f.as_ref(),
            &tiny_skia::PixmapPaint::default(),
            Transform::identity(),
            None,
        );
        x += f.width() + gap;
    }
    Some(out)
}

/// The RGB colour of pixel (u, v).
pub fn pixel(pm: &Pixmap, u: u32, v: u32) -> [u8; 3] {
    let p = pm.pixel(u, v).expect("inside the image").demultiply();
    [p.red(), p.green(), p.blue()]
}
