//! Plane geometry: exact distances between segments and threat shapes, closest approach of moving points.
//!
//! Everything here is closed form or converges to machine precision; nothing samples a few points and
//! hopes, because a segment that cuts a threat between samples is still a collision.

use nalgebra::Vector2;

/// A point or vector in the plane, in km.
pub type Point = Vector2<f64>;

/// Parameter in [0, 1] of the point of segment `a`-`b` closest to `p`.
#[inline]
pub fn closest_parameter(p: &Point, a: &Point, b: &Point) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= f64::MIN_POSITIVE {
        return 0.0;
    }
    ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
}

/// Euclidean distance from `p` to the segment `a`-`b`.
#[inline]
pub fn point_segment_distance(p: &Point, a: &Point, b: &Point) -> f64 {
    let t = closest_parameter(p, a, b);
    (a + (b - a) * t - p).norm()
}

/// Corners (min, max) of the axis-aligned box of `points`; `None` when there are none.
pub fn bounding_box(points: &[Point]) -> Option<(Point, Point)> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))))
}

/// Euclidean distance from `p` to the convex hull of `vertices` (a handful of points, any order): 0
/// inside. Outside, the nearest point of the hull lies on an edge, and every edge joins two vertices;
/// inside, `p` lies in a triangle of three vertices (Caratheodory). Cubic in the count: for small hulls.
pub fn hull_distance(p: &Point, vertices: &[Point]) -> f64 {
    let orient = |a: &Point, b: &Point| (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    for (i, a) in vertices.iter().enumerate() {
        for (j, b) in vertices.iter().enumerate().skip(i + 1) {
            for c in &vertices[j + 1..] {
                let (s, t, u) = (orient(a, b), orient(b, c), orient(c, a));
                if (s >= 0.0 && t >= 0.0 && u >= 0.0) || (s <= 0.0 && t <= 0.0 && u <= 0.0) {
                    return 0.0;
                }
            }
        }
    }
    let mut best = vertices.first().map_or(f64::INFINITY, |v| (p - v).norm());
    for (i, a) in vertices.iter().enumerate() {
        for b in &vertices[i + 1..] {
            best = best.min(point_segment_distance(p, a, b));
        }
    }
    best
}

/// Signed clearance of segment `a`-`b` from a disc: the smallest distance from the segment to the disc's
/// boundary, negative when the segment enters the disc (then minus the deepest penetration).
#[inline]
pub fn segment_circle_clearance(a: &Point, b: &Point, center: &Point, radius: f64) -> f64 {
    point_segment_distance(center, a, b) - radius
}

/// A rotated ellipse with semi-axes `a` along its own x-axis and `b` along its y-axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipseShape {
    pub center: Point,
    pub a: f64,
    pub b: f64,
    pub angle: f64,
    cos: f64,
    sin: f64,
}

impl EllipseShape {
    /// Caller guarantees finite centre and angle and positive semi-axes (checked in `world`).
    pub fn new(center: Point, a: f64, b: f64, angle: f64) -> Self {
        Self { center, a, b, angle, cos: angle.cos(), sin: angle.sin() }
    }

    /// `p` in the ellipse's own frame (centre at the origin, semi-axis `a` along +x).
    #[inline]
    pub fn to_local(&self, p: &Point) -> Point {
        let d = p - self.center;
        Point::new(self.cos * d.x + self.sin * d.y, -self.sin * d.x + self.cos * d.y)
    }

    /// Vertices (counter-clockwise) of a polygon with `sides` sides that circumscribes the ellipse:
    /// the regular polygon circumscribing the unit circle, mapped by the ellipse's affine map (which
    /// keeps tangency, so the polygon contains the ellipse), enlarged by one part in a million so
    /// that its edges clear the ellipse instead of touching it (exact tangency is a rounding coin
    /// toss for a clearance test).
    pub fn circumscribed(&self, sides: usize) -> Vec<Point> {
        let scale = (1.0 + 1e-6) / (std::f64::consts::PI / sides as f64).cos();
        (0..sides)
            .map(|k| {
                let th = std::f64::consts::TAU * k as f64 / sides as f64;
                let (x, y) = (self.a * scale * th.cos(), self.b * scale * th.sin());
                self.center + Point::new(self.cos * x - self.sin * y, self.sin * x + self.cos * y)
            })
            .collect()
    }

    /// `(x/a)^2 + (y/b)^2` in the local frame: below 1 inside, 1 on the boundary.
    #[inline]
    pub fn level(&self, p: &Point) -> f64 {
        let q = self.to_local(p);
        (q.x / self.a).powi(2) + (q.y / self.b).powi(2)
    }

