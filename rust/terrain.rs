//! The ground under the map: a uniform grid of cells, each an area with the highest and the lowest
//! ground in it (equal for a DEM on its own grid; a DEM resampled onto this grid, a georeferenced one
//! placed on the local frame, keeps both so the band is never read optimistically).
//!
//! Cells are closed rectangles: a point on a shared edge or corner belongs to every cell that holds
//! it, so a segment that grazes a cell's corner is checked against that cell too.

use crate::error::{PlanError, Result};
use crate::geometry::Point;

/// Rounding allowance, km, by which cells are grown when deciding which ones a segment touches:
/// biased to include more cells, never fewer.
pub const CELL_TOLERANCE: f64 = 1e-9;

/// A uniform grid of ground cells, row 0 the southern row, column 0 the western column. Cell
/// (r, c) is the closed rectangle `[x0 + c dx, x0 + (c + 1) dx] x [y0 + r dy, y0 + (r + 1) dy]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ground {
    pub x0: f64,
    pub y0: f64,
    pub dx: f64,
    pub dy: f64,
    pub rows: usize,
    pub cols: usize,
    /// The highest ground in each cell, m AMSL, row-major (NaN: unknown, never flown over).
    top: Vec<f64>,
    /// The lowest ground in each cell, m AMSL (NaN: unknown).
    bottom: Vec<f64>,
}

/// One cell a segment touches, and the part of the segment (parameters `t0 <= t1` in [0, 1]) in it;
/// `t0 == t1` when it only touches a corner or an edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Touch {
    pub row: usize,
    pub col: usize,
    pub t0: f64,
    pub t1: f64,
}

impl Ground {
    /// A grid with each cell's highest (`top`) and lowest (`bottom`) ground, row-major; one value
    /// per cell in each, NaN for unknown cells (both NaN together), `top >= bottom`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        x0: f64,
        y0: f64,
        dx: f64,
        dy: f64,
        rows: usize,
        cols: usize,
        top: Vec<f64>,
        bottom: Vec<f64>,
    ) -> Result<Self> {
        for (name, v) in [("terrain.x0", x0), ("terrain.y0", y0)] {
            if !v.is_finite() {
                return Err(PlanError::input(name, v, "must be finite"));
            }
        }
        for (name, v) in [("terrain.dx", dx), ("terrain.dy", dy)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlanError::input(name, v, "must be finite and > 0"));
            }
        }
        if rows == 0 || cols == 0 {
            return Err(PlanError::input("terrain.shape", format!("({rows}, {cols})"), "must have cells"));
        }
        let cells = rows.saturating_mul(cols);
        for (name, values) in [("terrain.top", &top), ("terrain.bottom", &bottom)] {
            if values.len() != cells {
                return Err(PlanError::input(
                    name,
                    values.len(),
                    format!("must hold one value per cell ({rows} x {cols} = {cells})"),
                ));
            }
        }
        for (k, (&t, &b)) in top.iter().zip(&bottom).enumerate() {
            let known = t.is_finite() && b.is_finite();
            let unknown = t.is_nan() && b.is_nan();
            if !(known || unknown) || (known && t < b) {
                return Err(PlanError::input(
                    format!("terrain[{}, {}]", k / cols, k % cols),
                    format!("({t}, {b})"),
                    "must be finite with top >= bottom, or NaN in both (unknown)",
                ));
            }
        }
        Ok(Self { x0, y0, dx, dy, rows, cols, top, bottom })
    }

    /// A grid from one elevation per cell (a DEM on its own grid: highest and lowest are equal).
    pub fn from_elevation(x0: f64, y0: f64, dx: f64, dy: f64, rows: usize, cols: usize, z: Vec<f64>) -> Result<Self> {
        Self::new(x0, y0, dx, dy, rows, cols, z.clone(), z)
    }

    /// The grid's extent (xmin, xmax, ymin, ymax), km.
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        (self.x0, self.x0 + self.cols as f64 * self.dx, self.y0, self.y0 + self.rows as f64 * self.dy)
    }

    /// Highest and lowest ground of cell (r, c), m (NaN: unknown).
    #[inline]
    pub fn cell(&self, r: usize, c: usize) -> (f64, f64) {
        let k = r * self.cols + c;
        (self.top[k], self.bottom[k])
    }

    /// Highest and lowest ground over the cells holding `p` (NaN when any is unknown or `p` is off
    /// the grid).
    pub fn at(&self, p: &Point) -> (f64, f64) {
        let mut out = (f64::NEG_INFINITY, f64::INFINITY);
        let mut any = false;
        let mut unknown = false;
        self.touching(p, p, &mut |t| {
            any = true;
            let (hi, lo) = self.cell(t.row, t.col);
            if hi.is_nan() {
                unknown = true;
            }
            out = (out.0.max(hi), out.1.min(lo));
        });
        if unknown || !any { (f64::NAN, f64::NAN) } else { out }
    }

    /// Whether the segment `a`-`b` lies on the grid (within the rounding allowance).
    pub fn covers(&self, a: &Point, b: &Point) -> bool {
        let (x0, x1, y0, y1) = self.extent();
        let tol = CELL_TOLERANCE;
        [a, b].iter().all(|p| p.x >= x0 - tol && p.x <= x1 + tol && p.y >= y0 - tol && p.y <= y1 + tol)
    }

    /// Calls `visit` with every cell whose closed rectangle (grown by `CELL_TOLERANCE`) the segment
    /// `a`-`b` touches, and the part of the segment in it, column by column. Cells beyond the grid
    /// are not visited: callers check `covers` first.
    pub fn touching(&self, a: &Point, b: &Point, visit: &mut dyn FnMut(Touch)) {
        let tol = CELL_TOLERANCE;
        let d = b - a;
        let (lo_x, hi_x) = (a.x.min(b.x) - tol, a.x.max(b.x) + tol);
        let Some((c0, c1)) = span(lo_x, hi_x, self.x0, self.dx, self.cols) else { return };
        for c in c0..=c1 {
            let strip = (self.x0 + c as f64 * self.dx - tol, self.x0 + (c + 1) as f64 * self.dx + tol);
            let Some((s0, s1)) = clip(a.x, d.x, strip) else { continue };
            let (ya, yb) = (a.y + s0 * d.y, a.y + s1 * d.y);
            let Some((r0, r1)) = span(ya.min(yb) - tol, ya.max(yb) + tol, self.y0, self.dy, self.rows) else {
                continue;
            };
            for r in r0..=r1 {
                let band = (self.y0 + r as f64 * self.dy - tol, self.y0 + (r + 1) as f64 * self.dy + tol);
                let Some((u0, u1)) = clip(a.y, d.y, band) else { continue };
                let (t0, t1) = (s0.max(u0), s1.min(u1));
                if t0 <= t1 {
                    visit(Touch { row: r, col: c, t0, t1 });
                }
            }
        }
    }
}

