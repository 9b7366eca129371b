//! The reference track of a plan: its control points as the control polygon of a clamped cubic
//! B-spline, sampled densely (paper: "track control points are fitted to a curve with B-spline curve
//! fit"); `uavpso_rs.spline` checks the samples exactly and repairs them.
//!
//! The arithmetic is the Python reference's (`tests/reference_spline.py`: de Boor's algorithm,
//! vectorised over the parameters with numpy) operation for operation, so the two agree bit for bit:
//! every step is a plain IEEE operation or a libm call in the same order, and Rust never fuses a
//! multiply and an add on its own.

use crate::error::{PlanError, number};

/// The most samples one track may ask for: a spacing so fine that it asks for more is refused
/// rather than filling the memory.
pub const MAX_SAMPLES: usize = 10_000_000;

const DEGREE: usize = 3;

type P = [f64; 2];

/// Samples, about `spacing_km` apart (at least two per control point), of the clamped cubic B-spline
/// with control polygon `control`, its vertex `i` repeated `multiplicity[i]` times (three: the curve
/// passes through it). Starts and ends at the first and last control points, and stays in the
/// control polygon's bounding box. Fewer than four control points (repeats counted) are returned as
/// they are.
pub fn clamped_cubic_track(
    control: &[P],
    spacing_km: f64,
    multiplicity: Option<&[usize]>,
) -> Result<Vec<P>, PlanError> {
    if !(spacing_km.is_finite() && spacing_km > 0.0) {
        return Err(PlanError::input("spacing_km", number(spacing_km), "must be positive and finite"));
    }
    let pts: Vec<P> = match multiplicity {
        Some(m) => {
            if m.len() != control.len() {
                return Err(PlanError::input(
                    "multiplicity",
                    format!("{} values", m.len()),
                    format!("must have one per control point ({})", control.len()),
                ));
            }
            control.iter().zip(m).flat_map(|(p, &k)| std::iter::repeat_n(*p, k)).collect()
        }
        None => control.to_vec(),
    };
    let n = pts.len();
    if n < DEGREE + 1 {
        return Ok(pts);
    }
    let count = sample_count(&pts, spacing_km, n)?;
    let knots = clamped_knots(n);
    let mut out: Vec<P> = Vec::with_capacity(count);
    // numpy.linspace(0, 1, count): k * (1 / (count - 1)), the last exactly 1.
    let step = 1.0 / (count - 1) as f64;
    for k in 0..count {
        let u = if k == count - 1 { 1.0 } else { k as f64 * step };
        out.push(de_boor(&knots, &pts, u));
    }
    out[0] = pts[0];
    out[count - 1] = pts[n - 1];
    let (mut lo, mut hi) = (pts[0], pts[0]);
    for p in &pts {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    // The curve lies in the control polygon's hull; clipping to its box only removes rounding that
    // would put a sample a hair outside a map edge the polygon touches.
    for p in &mut out {
        for a in 0..2 {
            p[a] = p[a].max(lo[a]).min(hi[a]);
        }
    }
    Ok(out)
}

/// `max(ceil(length / spacing) + 1, 2 n)`, the length summed leg by leg as `numpy.cumsum` of
/// `numpy.hypot` does.
fn sample_count(pts: &[P], spacing_km: f64, n: usize) -> Result<usize, PlanError> {
    let mut length = 0.0;
    for w in pts.windows(2) {
        length += (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
    }
    let by_spacing = (length / spacing_km).ceil() + 1.0;
    if by_spacing > MAX_SAMPLES as f64 {
        return Err(PlanError::input(
            "spacing_km",
            number(spacing_km),
            format!("asks for {} samples of a {length} km polygon, more than {MAX_SAMPLES}", number(by_spacing)),
        ));
    }
    Ok((by_spacing as usize).max(2 * n))
}

/// `[0; 4] ++ (1..n-3) / (n - 3) ++ [1; 4]`.
fn clamped_knots(n: usize) -> Vec<f64> {
    let inner = n - DEGREE;
    let mut knots = vec![0.0; DEGREE + 1];
    knots.extend((1..inner).map(|i| i as f64 / inner as f64));
    knots.extend([1.0; DEGREE + 1]);
    knots
}

/// The curve at `u`: de Boor's recursion on the span holding `u` (`searchsorted(..., side="right")
/// - 1`, clipped to the valid spans).
fn de_boor(knots: &[f64], control: &[P], u: f64) -> P {
    let n = control.len();
    let k = DEGREE;
    let right_of = knots.partition_point(|&t| t <= u);
    let span = (right_of as isize - 1).clamp(k as isize, (n - 1) as isize) as usize;
    let mut d = [P::default(); DEGREE + 1];
    d.copy_from_slice(&control[span - k..=span]);
    for r in 1..=k {
        for j in (r..=k).rev() {
            let i = span - k + j;
            let (left, right) = (knots[i], knots[i + k + 1 - r]);
            let alpha = (u - left) / (right - left);
            let (before, here) = (d[j - 1], d[j]);
            d[j] = [(1.0 - alpha) * before[0] + alpha * here[0], (1.0 - alpha) * before[1] + alpha * here[1]];
        }
    }
    d[k]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_the_ends_and_stays_in_the_box() {
        let control = [[0.0, 0.0], [1.0, 2.0], [3.0, -1.0], [4.0, 0.0], [6.0, 1.0]];
        let track = clamped_cubic_track(&control, 0.1, None).expect("valid");
        assert_eq!(track[0], control[0]);
        assert_eq!(*track.last().expect("samples"), control[4]);
        assert!(track.iter().all(|p| (0.0..=6.0).contains(&p[0]) && (-1.0..=2.0).contains(&p[1])));
    }

    #[test]
    fn a_straight_polygon_gives_points_on_its_line() {
        // Collinear control points: every sample is on the line y = x / 2.
        let control = [[0.0, 0.0], [2.0, 1.0], [4.0, 2.0], [8.0, 4.0]];
        for p in clamped_cubic_track(&control, 0.05, None).expect("valid") {
            assert!((p[1] - p[0] / 2.0).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn a_triple_vertex_is_on_the_curve() {
        // Three coincident control points of a cubic: the curve passes through them at a knot.
        let control = [[0.0, 0.0], [1.0, 3.0], [1.0, 3.0], [1.0, 3.0], [2.0, 0.0], [3.0, 3.0]];
        let knots = clamped_knots(control.len());
        let nearest = knots
            .iter()
            .map(|&u| de_boor(&knots, &control, u))
            .map(|p| (p[0] - 1.0).hypot(p[1] - 3.0))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest < 1e-12, "{nearest}");
        let repeated =
            clamped_cubic_track(&[[0.0, 0.0], [1.0, 3.0], [2.0, 0.0], [3.0, 3.0]], 0.01, Some(&[1, 3, 1, 1]));
        let sampled = clamped_cubic_track(&control, 0.01, None);
        assert_eq!(repeated.expect("valid"), sampled.expect("valid"));
    }

    #[test]
    fn refuses_what_it_cannot_sample() {
        let control = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]];
        assert!(clamped_cubic_track(&control, 0.0, None).is_err());
        assert!(clamped_cubic_track(&control, f64::NAN, None).is_err());
        assert!(clamped_cubic_track(&control, 1e-12, None).is_err());
        assert!(clamped_cubic_track(&control, 0.1, Some(&[1, 1])).is_err());
    }
}