    /// Signed Euclidean distance from `p` to the boundary: positive outside, negative inside.
    pub fn signed_distance(&self, p: &Point) -> f64 {
        let q = self.to_local(p);
        // Eberly's reduction needs e0 >= e1 and a point in the first quadrant.
        let (e0, e1, y0, y1) = if self.a >= self.b {
            (self.a, self.b, q.x.abs(), q.y.abs())
        } else {
            (self.b, self.a, q.y.abs(), q.x.abs())
        };
        let d = distance_point_ellipse_first_quadrant(e0, e1, y0, y1);
        if (y0 / e0).powi(2) + (y1 / e1).powi(2) < 1.0 { -d } else { d }
    }

    /// Whether `p` is at least `margin` from the ellipse (`signed_distance(p) >= margin`), settled
    /// by the bounds of the frame where it is the unit circle (which shrinks distances by at least
    /// `min(a, b)` and at most `max(a, b)`) before the exact distance where they cannot.
    #[inline]
    pub fn point_clear(&self, p: &Point, margin: f64) -> bool {
        let q = self.to_local(p);
        let (px, py) = (q.x.abs(), q.y.abs());
        let (a, b) = (self.a, self.b);
        let level = (px / a).powi(2) + (py / b).powi(2);
        if level > 1.0 {
            let scaled = level.sqrt() - 1.0;
            if scaled * a.min(b) >= margin {
                return true;
            }
            if scaled * a.max(b) < margin {
                return false;
            }
            // Tighter, from an estimate of the closest point: its distance is an upper bound, and
            // the tangent line normal to the estimate's direction a lower one (the ellipse lies
            // behind every such line: the distance is at least n . p - h(n)).
            let (tx, ty) = self.closest_estimate(px, py);
            let (dx, dy) = (px - a * tx, py - b * ty);
            let upper = (dx * dx + dy * dy).sqrt();
            if upper < margin {
                return false;
            }
            if upper > 0.0 {
                let (nx, ny) = (dx / upper, dy / upper);
                if nx * px + ny * py - ((a * nx) * (a * nx) + (b * ny) * (b * ny)).sqrt() >= margin {
                    return true;
                }
            }
        }
        self.signed_distance(p) >= margin
    }

    /// Distance from `p` to the boundary to within 15 m for points outside within 3 km (over
    /// aspects 1-10, against the exact distance; tested), for the exposure's band weight (15 m
    /// move a 1 km band's weight by at most 3%), where the exact root search's cost buys nothing:
    /// see `closest_estimate`. For points inside it returns `-0.0`: inside, the band
    /// weight is 1 whatever the depth (use `signed_distance` for the depth); for points that cheap
    /// bounds put at least `reach` away, such a lower bound (the band weight is 0 there).
    pub fn band_distance(&self, p: &Point, reach: f64) -> f64 {
        // Coordinates are bounded (error::coordinate): squares cannot overflow, and sqrt is much
        // cheaper than libm's hypot here.
        let q = self.to_local(p);
        let (px, py) = (q.x.abs(), q.y.abs());
        let (a, b) = (self.a, self.b);
        let level = (px / a).powi(2) + (py / b).powi(2);
        if level <= 1.0 {
            return -0.0;
        }
        // Lower bounds first: the unit-circle frame shrinks distances by at most min(a, b), and
        // the bounding circle is at most max(a, b) from the centre. Beyond `reach` the caller
        // needs no more than that.
        let bound = ((level.sqrt() - 1.0) * a.min(b)).max((px * px + py * py).sqrt() - a.max(b));
        if bound >= reach {
            return bound;
        }
        let (tx, ty) = self.closest_estimate(px, py);
        let (dx, dy) = (px - a * tx, py - b * ty);
        (dx * dx + dy * dy).sqrt()
    }

    /// An estimate of the closest point `(a tx, b ty)` of the ellipse to `(px, py)` (in its frame,
    /// first quadrant, outside; always a point of the ellipse): two steps of a trig-free
    /// fixed-point iteration (the evolute construction, "Simple method for distance to ellipse",
    /// 0xfaded 2017), within 15 m of the closest point's distance inside 3 km (a third step gets
    /// 2 m and cost the planner a quarter more per ellipse evaluation).
    #[inline]
    fn closest_estimate(&self, px: f64, py: f64) -> (f64, f64) {
        let (a, b) = (self.a, self.b);
        let (mut tx, mut ty) = (std::f64::consts::FRAC_1_SQRT_2, std::f64::consts::FRAC_1_SQRT_2);
        for _ in 0..2 {
            let (x, y) = (a * tx, b * ty);
            // The centre of curvature (on the evolute) at the current estimate.
            let ex = (a * a - b * b) * tx * tx * tx / a;
            let ey = (b * b - a * a) * ty * ty * ty / b;
            let r = ((x - ex) * (x - ex) + (y - ey) * (y - ey)).sqrt();
            let (qx, qy) = (px - ex, py - ey);
            let qn = (qx * qx + qy * qy).sqrt();
            if qn == 0.0 {
                break;
            }
            tx = ((qx * r / qn + ex) / a).clamp(0.0, 1.0);
            ty = ((qy * r / qn + ey) / b).clamp(0.0, 1.0);
            let t = (tx * tx + ty * ty).sqrt();
            tx /= t;
            ty /= t;
        }
        (tx, ty)
    }

