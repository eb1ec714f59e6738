//! The coupling figure (the paper's Figure 3): states of different robots that the learned
//! representation puts close together. Anchor points are picked in the representation space
//! (farthest-point sampling over the first robot's encoded states, so they cover its gait); each
//! robot contributes its encoded state nearest to each anchor. Rows = robot instances, columns =
//! coupled groups.
use tiny_skia::{Color, Pixmap, PixmapPaint, Transform};

/// Index of the row of `rows [n, d]` nearest (Euclidean) to each anchor `[g, d]`.
pub fn nearest(anchors: &[f32], rows: &[f32], d: usize) -> Vec<usize> {
    anchors
        .chunks(d)
        .map(|a| {
            rows.chunks(d)
                .enumerate()
                .map(|(i, r)| {
                    (
                        i,
                        r.iter().zip(a).map(|(x, y)| (x - y).powi(2)).sum::<f32>(),
                    )
                })
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .map(|(i, _)| i)
                .expect("rows to choose from")
        })
        .collect()
}

/// `g` rows of `rows [n, d]` spread out by farthest-point sampling, starting from row 0.
pub fn farthest_points(rows: &[f32], d: usize, g: usize) -> Vec<usize> {
    let n = rows.len() / d;
    let dist = |i: usize, j: usize| -> f32 {
        (0..d)
            .map(|q| (rows[i * d + q] - rows[j * d + q]).powi(2))
            .sum()
    };
    let mut chosen = vec![0];
    let mut best: Vec<f32> = (0..n).map(|i| dist(i, 0)).collect();
    while chosen.len() < g.min(n) {
        let next = (0..n)
            .max_by(|&a, &b| best[a].total_cmp(&best[b]))
            .expect("rows");
        chosen.push(next);
        for (i, b) in best.iter_mut().enumerate() {
            *b = b.min(dist(i, next));
        }
    }
    chosen
}

/// Frames in a grid (`rows` of equal length), scaled by `scale`, with gaps.
pub fn grid(frames: &[Vec<Pixmap>], scale: f32, gap: u32) -> Option<Pixmap> {
    let (fw, fh) = frames.first()?.first().map(|f| (f.width(), f.height()))?;
    let (cw, ch) = ((fw as f32 * scale) as u32, (fh as f32 * scale) as u32);
    let cols = frames.iter().map(|r| r.len()).max()? as u32;
    let rows = frames.len() as u32;
    let mut out = Pixmap::new(cols * (cw + gap) + gap, rows * (ch + gap) + gap)?;
    out.fill(Color::from_rgba8(90, 90, 90, 255));
    for (r, row) in frames.iter().enumerate() {
        for (c, f) in row.iter().enumerate() {
            let (x, y) = (gap + c as u32 * (cw + gap), gap + r as u32 * (ch + gap));
            out.draw_pixmap(
                0,
                0,
                f.as_ref(),
                &PixmapPaint {
                    quality: tiny_skia::FilterQuality::Bicubic,
                    ..PixmapPaint::default()
                },
                Transform::from_row(scale, 0.0, 0.0, scale, x as f32, y as f32),
                None,
            );
        }
    }
    Some(out)
}

/// `grid` with a label column on the left, one label per row (text drawn with plotters).
pub fn labelled(grid: &Pixmap, rows: usize, labels: &[String], width: u32) -> Option<Pixmap> {
    use plotters::prelude::*;
    crate::plot::fonts();
    let h = grid.height();
    let mut buf = vec![255u8; (width * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, h)).into_drawing_area();
        let row_h = h as f32 / rows.max(1) as f32;
        for (r, label) in labels.iter().enumerate().take(rows) {
            let y = (r as f32 * row_h + row_h / 2.0) as i32 - 18;
            for (k, line) in label.split('\n').enumerate() {
                root.draw_text(
                    line,
                    &("sans-serif", 15).into_font().color(&BLACK),
                    (8, y + 20 * k as i32),
                )
                .ok()?;
            }
        }
        root.present().ok()?;
    }
    let mut out = Pixmap::new(width + grid.width(), h)?;
    out.fill(tiny_skia::Color::WHITE);
    for (i, px) in out.pixels_mut().iter_mut().enumerate() {
        let (x, y) = (
            i as u32 % (width + grid.width()),
            i as u32 / (width + grid.width()),
        );
        if x < width {
            let k = ((y * width + x) * 3) as usize;
            *px = tiny_skia::ColorU8::from_rgba(buf[k], buf[k + 1], buf[k + 2], 255).premultiply();
        }
    }
    out.draw_pixmap(
        width as i32,
        0,
        grid.as_ref(),
        &PixmapPaint::default(),
        Transform::identity(),
        None,
    );
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Anchors (0, 0) and (10, 10); robot rows at (9, 9), (0.5, −0.5), (20, 0): the first anchor
    /// couples with row 1, the second with row 0.
    #[test]
    fn nearest_neighbours_on_a_constructed_set() {
        let anchors = [0.0, 0.0, 10.0, 10.0];
        let rows = [9.0, 9.0, 0.5, -0.5, 20.0, 0.0];
        assert_eq!(nearest(&anchors, &rows, 2), vec![1, 0]);
    }

    #[test]
    fn farthest_points_cover_the_extremes() {
        let rows: Vec<f32> = (0..11).map(|i| i as f32).collect();
        assert_eq!(farthest_points(&rows, 1, 3), vec![0, 10, 5]);
    }
}