/// What `Ground::walk` reports along a segment, in order: the ground (highest, lowest) of the cells a
/// piece of it lies in, or of the cells holding a point where it crosses from one cell into another.
/// NaN when any of those cells is unknown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    Piece { t0: f64, t1: f64, top: f64, bottom: f64 },
    Crossing { t: f64, top: f64, bottom: f64 },
}

impl Ground {
    /// Walks the segment `a`-`b` (on the grid: callers check `covers`) cell by cell, in order: its
    /// first point (every cell holding it), each piece inside one cell, each crossing between cells
    /// (at a corner all four cells meet), its last point. A piece running within `CELL_TOLERANCE` of
    /// a cell edge counts the cell beyond it too, and so does a crossing within it of a corner, so
    /// the walk never reads fewer cells than `touching`, but for the allowance's width beyond a
    /// crossing (its users keep a little inside the band for that).
    pub fn walk(&self, a: &Point, b: &Point, visit: &mut impl FnMut(Step)) {
        let tol = CELL_TOLERANCE;
        let d = b - a;
        let len = d.norm();
        // The ends: every cell holding them.
        let (top, bottom) = self.at(a);
        visit(Step::Crossing { t: 0.0, top, bottom });
        if len == 0.0 {
            return;
        }
        let axis = |start: f64, step: f64, origin: f64, size: f64, count: usize| {
            let u = (start - origin) / size;
            let mut i = u.floor();
            // On an edge and heading back across it: the cell behind.
            if u == i && step < 0.0 {
                i -= 1.0;
            }
            let i = (i.max(0.0) as usize).min(count - 1);
            let (next, delta) = if step > 0.0 {
                ((origin + (i + 1) as f64 * size - start) / step, size / step)
            } else if step < 0.0 {
                ((origin + i as f64 * size - start) / step, -size / step)
            } else {
                (f64::INFINITY, f64::INFINITY)
            };
            (i, next, delta)
        };
        let (mut c, mut next_x, delta_x) = axis(a.x, d.x, self.x0, self.dx, self.cols);
        let (mut r, mut next_y, delta_y) = axis(a.y, d.y, self.y0, self.dy, self.rows);
        let (sx, sy) = (d.x.signum() as isize, d.y.signum() as isize);
        // Crossings closer than this (in t) are one (a corner).
        let same = tol / len;
        let mut t = 0.0;
        loop {
            let t1 = next_x.min(next_y).min(1.0);
            let (p, q) = (a + d * t, a + d * t1);
            let (top, bottom) = self.around(r, c, &p, &q);
            visit(Step::Piece { t0: t, t1, top, bottom });
            if t1 >= 1.0 {
                let (top, bottom) = self.at(b);
                visit(Step::Crossing { t: 1.0, top, bottom });
                return;
            }
            let cross_x = next_x <= t1 + same;
            let cross_y = next_y <= t1 + same;
            let at = a + d * t1;
            let (c2, r2) = (c as isize + if cross_x { sx } else { 0 }, r as isize + if cross_y { sy } else { 0 });
            if c2 < 0 || r2 < 0 || c2 >= self.cols as isize || r2 >= self.rows as isize {
                let (top, bottom) = self.around(r, c, &at, &at);
                visit(Step::Crossing { t: t1, top, bottom });
                return; // leaving the grid (within the allowance of its edge)
            }
            let (c2, r2) = (c2 as usize, r2 as usize);
            // An edge crossing meets the two cells; near a corner (or at one), all around it.
            let ground = if cross_x != cross_y && !self.near_corner(&at) {
                join(self.cell(r, c), self.cell(r2, c2))
            } else {
                join(self.around(r, c, &at, &at), self.around(r2, c2, &at, &at))
            };
            visit(Step::Crossing { t: t1, top: ground.0, bottom: ground.1 });
            if cross_x {
                next_x += delta_x;
            }
            if cross_y {
                next_y += delta_y;
            }
            (r, c, t) = (r2, c2, t1);
        }
    }