    /// Radius of the smallest circle about the centre that contains the ellipse.
    #[inline]
    pub fn bounding_radius(&self) -> f64 {
        self.a.max(self.b)
    }
}

/// Relative distance from an axis within which a point counts as on it (see below).
const AXIS_SNAP: f64 = 1e-10;

/// Distance from (y0, y1), y0, y1 >= 0, to the ellipse with semi-axes e0 >= e1 > 0 (D. Eberly,
/// "Distance from a Point to an Ellipse, an Ellipsoid, or a Hyperellipsoid", robust bisection form).
fn distance_point_ellipse_first_quadrant(e0: f64, e1: f64, y0: f64, y1: f64) -> f64 {
    // A coordinate within 1e-10 of the semi-axis of an axis is taken as on that axis: the distance
    // is 1-Lipschitz, so this moves it by less than that, and it keeps the root search away from
    // roots hundreds of orders of magnitude below its bracket (found by fuzzing: 1e-300 off the axis).
    let y0 = if y0 < AXIS_SNAP * e0 { 0.0 } else { y0 };
    let y1 = if y1 < AXIS_SNAP * e1 { 0.0 } else { y1 };
    if y1 > 0.0 {
        if y0 > 0.0 {
            let z0 = y0 / e0;
            let z1 = y1 / e1;
            let g = z0 * z0 + z1 * z1 - 1.0;
            if g == 0.0 {
                return 0.0;
            }
            let r0 = (e0 / e1) * (e0 / e1);
            let u = ellipse_root(r0, z0, z1, g);
            let x0 = r0 * y0 / (u + (r0 - 1.0));
            let x1 = y1 / u;
            ((x0 - y0).powi(2) + (x1 - y1).powi(2)).sqrt()
        } else {
            (y1 - e1).abs()
        }
    } else {
        let numer0 = e0 * y0;
        let denom0 = e0 * e0 - e1 * e1;
        if numer0 < denom0 {
            let xde0 = numer0 / denom0;
            let x0 = e0 * xde0;
            let x1 = e1 * (1.0 - xde0 * xde0).max(0.0).sqrt();
            ((x0 - y0).powi(2) + x1 * x1).sqrt()
        } else {
            (y0 - e0).abs()
        }
    }
}

/// The root of Eberly's g, solved for u = s + 1 rather than s: near the centre the root s is close
/// to -1 and the closest point divides by s + 1, so solving for s itself loses all relative
/// precision there (centimetres of error at 30 km semi-axes); u keeps it.
fn ellipse_root(r0: f64, z0: f64, z1: f64, g: f64) -> f64 {
    let n0 = r0 * z0;
    let shift = r0 - 1.0; // s + r0 = u + shift
    // Both terms of g are below 1 at the root, so it lies beyond z1 and beyond n0 - shift; starting
    // at the larger bound matters when z1 is tiny (a point on the major axis, or a near-circle),
    // where Newton from z1 creeps up by half a step per iteration.
    let mut lo = z1.max(n0 - shift);
    let mut hi = if g < 0.0 { 1.0 } else { n0.hypot(z1) };
    if lo > hi {
        lo = z1;
    }
    // g(u) is decreasing and convex on the bracket: Newton from the bracket's lower end never
    // overshoots the root in exact arithmetic; the bracket catches rounding, and every fourth step
    // bisects, so the bracket halves at least that often whatever Newton does.
    let mut u = lo;
    for step in 0..400 {
        let (a, b) = (n0 / (u + shift), z1 / u);
        let gu = a * a + b * b - 1.0;
        if gu > 0.0 {
            lo = u;
        } else if gu < 0.0 {
            hi = u;
        } else {
            return u;
        }
        let slope = -2.0 * (a * a / (u + shift) + b * b / u);
        let newton = u - gu / slope;
        let newton_ok = slope < 0.0 && newton > lo && newton < hi && step % 4 != 3;
        let next = if newton_ok { newton } else { 0.5 * (lo + hi) };
        if (next - u).abs() <= 4.0 * f64::EPSILON * u || hi - lo <= f64::EPSILON * hi {
            return next;
        }
        u = next;
    }
    u
}

/// Does segment `a`-`b` meet the closed ellipse? Exact: in the frame scaled to a unit circle.
pub fn segment_intersects_ellipse(a: &Point, b: &Point, e: &EllipseShape) -> bool {
    scaled_centre_distance(a, b, e) <= 1.0
}

