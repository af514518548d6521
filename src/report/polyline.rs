//! Polylines drawn at the plot's pixel resolution: of a line's samples (already mapped to pixels)
//! keep only those that change the drawing. Per pixel column the first, lowest, highest and last
//! sample survive (so no peak is lost and a line has at most 4 points per column), then points
//! that lie within [`TOLERANCE_PX`] of the straight segment between their kept neighbours are
//! dropped. Non-finite samples are gaps: the line is split there into runs drawn separately.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::{Cartesian2d, ChartContext, DrawingBackend};

/// How far (px) a dropped point may lie from the segment drawn instead of it: a quarter of the
/// plots' 2-px line width, and half of the up to one pixel by which plotters' rounding to whole
/// pixels already moves every point.
pub(super) const TOLERANCE_PX: f64 = 0.5;

/// Most points one straight segment may replace (bounds the work of the simplification).
const MAX_RUN: usize = 256;

/// The indices of `px` (points in pixel space, in drawing order) to draw, per run of finite
/// points: a non-finite coordinate ends a run and is never drawn. A run of 1 point stays 1 point.
pub(super) fn pixel_runs(px: &[(f64, f64)]) -> Vec<Vec<usize>> {
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 0..=px.len() {
        let finite = px.get(i).is_some_and(|(x, y)| x.is_finite() && y.is_finite());
        if !finite {
            if i > start {
                runs.push(simplify(px, &column_extremes(px, start, i)));
            }
            start = i + 1;
        }
    }
    runs
}