    /// Whether `p` lies within `CELL_TOLERANCE` of a grid line (a cell's edge or corner), where it
    /// belongs to more than one cell.
    pub fn on_edge(&self, p: &Point) -> bool {
        on_grid_line(p.x, self.x0, self.dx) || on_grid_line(p.y, self.y0, self.dy)
    }

    /// Whether `p` lies within `CELL_TOLERANCE` of a grid line in both directions (a corner's
    /// neighbourhood).
    #[inline]
    fn near_corner(&self, p: &Point) -> bool {
        on_grid_line(p.x, self.x0, self.dx) && on_grid_line(p.y, self.y0, self.dy)
    }

    /// The highest and lowest ground of cell (r, c) and of the neighbours whose edge (or corner) the
    /// segment `p`-`q`, inside the cell, runs within `CELL_TOLERANCE` of over its whole length.
    #[inline]
    fn around(&self, r: usize, c: usize, p: &Point, q: &Point) -> (f64, f64) {
        let tol = CELL_TOLERANCE;
        let (x0, y0) = (self.x0 + c as f64 * self.dx, self.y0 + r as f64 * self.dy);
        let (x1, y1) = (x0 + self.dx, y0 + self.dy);
        let (lo_x, hi_x, lo_y, hi_y) = (p.x.min(q.x), p.x.max(q.x), p.y.min(q.y), p.y.max(q.y));
        if lo_x > x0 + tol && hi_x < x1 - tol && lo_y > y0 + tol && hi_y < y1 - tol {
            return self.cell(r, c); // clear of every edge: the cell alone (most pieces)
        }
        let dc: isize = if p.x.max(q.x) <= x0 + tol && c > 0 {
            -1
        } else if p.x.min(q.x) >= x1 - tol && c + 1 < self.cols {
            1
        } else {
            0
        };
        let dr: isize = if p.y.max(q.y) <= y0 + tol && r > 0 {
            -1
        } else if p.y.min(q.y) >= y1 - tol && r + 1 < self.rows {
            1
        } else {
            0
        };
        let mut g = self.cell(r, c);
        let (rr, cc) = ((r as isize + dr) as usize, (c as isize + dc) as usize);
        if dc != 0 {
            g = join(g, self.cell(r, cc));
        }
        if dr != 0 {
            g = join(g, self.cell(rr, c));
        }
        if dc != 0 && dr != 0 {
            g = join(g, self.cell(rr, cc));
        }
        g
    }
}

/// Whether coordinate `v` lies within `CELL_TOLERANCE` of a grid line of cells `size` wide from
/// `origin`.
#[inline]
fn on_grid_line(v: f64, origin: f64, size: f64) -> bool {
    distance_to_integer((v - origin) / size) * size <= CELL_TOLERANCE
}