/// The distance from the ellipse's centre to the segment in the frame where the ellipse is the unit
/// circle: at most 1 exactly when the segment meets the closed ellipse.
fn scaled_centre_distance(a: &Point, b: &Point, e: &EllipseShape) -> f64 {
    let (pa, pb) = (e.to_local(a), e.to_local(b));
    let ua = Point::new(pa.x / e.a, pa.y / e.b);
    let ub = Point::new(pb.x / e.a, pb.y / e.b);
    point_segment_distance(&Point::zeros(), &ua, &ub)
}

/// Signed clearance of segment `a`-`b` from an ellipse (negative inside), to about 1e-9 km.
///
/// A segment that misses the ellipse is settled in closed form: the ellipse's point nearest the
/// segment's line is its support point toward the line (where its tangent is parallel to the
/// segment), found from the support function `sqrt((a n_u)^2 + (b n_v)^2)`; if that point projects
/// inside the segment, the clearance is the line's distance, else (the distance being convex along
/// the segment) the nearer endpoint's. Only a segment that enters the ellipse, whose depth is the
/// maximum of a concave function, falls back to the golden-section search below.
pub fn segment_ellipse_clearance(a: &Point, b: &Point, e: &EllipseShape) -> f64 {
    if segment_intersects_ellipse(a, b, e) { golden_segment_clearance(a, b, e) } else { missing_clearance(a, b, e) }
}

/// The closed form above, for a segment known to miss the ellipse.
fn missing_clearance(a: &Point, b: &Point, e: &EllipseShape) -> f64 {
    match line_clearance(a, b, e) {
        Some(d) => d,
        None => e.signed_distance(a).min(e.signed_distance(b)),
    }
}

/// For a segment that misses the ellipse: its clearance when the ellipse's point nearest its line
/// projects inside it (the line's distance); `None` when the nearer endpoint decides.
#[inline]
fn line_clearance(a: &Point, b: &Point, e: &EllipseShape) -> Option<f64> {
    let (pa, pb) = (e.to_local(a), e.to_local(b));
    let d = pb - pa;
    let len = d.norm();
    if len == 0.0 {
        return None;
    }
    // Unit normal of the line, pointing from the ellipse's centre toward the line.
    let mut n = Point::new(-d.y, d.x) / len;
    let offset = n.dot(&pa);
    if offset < 0.0 {
        n = -n;
    }
    let support = ((e.a * n.x) * (e.a * n.x) + (e.b * n.y) * (e.b * n.y)).sqrt();
    let line_distance = offset.abs() - support;
    if line_distance <= 0.0 {
        return None;
    }
    let touch = Point::new(e.a * e.a * n.x, e.b * e.b * n.y) / support;
    let t = (touch - pa).dot(&d) / (len * len);
    (0.0..=1.0).contains(&t).then_some(line_distance)
}

/// Whether a segment known to miss the ellipse keeps `margin` from it: `missing_clearance >=
/// margin`, with the endpoints' cheap bounds (`point_clear`) before their exact distances.
pub fn missing_clear(a: &Point, b: &Point, e: &EllipseShape, margin: f64) -> bool {
    match line_clearance(a, b, e) {
        Some(d) => d >= margin,
        None => e.point_clear(a, margin) && e.point_clear(b, margin),
    }
}

/// An estimate of the clearance of a segment for the cost's violation term, where only the sign
/// must be exact and the depth steers the penalty: exact (closed form) for a segment that misses
/// the ellipse; for one that enters it, minus a lower bound on its depth in closed form: in the
/// frame where the ellipse is the unit circle the segment comes within `rho` of the centre, and
/// that frame shrinks distances by at most `min(a, b)`, so the point there is at least
/// `(1 - rho) min(a, b)` deep. Never positive for a segment that enters; deeper scores deeper.
pub fn segment_ellipse_clearance_estimate(a: &Point, b: &Point, e: &EllipseShape) -> f64 {
    let rho = scaled_centre_distance(a, b, e);
    if rho > 1.0 {
        // Only steering: the endpoints' distances to 15 m (`band_distance`) do.
        return match line_clearance(a, b, e) {
            Some(d) => d,
            None => e.band_distance(a, f64::INFINITY).min(e.band_distance(b, f64::INFINITY)),
        };
    }
    (-(1.0 - rho) * e.a.min(e.b)).min(-f64::MIN_POSITIVE)
}

/// Golden-section search for the minimum of `f`, unimodal on [`lo`, `hi`], until the bracket is
/// narrower than `tolerance`: the last two interior points with their values.
pub(crate) fn golden_section(
    f: impl Fn(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    tolerance: f64,
) -> ((f64, f64), (f64, f64)) {
    let inv_phi = (5.0_f64.sqrt() - 1.0) / 2.0;
    let mut x1 = hi - inv_phi * (hi - lo);
    let mut x2 = lo + inv_phi * (hi - lo);
    let mut f1 = f(x1);
    let mut f2 = f(x2);
    while hi - lo > tolerance {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - inv_phi * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + inv_phi * (hi - lo);
            f2 = f(x2);
        }
    }
    ((x1, f1), (x2, f2))
}