/// The data points `(x, y)` of a line worth drawing on `chart`, per run: [`pixel_runs`] of the
/// pixels plotters draws them at (it rounds every point to a whole backend pixel), so every
/// dropped point lies within [`TOLERANCE_PX`] of the line drawn without it.
pub(super) fn chart_runs<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    points: impl IntoIterator<Item = (f64, f64)>,
) -> Vec<Vec<(f64, f64)>> {
    let points: Vec<(f64, f64)> = points.into_iter().collect();
    let px: Vec<(f64, f64)> = points
        .iter()
        .map(|&(x, y)| {
            if x.is_finite() && y.is_finite() {
                let (a, b) = chart.backend_coord(&(x, y));
                (f64::from(a), f64::from(b))
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect();
    pixel_runs(&px).into_iter().map(|run| run.into_iter().map(|i| points[i]).collect()).collect()
}

/// Of `px[start..end]`, per pixel column (`floor(x)`) the first, lowest, highest and last point,
/// in drawing order, without repeats of the same pixel position.
fn column_extremes(px: &[(f64, f64)], start: usize, end: usize) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::with_capacity((end - start).min(4096));
    let mut i = start;
    while i < end {
        let column = px[i].0.floor();
        let (mut lo, mut hi, mut last) = (i, i, i);
        let mut j = i + 1;
        while j < end && px[j].0.floor() == column {
            if px[j].1 < px[lo].1 {
                lo = j;
            }
            if px[j].1 > px[hi].1 {
                hi = j;
            }
            last = j;
            j += 1;
        }
        let mut keep = [i, lo, hi, last];
        keep.sort_unstable();
        for k in keep {
            if out.last().is_none_or(|&p| p != k && px[p] != px[k]) {
                out.push(k);
            }
        }
        i = j;
    }
    out
}

/// Distance (px) of `p` from the segment `a`–`b`.
fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 { (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (ex, ey) = (a.0 + s * dx - p.0, a.1 + s * dy - p.1);
    (ex * ex + ey * ey).sqrt()
}

/// Drop the points of `keep` (indices into `px`) that lie within [`TOLERANCE_PX`] of the segment
/// joining the kept points around them: from each kept point, the segment reaches as far as every
/// point it skips stays within the tolerance.
fn simplify(px: &[(f64, f64)], keep: &[usize]) -> Vec<usize> {
    if keep.len() <= 2 {
        return keep.to_vec();
    }
    let mut out = vec![keep[0]];
    let mut anchor = 0;
    let mut end = 2;
    while end < keep.len() {
        let (a, b) = (px[keep[anchor]], px[keep[end]]);
        let fits = end - anchor <= MAX_RUN
            && keep[anchor + 1..end].iter().all(|&k| distance_to_segment(px[k], a, b) <= TOLERANCE_PX);
        if fits {
            end += 1;
        } else {
            anchor = end - 1;
            out.push(keep[anchor]);
            end = anchor + 2;
        }
    }
    out.push(keep[keep.len() - 1]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The points of `runs` as pixel positions.
    fn points(px: &[(f64, f64)], runs: &[Vec<usize>]) -> Vec<Vec<(f64, f64)>> {
        runs.iter().map(|r| r.iter().map(|&i| px[i]).collect()).collect()
    }

    /// `n` samples over `width` px of a line `y(x)`, rounded to whole pixels as the plots draw them.
    fn sampled(n: usize, width: f64, y: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let x = width * i as f64 / (n - 1) as f64;
                (x.round(), y(x).round())
            })
            .collect()
    }

    #[test]
    fn extremes_are_kept_and_the_count_is_bounded_by_the_width() {
        let width = 700.0;
        let mut px = sampled(5000, width, |x| 150.0 + 120.0 * (x / 23.0).sin() * (x / 170.0).cos());
        px[1234].1 = -40.0; // a one-sample spike up
        px[3210].1 = 390.0; // and one down
        let runs = pixel_runs(&px);
        assert_eq!(runs.len(), 1);
        let kept = &runs[0];
        assert!(kept.len() <= 4 * (width as usize + 1), "{} points", kept.len());
        assert!(kept.len() < 5000 / 2, "{} points: no reduction", kept.len());
        assert!(kept.contains(&1234) && kept.contains(&3210), "spikes lost");
        assert_eq!(kept[0], 0, "first point kept");
        assert_eq!(px[kept[kept.len() - 1]], px[4999], "last pixel kept (its last sample or one on the same pixel)");
        assert!(kept.windows(2).all(|w| w[0] < w[1]), "drawing order");
        // every column's lowest and highest value is still reached by the drawn line
        for column in 0..=width as i64 {
            let ys: Vec<f64> = px.iter().filter(|p| p.0 as i64 == column).map(|p| p.1).collect();
            if ys.is_empty() {
                continue;
            }
            let (lo, hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| (a.min(*y), b.max(*y)));
            let near = |y: f64| {
                kept.windows(2).any(|w| distance_to_segment((column as f64, y), px[w[0]], px[w[1]]) <= TOLERANCE_PX)
            };
            assert!(near(lo) && near(hi), "column {column}: {lo}..{hi} not drawn");
        }
    }

    #[test]
    fn every_dropped_point_lies_on_the_drawn_line() {
        let px = sampled(3000, 500.0, |x| 100.0 * (x / 40.0).sin() + 0.02 * x * x / 10.0);
        let kept = &pixel_runs(&px)[0];
        assert!(kept.len() < 3000 / 3, "{} points", kept.len());
        for (i, &p) in px.iter().enumerate() {
            // the segment drawn over it (a last point may be dropped as a repeat of the last pixel)
            let last = kept[kept.len() - 1];
            let d = if i >= last {
                distance_to_segment(p, px[last], px[last])
            } else {
                let w = kept.windows(2).find(|w| w[0] <= i && i <= w[1]).expect("inside the line");
                distance_to_segment(p, px[w[0]], px[w[1]])
            };
            assert!(d <= TOLERANCE_PX + 1e-9, "point {i} {p:?} is {d} px off");
        }
    }

    #[test]
    fn short_and_straight_lines() {
        let short = [(0.0, 5.0), (10.0, 80.0), (20.0, 10.0), (30.0, 60.0)];
        assert_eq!(pixel_runs(&short), vec![vec![0, 1, 2, 3]], "a short line is unchanged");
        let straight: Vec<(f64, f64)> = (0..=600).map(|i| (i as f64, 300.0)).collect();
        let flat = &pixel_runs(&straight)[0];
        assert_eq!((flat[0], flat[flat.len() - 1]), (0, 600));
        assert!(flat.len() <= 2 + 600 / MAX_RUN, "a flat line is a few long segments: {flat:?}");
        let staircase: Vec<(f64, f64)> = (0..40).map(|i| ((i / 2) as f64, ((i + 1) / 2) as f64)).collect();
        assert_eq!(pixel_runs(&staircase)[0].len(), 40, "1-px steps are drawn: their corners lie 0.7 px off");
        assert_eq!(pixel_runs(&[(3.0, 4.0)]), vec![vec![0]]);
        assert!(pixel_runs(&[]).is_empty());
    }

    #[test]
    fn non_finite_points_split_the_line() {
        let mut px: Vec<(f64, f64)> = (0..10).map(|i| (i as f64 * 10.0, (i % 2) as f64 * 50.0)).collect();
        px[3].1 = f64::NAN;
        px[4].0 = f64::INFINITY;
        px[9].1 = f64::NEG_INFINITY;
        let runs = pixel_runs(&px);
        assert_eq!(runs, vec![vec![0, 1, 2], vec![5, 6, 7, 8]]);
        assert!(points(&px, &runs).iter().flatten().all(|p| p.0.is_finite() && p.1.is_finite()));
        assert!(pixel_runs(&[(f64::NAN, 1.0), (f64::NAN, 2.0)]).is_empty());
    }
}