/// `(u - u.round()).abs()` bit for bit (each subtraction here is exact) without `round`, a libm
/// call on the walk's every crossing: `as i64` truncates inline (u is a grid index, far within
/// range).
#[inline]
fn distance_to_integer(u: f64) -> f64 {
    let fraction = (u - (u as i64) as f64).abs();
    fraction.min(1.0 - fraction)
}

/// The highest and lowest of two cells' ground (NaN when either is unknown).
#[inline]
fn join(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    if a.0.is_nan() || b.0.is_nan() { (f64::NAN, f64::NAN) } else { (a.0.max(b.0), a.1.min(b.1)) }
}

/// The indices of the cells `[origin + i size, origin + (i + 1) size]` that meet `[lo, hi]`, clamped
/// to the grid (None when the interval misses it).
fn span(lo: f64, hi: f64, origin: f64, size: f64, count: usize) -> Option<(usize, usize)> {
    let first = ((lo - origin) / size).floor();
    let last = ((hi - origin) / size).floor();
    if last < 0.0 || first >= count as f64 {
        return None;
    }
    let first = first.max(0.0) as usize;
    let last = (last as usize).min(count - 1);
    (first <= last).then_some((first, last))
}

/// The parameters `t` in [0, 1] at which `start + t step` lies in `[lo, hi]` (None when none).
fn clip(start: f64, step: f64, (lo, hi): (f64, f64)) -> Option<(f64, f64)> {
    if step == 0.0 {
        return (start >= lo && start <= hi).then_some((0.0, 1.0));
    }
    let (a, b) = ((lo - start) / step, (hi - start) / step);
    let (t0, t1) = (a.min(b).max(0.0), a.max(b).min(1.0));
    (t0 <= t1).then_some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: usize, cols: usize) -> Ground {
        let z = (0..rows * cols).map(|k| k as f64).collect();
        Ground::from_elevation(0.0, 0.0, 1.0, 1.0, rows, cols, z).expect("valid grid")
    }

    fn touched(g: &Ground, a: Point, b: Point) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        g.touching(&a, &b, &mut |t| out.push((t.row, t.col)));
        out.sort_unstable();
        out
    }

    #[test]
    fn the_distance_to_an_integer_matches_round_bit_for_bit() {
        let mut u: Vec<f64> = vec![0.0, -0.0, 0.5, -0.5, 1.5, 2.5, -2.5, 1e-12, -1e-12, 0.49999999999999994, 1e6 + 0.5];
        u.extend([1.0, 3.0, 400.0].iter().flat_map(|&k: &f64| [k.next_up(), k.next_down(), k + 0.5, k - 0.5]));
        // A spread of grid coordinates (a fixed linear congruential sequence).
        let mut state = 12345u64;
        for _ in 0..100_000 {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            u.push((state >> 11) as f64 / (1u64 << 53) as f64 * 2000.0 - 1000.0);
        }
        for v in u {
            assert_eq!(distance_to_integer(v).to_bits(), (v - v.round()).abs().to_bits(), "u = {v:e}");
        }
        assert!(distance_to_integer(f64::NAN).is_nan());
    }

    #[test]
    fn a_diagonal_through_a_corner_touches_the_corner_cells() {
        let g = grid(3, 3);
        // (0.5, 0.5) -> (1.5, 1.5) passes through the corner (1, 1): all four cells around it.
        assert_eq!(touched(&g, Point::new(0.5, 0.5), Point::new(1.5, 1.5)), vec![(0, 0), (0, 1), (1, 0), (1, 1)]);
        // A corner-touch has a zero-length part.
        let mut parts = Vec::new();
        g.touching(&Point::new(0.5, 0.5), &Point::new(1.5, 1.5), &mut |t| parts.push(t));
        let diagonal: Vec<_> = parts.iter().filter(|t| t.row != t.col).collect();
        assert!(diagonal.iter().all(|t| (t.t1 - t.t0).abs() < 1e-8 && (t.t0 - 0.5).abs() < 1e-8));
    }

    #[test]
    fn a_segment_along_a_grid_line_touches_both_sides() {
        let g = grid(3, 3);
        assert_eq!(touched(&g, Point::new(1.0, 0.2), Point::new(1.0, 1.7)), vec![(0, 0), (0, 1), (1, 0), (1, 1)]);
        // Inside one cell: that cell only.
        assert_eq!(touched(&g, Point::new(2.2, 2.2), Point::new(2.8, 2.5)), vec![(2, 2)]);
    }

    #[test]
    fn parts_cover_the_segment_in_order_of_cells_crossed() {
        let g = grid(10, 10);
        let (a, b) = (Point::new(0.3, 0.7), Point::new(9.4, 6.1));
        let mut parts = Vec::new();
        g.touching(&a, &b, &mut |t| parts.push(t));
        // Every sample of the segment lies in some touched cell's part.
        for k in 0..=1000 {
            let t = k as f64 / 1000.0;
            let p = a + (b - a) * t;
            let (r, c) = ((p.y.floor() as usize).min(9), (p.x.floor() as usize).min(9));
            assert!(parts.iter().any(|q| q.row == r && q.col == c && q.t0 <= t + 1e-12 && t <= q.t1 + 1e-12));
        }
    }

    #[test]
    fn the_walk_never_reads_less_ground_than_the_touched_cells() {
        // Random ground and segments, many exactly along edges and through corners: every cell the
        // segment touches is read, with its ground, by the step holding the touch (a piece for a
        // touch along the segment, a crossing or an end for a touch at a point).
        let mut u = crate::testing::uniform(5);
        let (rows, cols) = (8, 9);
        let z: Vec<f64> = (0..rows * cols).map(|_| 100.0 * u()).collect();
        let g = Ground::from_elevation(0.0, 0.0, 1.0, 1.0, rows, cols, z).expect("grid");
        let snap = |v: f64| if v.fract() < 0.3 { v.floor() } else { v };
        for k in 0..600 {
            let mut pt = || Point::new(snap(9.0 * u()).min(9.0), snap(8.0 * u()).min(8.0));
            let (a, b) = match k % 5 {
                0 => {
                    let p = pt();
                    (p, Point::new(p.x, 8.0 * u()))
                }
                1 => {
                    let c = (1.0 + 6.0 * u()).floor();
                    (Point::new(c - 0.5, c - 0.5), Point::new(c + 0.5, c + 0.5)) // through a corner
                }
                _ => (pt(), pt()),
            };
            let mut steps = Vec::new();
            g.walk(&a, &b, &mut |s| steps.push(s));
            let mut touches = Vec::new();
            g.touching(&a, &b, &mut |t| touches.push(t));
            for t in &touches {
                let (top, bottom) = g.cell(t.row, t.col);
                let spans = |hi: f64, lo: f64| hi >= top && lo <= bottom;
                let read = if t.t1 - t.t0 > 1e-6 {
                    let mid = 0.5 * (t.t0 + t.t1);
                    steps.iter().any(|s| matches!(*s, Step::Piece { t0, t1, top: hi, bottom: lo } if t0 <= mid && mid <= t1 && spans(hi, lo)))
                } else {
                    steps.iter().any(|s| match *s {
                        Step::Crossing { t: at, top: hi, bottom: lo } => (at - t.t0).abs() < 1e-6 && spans(hi, lo),
                        Step::Piece { t0, t1, top: hi, bottom: lo } => t0 <= t.t0 && t.t0 <= t1 && spans(hi, lo),
                    })
                };
                assert!(
                    read,
                    "segment {a:?}-{b:?}: cell ({}, {}) touched at t = {}..{} not read",
                    t.row, t.col, t.t0, t.t1
                );
            }
        }
    }

    #[test]
    fn the_ground_at_a_shared_edge_is_the_highest_and_lowest_of_the_cells() {
        let g = grid(2, 2); // elevations 0 1 / 2 3 (row 0 south)
        assert_eq!(g.at(&Point::new(0.5, 0.5)), (0.0, 0.0));
        assert_eq!(g.at(&Point::new(1.0, 0.5)), (1.0, 0.0));
        assert_eq!(g.at(&Point::new(1.0, 1.0)), (3.0, 0.0));
        assert!(g.at(&Point::new(5.0, 5.0)).0.is_nan());
    }

    #[test]
    fn bad_grids_are_refused_with_the_field() {
        let e = Ground::new(0.0, 0.0, 0.0, 1.0, 1, 1, vec![1.0], vec![1.0]).expect_err("dx 0");
        assert!(e.to_string().contains("terrain.dx"));
        let e = Ground::new(0.0, 0.0, 1.0, 1.0, 1, 2, vec![1.0], vec![1.0]).expect_err("short");
        assert!(e.to_string().contains("terrain.top"));
        let e = Ground::new(0.0, 0.0, 1.0, 1.0, 1, 1, vec![1.0], vec![2.0]).expect_err("top < bottom");
        assert!(e.to_string().contains("terrain[0, 0]"));
        let e = Ground::new(0.0, 0.0, 1.0, 1.0, 1, 1, vec![f64::INFINITY], vec![1.0]).expect_err("inf");
        assert!(e.to_string().contains("terrain[0, 0]"));
    }
}