/// The golden-section search for the smallest signed distance along the segment: exact because the
/// signed distance to a convex set is a convex function of the point, hence of the parameter.
fn golden_segment_clearance(a: &Point, b: &Point, e: &EllipseShape) -> f64 {
    let f = |t: f64| e.signed_distance(&(a + (b - a) * t));
    let length = (b - a).norm();
    // Near the minimum the distance is flat to second order, so 1e-7 km along the segment is ample.
    let tolerance = if length > 0.0 { 1e-7 / length.max(1.0) } else { 1.0 };
    let ((_, f1), (_, f2)) = golden_section(f, 0.0, 1.0, tolerance);
    f1.min(f2).min(f(0.0)).min(f(1.0))
}

/// Smallest distance over `s` in [0, 1] between two points moving linearly: the first from `p0` to
/// `p1`, the second from `q0` to `q1`, both over the same time interval. Closed form.
#[inline]
pub fn closest_approach(p0: &Point, p1: &Point, q0: &Point, q1: &Point) -> f64 {
    let r0 = p0 - q0;
    let dv = (p1 - p0) - (q1 - q0);
    let dv2 = dv.norm_squared();
    let s = if dv2 <= f64::MIN_POSITIVE { 0.0 } else { (-r0.dot(&dv) / dv2).clamp(0.0, 1.0) };
    (r0 + dv * s).norm()
}

/// Unsigned turn angle in [0, pi] between direction `u` and direction `v`: `atan2(|u x v|, u . v)`,
/// within a few ulps of libm's (tested), at a fraction of its cost; it was a fifth of a plan's time.
/// Written without branches on the angle (selects only): turn angles are random in a search, so
/// branches on them mispredict half the time.
#[inline]
pub fn turn_angle(u: &Point, v: &Point) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let across = (u.x * v.y - u.y * v.x).abs();
    let along = u.dot(v);
    if across == 0.0 && along == 0.0 {
        return 0.0;
    }
    // atan(r) for r = small / large in [0, 1]: atan(k / 16) for the nearest k, plus atan of the
    // remainder (r - k/16) / (1 + r k/16), at most 1/32, where six terms of the series suffice. Two
    // divisions cost fewer instructions than finding k by comparisons (this is throughput-bound).
    let (small, large) = (across.min(along.abs()), across.max(along.abs()));
    let r = small / large;
    let k = ((r * 16.0 + 0.5) as usize).min(16);
    let reference = k as f64 / 16.0;
    let reduced = ATAN_SIXTEENTHS[k] + atan_small((r - reference) / (1.0 + r * reference));
    // Undo the swap of the two legs (angles past pi / 4), then the sign of the dot product.
    let acute = if across > along.abs() { FRAC_PI_2 - reduced } else { reduced };
    if along < 0.0 { PI - acute } else { acute }
}

/// atan(k / 16), k = 0..16.
#[allow(clippy::excessive_precision)]
const ATAN_SIXTEENTHS: [f64; 17] = [
    0.0,
    0.062_418_809_995_957_35,
    0.124_354_994_546_761_44,
    0.185_347_949_995_694_76,
    0.244_978_663_126_864_14,
    0.302_884_868_374_971_4,
    0.358_770_670_270_572_25,
    0.412_410_441_597_387_3,
    0.463_647_609_000_806_1,
    0.512_389_460_310_737_7,
    0.558_599_315_343_562_4,
    0.602_287_346_134_964_2,
    0.643_501_108_793_284_4,
    0.682_316_554_874_748_1,
    0.718_829_999_621_624_5,
    0.753_151_280_962_194_4,
    std::f64::consts::FRAC_PI_4,
];

/// atan(t) for |t| <= 1/32 by its Taylor series to t^11: the first term left out, t^13 / 13, is
/// below 7e-20 t.
#[inline]
fn atan_small(t: f64) -> f64 {
    let z = t * t;
    let z2 = z * z;
    // Estrin's scheme: independent pairs, a short chain of dependent operations.
    let (c3, c5, c7, c9, c11) = (1.0 / 3.0, 1.0 / 5.0, 1.0 / 7.0, 1.0 / 9.0, 1.0 / 11.0);
    let g = (c5 * z - c3) + z2 * ((c9 * z - c7) - c11 * z2);
    t + t * z * g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn point_segment_distance_interior_and_endpoints() {
        assert!((point_segment_distance(&p(1.0, 2.0), &p(0.0, 0.0), &p(3.0, 0.0)) - 2.0).abs() < 1e-15);
        assert!((point_segment_distance(&p(-3.0, 4.0), &p(0.0, 0.0), &p(3.0, 0.0)) - 5.0).abs() < 1e-15);
        assert!((point_segment_distance(&p(1.0, 1.0), &p(2.0, 2.0), &p(2.0, 2.0)) - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn segment_cutting_a_circle_between_its_endpoints_is_negative() {
        // Both endpoints are 10 km away from the disc; the middle passes 1 km from the centre.
        let c = segment_circle_clearance(&p(-10.0, 1.0), &p(10.0, 1.0), &p(0.0, 0.0), 3.0);
        assert!((c - (1.0 - 3.0)).abs() < 1e-15);
    }

    #[test]
    fn ellipse_signed_distance_on_axes_and_inside() {
        let e = EllipseShape::new(p(0.0, 0.0), 4.0, 2.0, 0.0);
        assert!((e.signed_distance(&p(7.0, 0.0)) - 3.0).abs() < 1e-12);
        assert!((e.signed_distance(&p(0.0, 5.0)) - 3.0).abs() < 1e-12);
        assert!((e.signed_distance(&p(0.0, 0.0)) + 2.0).abs() < 1e-12);
        assert!((e.signed_distance(&p(3.0, 0.0)) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn rotated_ellipse_matches_unrotated_after_rotation() {
        let angle = 0.7_f64;
        let e = EllipseShape::new(p(5.0, -2.0), 6.0, 1.5, angle);
        let base = EllipseShape::new(p(0.0, 0.0), 6.0, 1.5, 0.0);
        for &(x, y) in &[(9.0, 1.0), (-1.0, 4.0), (0.3, 0.2), (12.0, -7.0)] {
            let q = p(x, y);
            let world = e.center + nalgebra::Rotation2::new(angle) * q;
            assert!((e.signed_distance(&world) - base.signed_distance(&q)).abs() < 1e-9);
        }
    }

    #[test]
    fn ellipse_distance_matches_dense_boundary_sampling() {
        // Independent truth: the minimum over 200k boundary points.
        let e = EllipseShape::new(p(1.0, 2.0), 5.0, 2.0, 0.4);
        let boundary: Vec<Point> = (0..200_000)
            .map(|k| {
                let th = k as f64 / 200_000.0 * std::f64::consts::TAU;
                e.center + nalgebra::Rotation2::new(0.4) * p(5.0 * th.cos(), 2.0 * th.sin())
            })
            .collect();
        for &(x, y) in &[(9.0, 6.0), (-6.0, 0.5), (2.0, 2.5), (1.0, -3.0)] {
            let q = p(x, y);
            let sampled = boundary.iter().map(|b| (b - q).norm()).fold(f64::INFINITY, f64::min);
            assert!((e.signed_distance(&q).abs() - sampled).abs() < 1e-6, "{q:?}");
        }
    }

    #[test]
    fn segment_ellipse_clearance_closed_forms() {
        let e = EllipseShape::new(p(0.0, 0.0), 4.0, 2.0, 0.0);
        // A horizontal segment above the ellipse: nearest approach is at the top vertex.
        assert!((segment_ellipse_clearance(&p(-10.0, 3.0), &p(10.0, 3.0), &e) - 1.0).abs() < 1e-9);
        // Passing through the centre: deepest point is the centre, at depth b.
        assert!((segment_ellipse_clearance(&p(-10.0, 0.0), &p(10.0, 0.0), &e) + 2.0).abs() < 1e-9);
        // A vertical segment to the right ending short of the ellipse.
        assert!((segment_ellipse_clearance(&p(6.0, -1.0), &p(6.0, 1.0), &e) - 2.0).abs() < 1e-9);
        assert!(segment_intersects_ellipse(&p(-10.0, 1.9), &p(10.0, 1.9), &e));
        assert!(!segment_intersects_ellipse(&p(-10.0, 2.1), &p(10.0, 2.1), &e));
    }

    #[test]
    fn closed_form_segment_clearance_agrees_with_the_golden_section_search() {
        // Two implementations: the support-point closed form for segments that miss the ellipse,
        // and the search over the segment's parameter (exact by convexity); thin and round
        // ellipses, segments near, far, parallel to an axis and ending close by.
        let mut u = crate::testing::uniform(5);
        let mut missed = 0;
        for _ in 0..4000 {
            let a_axis = 0.5 + 15.0 * u();
            let e = EllipseShape::new(p(50.0, 50.0), a_axis, a_axis * (0.1 + 0.9 * u()), 7.0 * u());
            let q0 = p(50.0 + 40.0 * (u() - 0.5), 50.0 + 40.0 * (u() - 0.5));
            let q1 = if u() < 0.1 {
                q0 + p(10.0 * (u() - 0.5), 0.0)
            } else {
                p(50.0 + 40.0 * (u() - 0.5), 50.0 + 40.0 * (u() - 0.5))
            };
            let fast = segment_ellipse_clearance(&q0, &q1, &e);
            let slow = golden_segment_clearance(&q0, &q1, &e);
            assert!((fast - slow).abs() <= 1e-8 * slow.abs().max(1.0), "{fast} vs {slow}: {q0:?} {q1:?} {e:?}");
            missed += usize::from(fast > 0.0);
        }
        assert!(missed > 1000);
    }

    #[test]
    fn violation_estimate_has_the_exact_sign_and_never_overstates_the_depth() {
        let mut u = crate::testing::uniform(13);
        for _ in 0..4000 {
            let a_axis = 0.5 + 15.0 * u();
            let e = EllipseShape::new(p(0.0, 0.0), a_axis, a_axis * (0.1 + 0.9 * u()), 7.0 * u() - 3.5);
            let q0 = p(40.0 * (u() - 0.5), 40.0 * (u() - 0.5));
            let q1 = p(40.0 * (u() - 0.5), 40.0 * (u() - 0.5));
            let exact = segment_ellipse_clearance(&q0, &q1, &e);
            let estimate = segment_ellipse_clearance_estimate(&q0, &q1, &e);
            if exact > 0.0 {
                // Missing it: the exact line distance, or the endpoints' distances to 15 m where
                // they are within 3 km (where the violation term asks: inside the margin).
                let tolerance = if exact < 3.0 { 1.5e-2 } else { 0.05 * exact };
                assert!(estimate > 0.0 && (estimate - exact).abs() <= tolerance, "{estimate} vs {exact}");
            } else if exact < -1e-9 {
                assert!(estimate < 0.0 && estimate >= exact - 1e-9, "{estimate} vs {exact}");
            }
        }
    }

    #[test]
    fn band_distance_is_within_15_m_of_the_exact_distance_outside() {
        let mut u = crate::testing::uniform(9);
        let mut worst = 0.0_f64;
        for _ in 0..20_000 {
            let a = 0.5 + 15.0 * u();
            let e = EllipseShape::new(p(10.0, -5.0), a, a / (1.0 + 9.0 * u()), 7.0 * u() - 3.5);
            let q = e.center + p(40.0 * (u() - 0.5), 40.0 * (u() - 0.5));
            let exact = e.signed_distance(&q);
            let fast = e.band_distance(&q, 3.0);
            if exact > 0.0 && exact <= 3.0 {
                // Within the reach of any danger band the weight reads (margin + band).
                worst = worst.max((fast - exact).abs());
            } else if exact > 3.0 {
                assert!(fast > 2.9, "{fast} vs {exact}");
            } else {
                assert!(fast <= 0.0);
            }
        }
        // Measured: 14.3 m (three steps: 1.8 m).
        assert!(worst < 1.5e-2, "{worst}");
    }

    #[test]
    fn closest_approach_head_on_and_parallel() {
        // Head-on: they meet in the middle.
        assert!(closest_approach(&p(0.0, 0.0), &p(10.0, 0.0), &p(10.0, 1.0), &p(0.0, 1.0)) - 1.0 < 1e-15);
        // Same velocity: constant separation.
        let d = closest_approach(&p(0.0, 0.0), &p(10.0, 0.0), &p(0.0, 3.0), &p(10.0, 3.0));
        assert!((d - 3.0).abs() < 1e-15);
        // Closest approach at the end of the interval.
        let d = closest_approach(&p(0.0, 0.0), &p(1.0, 0.0), &p(5.0, 0.0), &p(5.0, 0.0));
        assert!((d - 4.0).abs() < 1e-15);
    }

    #[test]
    fn hull_distances() {
        let square = [p(0.0, 0.0), p(2.0, 2.0), p(2.0, 0.0), p(0.0, 2.0)]; // vertices out of order
        assert_eq!(hull_distance(&p(1.0, 1.0), &square), 0.0);
        assert_eq!(hull_distance(&p(1.9, 0.1), &square), 0.0);
        assert!((hull_distance(&p(1.0, -3.0), &square) - 3.0).abs() < 1e-15);
        assert!((hull_distance(&p(5.0, 6.0), &square) - 5.0).abs() < 1e-15); // from the corner (2, 2)
        // A triangle with a vertex inside the others' hull, and a segment (collinear) hull.
        let fan = [p(0.0, 0.0), p(4.0, 0.0), p(0.0, 4.0), p(1.0, 1.0)];
        assert!((hull_distance(&p(3.0, 3.0), &fan) - 2f64.sqrt()).abs() < 1e-15);
        let line = [p(0.0, 0.0), p(4.0, 0.0)];
        assert!((hull_distance(&p(2.0, 1.5), &line) - 1.5).abs() < 1e-15);
        assert!((hull_distance(&p(7.0, 4.0), &[p(3.0, 1.0)]) - 5.0).abs() < 1e-15);
        assert_eq!(hull_distance(&p(0.0, 0.0), &[]), f64::INFINITY);
        assert_eq!(bounding_box(&fan), Some((p(0.0, 0.0), p(4.0, 4.0))));
        assert_eq!(bounding_box(&[]), None);
    }

    #[test]
    fn turn_angle_agrees_with_libm_atan2() {
        let mut u = crate::testing::uniform(4);
        let mut next = move || 2.0 * u() - 1.0;
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            // Magnitudes from 1e-9 to 1e5, and directions near where the reduction changes.
            let scale = 10f64.powf(14.0 * next().abs() - 9.0);
            let (u, v) = match k % 4 {
                0 => (p(next(), next()), p(next(), next())),
                1 => (p(1.0, 0.0), p(1.0, ((k / 4 % 16) as f64 + 0.5) / 16.0 * (1.0 + 1e-12 * next()))),
                2 => (p(1.0, 0.0), p(next(), next().abs() + 1.0 + 1e-12 * next())),
                _ => (p(next(), next()), p(next() * 1e-9, next())),
            };
            let (u, v) = (u * scale, v * scale);
            let cross = u.x * v.y - u.y * v.x;
            let exact = cross.atan2(u.dot(&v)).abs();
            let ulps = (turn_angle(&u, &v) - exact).abs() / (exact.abs().max(f64::MIN_POSITIVE) * f64::EPSILON);
            worst = worst.max(ulps);
        }
        assert!(worst <= 4.0, "{worst} ulps");
    }

    #[test]
    fn turn_angles() {
        assert!((turn_angle(&p(1.0, 0.0), &p(0.0, 1.0)) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((turn_angle(&p(1.0, 0.0), &p(0.0, -1.0)) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!(turn_angle(&p(2.0, 2.0), &p(1.0, 1.0)).abs() < 1e-15);
        assert_eq!(turn_angle(&p(1.0, 0.0), &p(-3.0, 0.0)), std::f64::consts::PI);
        assert_eq!(turn_angle(&p(1.0, 0.0), &p(0.0, 0.0)), 0.0);
        assert!((turn_angle(&p(1.0, 0.0), &p(1.0, 1.0)) - std::f64::consts::FRAC_PI_4).abs() < 1e-16);
        assert!((turn_angle(&p(1.0, 0.0), &p(-1.0, -1.0)) - 0.75 * std::f64::consts::PI).abs() < 4e-16);
    }

    #[test]
    fn depth_near_the_centre_of_a_near_circle_is_exact() {
        // Found by fuzzing: solving for s lost relative precision where s + 1 is tiny (4 cm at 30 km).
        for (a, b) in [(29.999999999972715, 30.0), (30.0, 30.0), (30.0, 29.9), (50.0, 3.0)] {
            let e = EllipseShape::new(Point::new(160.0, 160.0), a, b, 7.0);
            for offset in [1e-12, 1e-9, 1e-6, 1e-3] {
                let p = Point::new(160.0 + offset, 160.0 - 0.7 * offset);
                let d = e.signed_distance(&p);
                // The depth at the centre is the smaller semi-axis; within |offset| of it nearby.
                let from_centre = (p - e.center).norm();
                assert!((d + a.min(b)).abs() <= from_centre + 1e-9, "{a} {b} {offset}: {d}");
            }
        }
    }

    #[test]
    fn points_just_off_an_axis_of_a_circular_ellipse_get_the_circle_distance() {
        // Found by fuzzing: with the local y a hair above 0 (1e-36) Newton crept from the bracket's
        // lower end and stopped far from the root (-592 km for a 30 km circle).
        let e = EllipseShape::new(Point::new(-10.0, -3e-36), 30.0, 30.0, 1.4e-309);
        for p in [Point::new(0.0, 0.0), Point::new(23.216, 0.0), Point::new(-10.0, 1e-30), Point::new(5.0, -1e-20)] {
            let circle = (p - e.center).norm() - 30.0;
            assert!((e.signed_distance(&p) - circle).abs() < 1e-9, "{p:?}: {} vs {circle}", e.signed_distance(&p));
        }
        // And an elongated ellipse, against dense sampling of its boundary.
        let e = EllipseShape::new(Point::new(0.0, 0.0), 40.0, 2.0, 0.0);
        for p in [Point::new(10.0, 1e-40), Point::new(39.0, 1e-300), Point::new(3.0, 1e-12)] {
            let sampled = (0..200_000)
                .map(|k| {
                    let t = k as f64 / 200_000.0 * std::f64::consts::TAU;
                    (Point::new(40.0 * t.cos(), 2.0 * t.sin()) - p).norm()
                })
                .fold(f64::INFINITY, f64::min);
            let d = e.signed_distance(&p);
            assert!((d.abs() - sampled).abs() < 1e-6, "{p:?}: {d} vs {sampled}");
        }
    }
}
