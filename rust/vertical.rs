//! The vertical part of a 3-D problem: the band above the ground the UAV stays in, its climb and
//! descent limits, the ends' altitudes and the threat volumes that have a floor or a ceiling.
//!
//! Altitudes are metres above mean sea level, horizontal coordinates km; along a segment the altitude
//! is linear in the horizontal distance flown.
//!
//! - The **exact check** (`Vertical::check`): the band against the ground of every cell a segment
//!   touches (exact per cell: the altitude is linear, so the ends of the segment's part in the cell
//!   decide), the climb and descent angles, and each bounded volume: the part of a segment whose
//!   altitude lies within the volume's floor and ceiling (widened by the vertical margin) keeps the
//!   horizontal margin from its footprint.
//! - The **profile** (`Vertical::decode`): the altitudes a horizontal polyline is flown at. Its knots
//!   are the polyline's vertices and every crossing of a cell edge, so the band holds between knots;
//!   each piece between knots has its allowed altitudes (the band of its cells, minus the bounded
//!   volumes whose footprint it comes within the margin of: above or below them). Backward from the
//!   end, the altitudes from which the end can still be reached within the climb limits are found
//!   at every knot (a union of intervals); forward from the start, each knot takes the reachable
//!   altitude closest to a target (the swarm's preference above the ground). A profile that cannot
//!   keep the constraints says by how much (`violation`), so a search can steer out of it; one that
//!   can is feasible by construction, and the exact check confirms it.

use std::sync::Arc;

use crate::error::{PlanError, Result};
use crate::geometry::{Point, point_segment_distance};
use crate::terrain::{Ground, Step};
use crate::world::Threat;

/// A threat volume with a floor or a ceiling (m AMSL; infinite when it has none).
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    pub threat: Threat,
    pub floor: f64,
    pub ceiling: f64,
}

/// The vertical part of a 3-D problem (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Vertical {
    pub ground: Arc<Ground>,
    /// The band above the ground, m: every point of the path stays within [ground + low, ground + high].
    pub agl_low: f64,
    pub agl_high: f64,
    /// Climb and descent limits as gradients (m per m).
    pub climb: f64,
    pub descent: f64,
    pub start_altitude: f64,
    pub goal_altitude: f64,
    /// Metres a path keeps above a volume's ceiling or below its floor.
    pub vertical_margin: f64,
    pub volumes: Vec<Volume>,
    /// Weight of the altitude gained (km), like length: the climb's energy.
    pub climb_weight: f64,
    /// A height above the ground to fly at where the band leaves room (None: the band's floor, where
    /// the shortest routes are).
    pub preferred: Option<HeightPreference>,
}

/// A preferred height above the ground and what straying from it costs: `weight` per km flown per
/// km of height away from it (so at weight 1, a kilometre flown 100 m off costs as 100 m of
/// length). It is also the altitude a profile seeks where nothing else asks for one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeightPreference {
    pub agl: f64,
    pub weight: f64,
}

/// The span of altitudes above the band's floor the swarm's preferences cover (m) when the band has
/// no ceiling (or a higher one: `Vertical::preference_span`).
const OPEN_BAND_SPAN_M: f64 = 500.0;

/// The exact check of a 3-D polyline against the vertical constraints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerticalCheck {
    /// Smallest clearance from the band, m: the least of altitude - (ground + low) and
    /// (ground + high) - altitude over the path (negative when it leaves the band; -inf over
    /// unknown terrain or off the grid).
    pub band_clearance: f64,
    /// The steepest climb and descent, degrees (0 when level).
    pub max_climb_deg: f64,
    pub max_descent_deg: f64,
    /// Smallest horizontal clearance beyond the margin, km, from any bounded volume over the parts of
    /// the path within its vertical extent (inf when none is reached).
    pub volume_clearance: f64,
    /// The first segment that fails (None when it all holds).
    pub first_failure: Option<usize>,
}

/// What a decoded profile costs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProfileTerms {
    /// 3-D length, km.
    pub length: f64,
    /// Altitude gained, km.
    pub climb: f64,
    /// How far the profile had to leave what is allowed, km (0 for a feasible profile).
    pub violation: f64,
    /// With a preferred height: the height away from it integrated over the horizontal distance
    /// flown, km x km (0 without one).
    pub deviation: f64,
    /// Altitude at the last knot, m.
    pub end_altitude: f64,
}

/// A decoded profile: the knots (the polyline's vertices and its cell-edge crossings), their
/// altitudes, and where each input vertex is among them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    pub points: Vec<Point>,
    pub altitudes: Vec<f64>,
    pub vertex_knots: Vec<usize>,
    pub terms: ProfileTerms,
}

/// A piece between two knots: its horizontal length and the range of its allowed intervals.
#[derive(Clone, Copy, Debug)]
struct Piece {
    length: f64,
    first: usize,
    count: usize,
    /// The highest ground under it, m (NaN off the grid).
    ground: f64,
}

impl Piece {
    /// The horizontal run, m, the forward pass's climb limits apply over: a little short of the
    /// length (rounding), nothing for a sliver (`MIN_PIECE_KM`).
    fn run(&self) -> f64 {
        if self.length < MIN_PIECE_KM { 0.0 } else { self.length * 1000.0 * GRADE_SLACK }
    }

    /// The run the backward pass allows: shorter still, so an altitude the forward pass takes on the
    /// bound of what it found reachable is reachable by it despite rounding.
    fn run_back(&self) -> f64 {
        if self.length < MIN_PIECE_KM { 0.0 } else { self.length * 1000.0 * GRADE_SLACK_BACK }
    }
}

/// Buffers of `decode`, kept between calls so the hot path does not allocate.
#[derive(Clone, Debug, Default)]
pub struct DecodeScratch {
    knots: Vec<Point>,
    knot_band: Vec<(f64, f64)>,
    knot_target_agl: Vec<f64>,
    knot_ground: Vec<f64>,
    vertex_knots: Vec<usize>,
    pieces: Vec<Piece>,
    allowed: Vec<(f64, f64)>,
    reach_first: Vec<usize>,
    reach: Vec<(f64, f64)>,
    near: Vec<usize>,
    work: Vec<(f64, f64)>,
    altitudes: Vec<f64>,
}

impl DecodeScratch {
    /// After a `decode`: the knots (the polyline's vertices and its cell-edge crossings) and their
    /// altitudes.
    pub fn knots(&self) -> (&[Point], &[f64]) {
        (&self.knots, &self.altitudes)
    }

    /// After a `decode`: where input vertex `i` is among the knots.
    pub fn vertex_knot(&self, i: usize) -> usize {
        self.vertex_knots[i]
    }

    /// After a `decode`: the altitudes at knot `k` from which the end can still be reached (a union
    /// of intervals, in order).
    pub fn reach_at(&self, k: usize) -> &[(f64, f64)] {
        &self.reach[self.reach_first[k]..self.reach_first[k + 1]]
    }
}

const EMPTY: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);

/// The profile keeps this far (m) inside the band's limits: the exact check grows cells by the
/// rounding allowance, which reads the next cell's band a micrometre beyond a crossing.
const BAND_SLACK_M: f64 = 1e-3;

/// The lowest altitude (m) an end of a path at `p` should take by default: the highest ground of the
/// cells it touches plus the band's floor `low`, and `BAND_SLACK_M` more on a cell's edge or corner.
/// The exact check reads the cells beyond an edge a rounding allowance before it, where a path
/// climbing onto an end on the floor is a few tenths of a micrometre lower: without the slack such
/// an end fails it (NaN off the grid).
pub fn end_floor(ground: &Ground, p: &Point, low: f64) -> f64 {
    ground.at(p).0 + low + if ground.on_edge(p) { BAND_SLACK_M } else { 0.0 }
}

/// The profile keeps its altitude over pieces shorter than this (km): the cells' rounding allowance
/// cuts a segment 2e-9 km either side of every cell edge, and a climb over such a sliver would be
/// all rounding (its checked gradient off by a relative 1e-7).
const MIN_PIECE_KM: f64 = 1e-6;

/// The profile climbs and descends at most this share of the limits, so rounding in the lengths
/// of the pieces never takes a checked climb over them.
const GRADE_SLACK: f64 = 1.0 - 1e-9;
const GRADE_SLACK_BACK: f64 = 1.0 - 2e-9;

/// The intersection of two altitude intervals (empty ones included), for the profile and the
/// terrain field's sweep: their values are never NaN (bands are finite or empty, and an empty
/// interval is tested before anything is subtracted from its ends), so `larger` and `smaller` do,
/// one instruction each where `f64::max` and `min` take four in these innermost loops. The exact
/// check, which must read NaN as failing, keeps the NaN-aware ones.
#[inline]
pub(crate) fn meet(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (larger(a.0, b.0), smaller(a.1, b.1))
}

/// `f64::max` for values that are never NaN (see `meet`).
#[inline]
pub(crate) fn larger(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// `f64::min` for values that are never NaN (see `meet`).
#[inline]
pub(crate) fn smaller(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// Whether an interval holds nothing (its ends crossed, or NaN).
fn is_empty(a: (f64, f64)) -> bool {
    matches!(a.0.partial_cmp(&a.1), None | Some(std::cmp::Ordering::Greater))
}

impl Vertical {
    /// Checks the settings (band, gradients, margin) and that the ends lie on the grid.
    pub fn validate(&self) -> Result<()> {
        if !(self.agl_low.is_finite() && self.agl_high > self.agl_low) {
            return Err(PlanError::input(
                "agl_limits_m",
                format!("({}, {})", self.agl_low, self.agl_high),
                "must be finite low < high (high may be infinite)",
            ));
        }
        for (name, v) in [("max_climb", self.climb), ("max_descent", self.descent)] {
            if v.is_nan() || v <= 0.0 {
                return Err(PlanError::input(name, v, "must be a gradient > 0"));
            }
        }
        for (name, v) in [("start_altitude_m", self.start_altitude), ("goal_altitude_m", self.goal_altitude)] {
            if !v.is_finite() {
                return Err(PlanError::input(name, v, "must be finite"));
            }
        }
        if !(self.climb_weight.is_finite() && self.climb_weight >= 0.0) {
            return Err(PlanError::config("weight_climb", self.climb_weight, "must be finite and >= 0"));
        }
        if let Some(h) = &self.preferred {
            if !(h.agl >= self.agl_low && h.agl <= self.agl_high && h.agl.is_finite()) {
                return Err(PlanError::input(
                    "preferred_agl_m",
                    h.agl,
                    format!("must lie within agl_limits_m = ({}, {})", self.agl_low, self.agl_high),
                ));
            }
            if !(h.weight.is_finite() && h.weight >= 0.0) {
                return Err(PlanError::config("weight_height", h.weight, "must be finite and >= 0"));
            }
        }
        if !(self.vertical_margin.is_finite() && self.vertical_margin >= 0.0) {
            return Err(PlanError::input("vertical_margin_m", self.vertical_margin, "must be finite and >= 0"));
        }
        for (i, v) in self.volumes.iter().enumerate() {
            if v.floor.is_nan() || v.ceiling.is_nan() || v.floor >= v.ceiling {
                return Err(PlanError::input(
                    format!("volumes[{i}]"),
                    format!("floor {} ceiling {}", v.floor, v.ceiling),
                    "must have floor < ceiling",
                ));
            }
        }
        Ok(())
    }

    /// The band's interval at a cell: [highest ground + low, lowest ground + high] (empty if unknown).
    #[inline]
    fn cell_band(&self, row: usize, col: usize) -> (f64, f64) {
        let (top, bottom) = self.ground.cell(row, col);
        if top.is_nan() { EMPTY } else { (top + self.agl_low, bottom + self.agl_high) }
    }

    /// The band at a point (the cells holding it together; empty off the grid or over unknown ground).
    pub fn band_at(&self, p: &Point) -> (f64, f64) {
        let (top, bottom) = self.ground.at(p);
        if top.is_nan() { EMPTY } else { (top + self.agl_low, bottom + self.agl_high) }
    }

    /// The exact check of the polyline `points` flown at `altitudes` (one per point), the volumes'
    /// horizontal margin `margin` km.
    pub fn check(&self, points: &[Point], altitudes: &[f64], margin: f64) -> VerticalCheck {
        let mut out = VerticalCheck {
            band_clearance: f64::INFINITY,
            max_climb_deg: 0.0,
            max_descent_deg: 0.0,
            volume_clearance: f64::INFINITY,
            first_failure: None,
        };
        let fail = |k: usize, out: &mut VerticalCheck| {
            if out.first_failure.is_none() {
                out.first_failure = Some(k);
            }
        };
        for (k, w) in points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (za, zb) = (altitudes[k], altitudes[k + 1]);
            let h = (b - a).norm();
            let dz = zb - za;
            let grade = if h > 0.0 {
                dz / (1000.0 * h)
            } else if dz == 0.0 {
                0.0
            } else {
                dz.signum() * f64::INFINITY
            };
            let angle = grade.atan().to_degrees();
            out.max_climb_deg = out.max_climb_deg.max(angle);
            out.max_descent_deg = out.max_descent_deg.max(-angle);
            if grade > self.climb || -grade > self.descent {
                fail(k, &mut out);
            }
            if !self.ground.covers(&a, &b) {
                out.band_clearance = f64::NEG_INFINITY;
                fail(k, &mut out);
                continue;
            }
            let mut worst = f64::INFINITY;
            self.ground.touching(&a, &b, &mut |t| {
                if self.ground.cell(t.row, t.col).0.is_nan() {
                    worst = f64::NEG_INFINITY; // unknown ground is never flown over
                    return;
                }
                let (lo, hi) = self.cell_band(t.row, t.col);
                let (z0, z1) = (za + t.t0 * dz, za + t.t1 * dz);
                worst = worst.min(z0.min(z1) - lo).min(hi - z0.max(z1));
            });
            out.band_clearance = out.band_clearance.min(worst);
            if worst < 0.0 {
                fail(k, &mut out);
            }
            for v in &self.volumes {
                let Some((t0, t1)) = self.within_volume(v, za, zb) else { continue };
                let d = b - a;
                let clearance = v.threat.segment_clearance(&(a + d * t0), &(a + d * t1)) - margin;
                out.volume_clearance = out.volume_clearance.min(clearance);
                if clearance < 0.0 {
                    fail(k, &mut out);
                }
            }
        }
        out
    }

    /// The parameters of the part of a segment from altitude `za` to `zb` strictly within the
    /// volume's vertical extent widened by the vertical margin (None when it stays above or below;
    /// exactly at the margin is clear, as the horizontal margin is).
    fn within_volume(&self, v: &Volume, za: f64, zb: f64) -> Option<(f64, f64)> {
        let (lo, hi) = (v.floor - self.vertical_margin, v.ceiling + self.vertical_margin);
        let dz = zb - za;
        if dz == 0.0 {
            return (za > lo && za < hi).then_some((0.0, 1.0));
        }
        let (a, b) = ((lo - za) / dz, (hi - za) / dz);
        let (t0, t1) = (a.min(b).max(0.0), a.max(b).min(1.0));
        (t0 < t1).then_some((t0, t1))
    }

    /// Decodes the altitudes of the polyline `points` (see the module docs) from `start_altitude`
    /// at its first point, to `end_altitude` at its last when given; `target_agl` (one per point,
    /// m above the ground) are the altitudes sought, linear between points. `margin` is the
    /// volumes' horizontal margin, km. Fills `scratch`; returns the profile's terms.
    pub fn decode(
        &self,
        points: &[Point],
        start_altitude: f64,
        end_altitude: Option<f64>,
        target_agl: &[f64],
        margin: f64,
        scratch: &mut DecodeScratch,
    ) -> ProfileTerms {
        self.decode_within(points, start_altitude, end_altitude.map(|z| (z, z)), target_agl, margin, scratch)
    }

    /// `decode` to an end altitude anywhere in `end` (an interval) when given.
    pub fn decode_within(
        &self,
        points: &[Point],
        start_altitude: f64,
        end: Option<(f64, f64)>,
        target_agl: &[f64],
        margin: f64,
        scratch: &mut DecodeScratch,
    ) -> ProfileTerms {
        self.knots(points, target_agl, margin, scratch);
        if scratch.pieces.iter().all(|p| p.count == 1) {
            self.feasible_back_single(end, scratch);
        } else {
            self.feasible_back(end, scratch);
        }
        self.forward(start_altitude, end, scratch)
    }

    /// `feasible_back` where every piece allows one interval (no volume near the polyline, the common
    /// case): one interval per knot, no unions to merge.
    fn feasible_back_single(&self, end: Option<(f64, f64)>, s: &mut DecodeScratch) {
        let n = s.knots.len();
        s.reach.clear();
        s.reach.resize(n, EMPTY);
        s.reach_first.clear();
        s.reach_first.extend(0..=n);
        if n == 0 {
            return;
        }
        s.reach[n - 1] = match end {
            Some(window) => meet(s.knot_band[n - 1], window),
            None => s.knot_band[n - 1],
        };
        for k in (0..n - 1).rev() {
            let piece = s.pieces[k];
            let run = piece.run_back();
            let allowed = s.allowed[piece.first];
            let there = meet(s.reach[k + 1], allowed);
            s.reach[k] = if is_empty(there) {
                EMPTY
            } else {
                meet(meet((there.0 - self.climb * run, there.1 + self.descent * run), allowed), s.knot_band[k])
            };
        }
    }

    /// `decode`, with the knots and their altitudes returned.
    pub fn profile(
        &self,
        points: &[Point],
        start_altitude: f64,
        end_altitude: Option<f64>,
        target_agl: &[f64],
        margin: f64,
    ) -> Profile {
        let mut s = DecodeScratch::default();
        let terms = self.decode(points, start_altitude, end_altitude, target_agl, margin, &mut s);
        Profile { points: s.knots, altitudes: s.altitudes, vertex_knots: s.vertex_knots, terms }
    }

    /// The band's interval over ground (highest `top`, lowest `bottom`), `slack` m inside each limit;
    /// empty over unknown ground.
    #[inline]
    fn band_of(&self, top: f64, bottom: f64, slack: f64) -> (f64, f64) {
        if top.is_nan() { EMPTY } else { (top + self.agl_low + slack, bottom + self.agl_high - slack) }
    }

    /// The height above the ground a profile seeks where it is given none: the preferred height,
    /// else the band's floor.
    pub fn default_target(&self) -> f64 {
        self.preferred.map_or(self.agl_low, |h| h.agl)
    }

    /// The cost of a deviation from the preferred height (km x km, `ProfileTerms::deviation`), like
    /// length (0 without a preferred height).
    #[inline]
    pub fn deviation_cost(&self, deviation: f64) -> f64 {
        self.preferred.map_or(0.0, |h| h.weight * deviation)
    }

    /// The heights above the band's floor the swarm's altitude preferences cover (m): up to its
    /// ceiling, or `OPEN_BAND_SPAN_M` when that is higher or open.
    pub fn preference_span(&self) -> f64 {
        (self.agl_high - self.agl_low).min(OPEN_BAND_SPAN_M)
    }

    /// The most a deviation counts (m): the farther of the preferences' limits from the preferred
    /// height.
    pub fn deviation_cap(&self, h: &HeightPreference) -> f64 {
        (h.agl - self.agl_low).max(self.agl_low + self.preference_span() - h.agl).max(0.0)
    }

    /// After a `decode` into `s`: the deviation from the preferred height (km x km) of its profile
    /// between knots `first` and `end` (0 without a preferred height).
    pub fn deviation_between(&self, s: &DecodeScratch, first: usize, end: usize) -> f64 {
        let Some(h) = &self.preferred else { return 0.0 };
        (first..end).map(|j| self.piece_deviation(h, &s.pieces[j], s.altitudes[j], s.altitudes[j + 1])).sum()
    }

    /// A piece's deviation from the preferred height (km x km) flown from altitude `z0` to `z1`
    /// (0 off the grid).
    #[inline]
    fn piece_deviation(&self, h: &HeightPreference, piece: &Piece, z0: f64, z1: f64) -> f64 {
        if piece.ground.is_finite() {
            piece.length * self.mean_deviation(h, z0 - piece.ground, z1 - piece.ground)
        } else {
            0.0
        }
    }

    /// The mean distance (km) from the preferred height over a piece whose height above the ground
    /// runs linearly from `a` to `b` (m), each end's counted up to `deviation_cap`.
    #[inline]
    fn mean_deviation(&self, h: &HeightPreference, a: f64, b: f64) -> f64 {
        let cap = self.deviation_cap(h);
        let (a, b) = ((a - h.agl).clamp(-cap, cap) / 1000.0, (b - h.agl).clamp(-cap, cap) / 1000.0);
        if a * b >= 0.0 {
            0.5 * (a.abs() + b.abs())
        } else {
            // It crosses the preferred height: two triangles.
            0.5 * (a * a + b * b) / (a.abs() + b.abs())
        }
    }

    /// The knots (the polyline's vertices and every crossing of a cell edge, in order), the band at
    /// each, the pieces between them and their allowed intervals.
    fn knots(&self, points: &[Point], target_agl: &[f64], margin: f64, s: &mut DecodeScratch) {
        s.knots.clear();
        s.knot_band.clear();
        s.knot_target_agl.clear();
        s.knot_ground.clear();
        s.vertex_knots.clear();
        s.pieces.clear();
        s.allowed.clear();
        let Some(&first) = points.first() else { return };
        let (top, bottom) = self.ground.at(&first);
        s.vertex_knots.push(0);
        s.knots.push(first);
        s.knot_band.push(self.band_of(top, bottom, 0.0));
        s.knot_target_agl.push(target_agl.first().copied().unwrap_or(self.default_target()));
        s.knot_ground.push(top);
        for (k, w) in points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let (ga, gb) = (target_agl.get(k).copied(), target_agl.get(k + 1).copied());
            let (ga, gb) = (ga.unwrap_or(self.default_target()), gb.or(ga).unwrap_or(self.default_target()));
            let (d, len) = (b - a, (b - a).norm());
            s.near.clear();
            for (i, v) in self.volumes.iter().enumerate() {
                if point_segment_distance(&v.threat.center(), &a, &b) <= v.threat.bounding_radius() + margin {
                    s.near.push(i);
                }
            }
            if !self.ground.covers(&a, &b) {
                // Off the grid: nothing is allowed (the profile counts the depth as unknown ground).
                s.allowed.push(EMPTY);
                s.pieces.push(Piece { length: len, first: s.allowed.len() - 1, count: 1, ground: f64::NAN });
                s.knots.push(b);
                s.knot_band.push(EMPTY);
                s.knot_target_agl.push(gb);
                s.knot_ground.push(f64::NAN);
                s.vertex_knots.push(s.knots.len() - 1);
                continue;
            }
            let on_edge = |p: &Point| self.ground.on_edge(p);
            let (near, allowed, pieces) = (&s.near, &mut s.allowed, &mut s.pieces);
            let (knots, knot_band, knot_target, knot_ground) =
                (&mut s.knots, &mut s.knot_band, &mut s.knot_target_agl, &mut s.knot_ground);
            self.ground.walk(&a, &b, &mut |step| match step {
                Step::Crossing { t: 0.0, top, bottom } => {
                    // The segment's first point is the polyline's last knot: meet its band in.
                    // (Inside by the slack at an interior vertex on a cell's edge, a crossing
                    // too; never at the polyline's first point.)
                    let slack = if knot_band.len() > 1 && on_edge(&a) { BAND_SLACK_M } else { 0.0 };
                    if let Some(last) = knot_band.last_mut() {
                        *last = meet(*last, self.band_of(top, bottom, slack));
                    }
                }
                Step::Crossing { t, top, bottom } => {
                    knots.push(a + d * t);
                    // A crossing keeps inside the band (`BAND_SLACK_M`): the exact check reads the
                    // cells before it a rounding allowance beyond it. So does an interior vertex on
                    // a cell's edge or corner, a crossing too; the polyline's ends (at the band's
                    // floor by default) and vertices inside a cell need not.
                    let slack = if t < 1.0 || (k + 2 < points.len() && on_edge(&b)) { BAND_SLACK_M } else { 0.0 };
                    knot_band.push(self.band_of(top, bottom, slack));
                    knot_target.push(ga + (gb - ga) * t);
                    knot_ground.push(top);
                }
                Step::Piece { t0, t1, top, bottom } => {
                    let first = allowed.len();
                    allowed.push(self.band_of(top, bottom, 0.0));
                    for &vi in near {
                        let v = &self.volumes[vi];
                        if v.threat.segment_clearance(&(a + d * t0), &(a + d * t1)) < margin {
                            let cut = (v.floor - self.vertical_margin, v.ceiling + self.vertical_margin);
                            subtract(allowed, first, cut);
                        }
                    }
                    pieces.push(Piece { length: len * (t1 - t0), first, count: allowed.len() - first, ground: top });
                }
            });
            // (A zero-length segment adds no knot: its point is the last one.)
            s.vertex_knots.push(s.knots.len() - 1);
        }
    }

    /// The altitudes at each knot from which the end can be reached (unions of intervals, stored
    /// flattened in `reach`, knot k's from `reach_first[k]` to `reach_first[k + 1]`), built from the
    /// end backwards.
    fn feasible_back(&self, end: Option<(f64, f64)>, s: &mut DecodeScratch) {
        let n = s.knots.len();
        s.reach.clear();
        s.reach_first.clear();
        s.reach_first.resize(n + 1, 0);
        if n == 0 {
            return;
        }
        // Built in reverse (knot n - 1 first), then reversed.
        let mut layers: Vec<(usize, usize)> = Vec::with_capacity(n);
        let last = s.knot_band[n - 1];
        let start = s.reach.len();
        let end = match end {
            Some(window) => meet(last, window),
            None => last,
        };
        if !is_empty(end) {
            s.reach.push(end);
        }
        layers.push((start, s.reach.len()));
        for k in (0..n - 1).rev() {
            let piece = s.pieces[k];
            let (from, to) = layers[layers.len() - 1];
            let run = piece.run_back();
            let (up, down) = (self.climb * run, self.descent * run);
            s.work.clear();
            for j in 0..piece.count {
                let allowed = s.allowed[piece.first + j];
                for i in from..to {
                    let there = meet(s.reach[i], allowed);
                    if is_empty(there) {
                        continue;
                    }
                    // From z here, z' there is reachable when z' - z <= up and z - z' <= down.
                    let here = meet(meet((there.0 - up, there.1 + down), allowed), s.knot_band[k]);
                    if !is_empty(here) {
                        s.work.push(here);
                    }
                }
            }
            let start = s.reach.len();
            merge_into(&mut s.work, &mut s.reach);
            layers.push((start, s.reach.len()));
        }
        // Lay the layers out in knot order.
        let mut ordered = Vec::with_capacity(s.reach.len());
        for (k, &(from, to)) in layers.iter().rev().enumerate() {
            s.reach_first[k] = ordered.len();
            ordered.extend_from_slice(&s.reach[from..to]);
        }
        s.reach_first[n] = ordered.len();
        s.reach = ordered;
    }

    /// Forward from the start: each knot takes the reachable altitude, within the climb limits and
    /// the piece's allowed intervals, from which the end stays reachable, closest to its target.
    /// Where nothing keeps the end reachable (the route is infeasible) it keeps to the band as long
    /// as it can, and every piece flown outside what is allowed adds its depth times its length
    /// (`VIOLATION_PER_KM`), so a search sees how far a route is from feasible.
    fn forward(&self, start_altitude: f64, end: Option<(f64, f64)>, s: &mut DecodeScratch) -> ProfileTerms {
        let n = s.knots.len();
        s.altitudes.clear();
        let mut terms = ProfileTerms::default();
        if n == 0 {
            return terms;
        }
        let mut z = start_altitude;
        terms.violation += outside(z, s.knot_band[0]) / 1000.0;
        s.altitudes.push(z);
        for k in 0..n - 1 {
            let piece = s.pieces[k];
            let run = piece.run();
            let window = (z - self.descent * run, z + self.climb * run);
            // The piece's interval nearest z (z outside every one: the start, or an earlier miss).
            let interval = (piece.first..piece.first + piece.count)
                .map(|j| s.allowed[j])
                .min_by(|a, b| outside(z, *a).total_cmp(&outside(z, *b)))
                .unwrap_or(EMPTY);
            let ground = s.knot_ground[k + 1];
            let target = if ground.is_finite() { ground + s.knot_target_agl[k + 1] } else { z };
            let options = &s.reach[s.reach_first[k + 1]..s.reach_first[k + 2]];
            let allowed = meet(meet(window, interval), s.knot_band[k + 1]);
            let next = match closest_in(target, allowed, options) {
                Some(z1) => z1,
                None if !is_empty(allowed) => target.clamp(allowed.0, allowed.1),
                // Nothing allowed is reachable: as close to the piece's interval as the climb limits let.
                None => nearest_to(window, if is_empty(interval) { (target, target) } else { interval }),
            };
            let miss = outside(z, interval).max(outside(next, interval)).max(outside(next, s.knot_band[k + 1]));
            if miss > 0.0 {
                let depth = if miss.is_finite() { miss / 1000.0 } else { UNKNOWN_DEPTH_KM };
                terms.violation += depth * piece.length.max(MIN_PIECE_KM) * VIOLATION_PER_KM;
            }
            if let Some(h) = &self.preferred {
                terms.deviation += self.piece_deviation(h, &piece, z, next);
            }
            let dz = next - z;
            terms.length += (piece.length * piece.length + (dz / 1000.0) * (dz / 1000.0)).sqrt();
            terms.climb += dz.max(0.0) / 1000.0;
            z = next;
            s.altitudes.push(z);
        }
        if let Some(window) = end {
            terms.violation += outside(z, window) / 1000.0;
        }
        terms.end_altitude = z;
        terms
    }
}

/// Weight per km of path of a profile's depth outside what is allowed (so a kilometre flown half a
/// kilometre too low counts 5).
const VIOLATION_PER_KM: f64 = 10.0;

/// The depth (km) counted over ground that is unknown (no altitude is allowed there).
const UNKNOWN_DEPTH_KM: f64 = 1.0;

/// How far `z` is outside `interval` (0 inside; inf when the interval is empty).
fn outside(z: f64, (lo, hi): (f64, f64)) -> f64 {
    if is_empty((lo, hi)) {
        f64::INFINITY
    } else if z < lo {
        lo - z
    } else if z > hi {
        z - hi
    } else {
        0.0
    }
}

/// The point of `window` nearest `interval` (both non-empty).
fn nearest_to(window: (f64, f64), interval: (f64, f64)) -> f64 {
    if window.1 < interval.0 {
        window.1
    } else if window.0 > interval.1 {
        window.0
    } else {
        window.0.max(interval.0)
    }
}

/// Removes the open interval `cut` from the intervals `list[first..]` (each may split in two).
fn subtract(list: &mut Vec<(f64, f64)>, first: usize, cut: (f64, f64)) {
    let mut kept: Vec<(f64, f64)> = Vec::with_capacity(list.len() - first + 1);
    for &(lo, hi) in &list[first..] {
        if is_empty((lo, hi)) {
            continue;
        }
        if hi <= cut.0 || lo >= cut.1 {
            kept.push((lo, hi));
            continue;
        }
        if lo <= cut.0 {
            kept.push((lo, cut.0));
        }
        if hi >= cut.1 {
            kept.push((cut.1, hi));
        }
    }
    list.truncate(first);
    list.extend(kept);
}

/// Sorts and merges overlapping intervals of `work` onto the end of `out`.
fn merge_into(work: &mut [(f64, f64)], out: &mut Vec<(f64, f64)>) {
    work.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let start = out.len();
    for &iv in work.iter() {
        if out.len() > start
            && let Some(last) = out.last_mut()
            && iv.0 <= last.1
        {
            last.1 = last.1.max(iv.1);
        } else {
            out.push(iv);
        }
    }
}

/// The point of `window` meet any of `options` closest to `target` (None when they do not meet).
fn closest_in(target: f64, window: (f64, f64), options: &[(f64, f64)]) -> Option<f64> {
    let mut best: Option<f64> = None;
    for &iv in options {
        let m = meet(window, iv);
        if is_empty(m) {
            continue;
        }
        let z = target.clamp(m.0, m.1);
        if best.is_none_or(|b| (z - target).abs() < (b - target).abs()) {
            best = Some(z);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEG: f64 = std::f64::consts::PI / 180.0;

    fn flat(rows: usize, cols: usize, z: f64) -> Arc<Ground> {
        Arc::new(Ground::from_elevation(0.0, 0.0, 0.1, 0.1, rows, cols, vec![z; rows * cols]).expect("grid"))
    }

    fn vertical(ground: Arc<Ground>) -> Vertical {
        Vertical {
            ground,
            agl_low: 30.0,
            agl_high: 120.0,
            climb: (15.0 * DEG).tan(),
            descent: (15.0 * DEG).tan(),
            start_altitude: 30.0,
            goal_altitude: 30.0,
            vertical_margin: 0.0,
            volumes: vec![],
            climb_weight: 1.0,
            preferred: None,
        }
    }

    #[test]
    fn a_climb_at_the_limit_passes_and_a_hair_over_fails() {
        let v = vertical(flat(10, 10, 0.0));
        let (a, b) = (Point::new(0.05, 0.05), Point::new(0.35, 0.05));
        let rise = (15.0 * DEG).tan() * 300.0; // m over 0.3 km
        let exact = v.check(&[a, b], &[30.0, 30.0 + rise * (1.0 - 1e-12)], 0.0);
        assert!(exact.first_failure.is_none(), "{exact:?}");
        assert!((exact.max_climb_deg - 15.0).abs() < 1e-9);
        let over = v.check(&[a, b], &[30.0, 30.0 + (15.000001 * DEG).tan() * 300.0], 0.0);
        assert_eq!(over.first_failure, Some(0));
    }

    #[test]
    fn a_segment_grazing_a_high_cells_corner_is_checked_against_it() {
        // 2 x 2 cells of 0.1 km: the north-east cell is 500 m high, the others at 0.
        let mut z = vec![0.0; 4];
        z[3] = 500.0;
        let v = vertical(Arc::new(Ground::from_elevation(0.0, 0.0, 0.1, 0.1, 2, 2, z).expect("grid")));
        // From the south-west to the south-east cell's far corner, through the shared corner (0.1, 0.1)?
        // No: along y = 0.05 it never touches the high cell.
        let clear = v.check(&[Point::new(0.01, 0.05), Point::new(0.19, 0.05)], &[50.0, 50.0], 0.0);
        assert!(clear.first_failure.is_none() && (clear.band_clearance - 20.0).abs() < 1e-9);
        // The diagonal through the corner (0.1, 0.1) touches the high cell at that point: 50 m there
        // is far below its band.
        let graze = v.check(&[Point::new(0.05, 0.15), Point::new(0.15, 0.05)], &[50.0, 50.0], 0.0);
        assert_eq!(graze.first_failure, Some(0));
        assert!((graze.band_clearance - (50.0 - 530.0)).abs() < 1e-9);
    }

    #[test]
    fn a_path_over_a_volumes_ceiling_is_clear_and_one_through_it_is_not() {
        let mut v = vertical(flat(20, 20, 0.0));
        v.agl_high = 1000.0;
        v.volumes.push(Volume {
            threat: Threat::circle(0, 1.0, 1.0, 0.3).expect("circle"),
            floor: 0.0,
            ceiling: 200.0,
        });
        let (a, b) = (Point::new(0.2, 1.0), Point::new(1.8, 1.0));
        let over = v.check(&[a, b], &[250.0, 250.0], 0.1);
        assert!(over.first_failure.is_none() && over.volume_clearance.is_infinite());
        let through = v.check(&[a, b], &[150.0, 150.0], 0.1);
        assert_eq!(through.first_failure, Some(0));
        assert!((through.volume_clearance - (-0.3 - 0.1)).abs() < 1e-9);
        // Climbing through the ceiling while over the footprint: the part below it is inside.
        let climbing = v.check(&[a, b], &[100.0, 300.0], 0.1);
        assert_eq!(climbing.first_failure, Some(0));
    }

    #[test]
    fn the_decoded_profile_follows_the_ground_within_the_climb_limit_and_checks() {
        // A ramp of 30 m per 0.1 km cell (17 deg) up to 240 m from x = 1 km, a plateau, and down: the
        // profile must climb before the ramp and at the limit up it (the band's 90 m absorb the
        // 3.2 m per cell it falls behind; at each cell edge it must be in both cells' bands).
        let (rows, cols) = (4, 40);
        let z: Vec<f64> = (0..rows * cols)
            .map(|k| {
                let c = k % cols;
                match c {
                    0..=9 => 0.0,
                    10..=17 => 30.0 * (c - 9) as f64,
                    18..=25 => 240.0,
                    _ => 0.0f64.max(240.0 - 30.0 * (c - 25) as f64),
                }
            })
            .collect();
        let v = vertical(Arc::new(Ground::from_elevation(0.0, 0.0, 0.1, 0.1, rows, cols, z).expect("grid")));
        let pts = [Point::new(0.05, 0.2), Point::new(3.95, 0.2)];
        let p = v.profile(&pts, 30.0, Some(30.0), &[30.0, 30.0], 0.0);
        assert_eq!(p.terms.violation, 0.0, "{:?}", p.terms);
        let check = v.check(&p.points, &p.altitudes, 0.0);
        assert!(check.first_failure.is_none(), "{check:?}");
        assert!(check.max_climb_deg <= 15.0 + 1e-9 && check.max_climb_deg > 14.999, "{check:?}");
        assert!(check.max_descent_deg <= 15.0 + 1e-9);
        // Up the ramp every piece climbs at the limit.
        let at = |x: f64| {
            let k = p.points.iter().position(|q| q.x >= x).expect("knot");
            (p.points[k].x, p.altitudes[k])
        };
        let ((x0, z0), (x1, z1)) = (at(1.0), at(1.7));
        assert!(((z1 - z0) / (1000.0 * (x1 - x0)) - (15.0 * DEG).tan()).abs() < 1e-6, "{z0} {z1}");
    }

    #[test]
    fn a_profile_descending_from_a_vertex_on_a_cell_corner_passes_the_exact_check() {
        // The polyline runs along a row edge (y = 0.2) and turns on a corner where the ground drops
        // 10 m: the exact check reads the higher cells a rounding allowance into the next segment,
        // so a vertex at the band's floor there, descending at once, failed it by nanometres.
        let z: Vec<f64> = (0..16).map(|k| if k % 4 < 2 { 100.0 } else { 90.0 }).collect();
        let v = vertical(Arc::new(Ground::from_elevation(0.0, 0.0, 0.1, 0.1, 4, 4, z).expect("grid")));
        let points = [Point::new(0.05, 0.2), Point::new(0.2, 0.2), Point::new(0.35, 0.25)];
        let p = v.profile(&points, 130.0, None, &[30.0; 3], 0.0);
        assert_eq!(p.terms.violation, 0.0);
        let corner = p.vertex_knots[1];
        assert!(p.altitudes[corner] > 130.0 && p.altitudes[corner] < 130.01, "{:?}", p.altitudes);
        assert!(p.altitudes[p.altitudes.len() - 1] < 125.0, "it descends: {:?}", p.altitudes);
        let check = v.check(&p.points, &p.altitudes, 0.0);
        assert!(check.first_failure.is_none(), "{check:?}");
    }

    #[test]
    fn a_pieces_mean_deviation_from_the_preferred_height_is_its_integral() {
        let v = Vertical { preferred: Some(HeightPreference { agl: 80.0, weight: 1.0 }), ..vertical(flat(4, 4, 0.0)) };
        let h = v.preferred.expect("preferred");
        // Midpoint rule of |agl(t) - 80| (km) along a piece from a to b m above the ground.
        let numeric = |a: f64, b: f64| {
            let n = 100_000;
            (0..n).map(|k| ((a + (b - a) * (k as f64 + 0.5) / n as f64) - 80.0).abs() / 1000.0).sum::<f64>() / n as f64
        };
        for (a, b) in [(30.0, 120.0), (80.0, 80.0), (90.0, 110.0), (60.0, 30.0), (120.0, 79.0)] {
            let got = v.mean_deviation(&h, a, b);
            assert!((got - numeric(a, b)).abs() < 1e-9, "{a} -> {b}: {got} against {}", numeric(a, b));
        }
        // Counted up to the farther limit of the band (here 50 m below 80).
        assert_eq!(v.deviation_cap(&h), 50.0);
        assert!((v.mean_deviation(&h, -500.0, -500.0) - 0.05).abs() < 1e-15);
    }

    #[test]
    fn a_profile_with_a_preferred_height_climbs_to_it_and_is_charged_its_ramps() {
        // Flat ground of 0.1 km cells, band 30-120 m, 15 degree limits, ends at 30 m, preferred
        // 80 m: the profile climbs at the limit from knot to knot (the cell edges at x = 0.1, 0.2:
        // 43.40 m, 70.19 m), reaches 80 m at x = 0.3, holds it, and descends the same way onto the
        // goal. Its deviation is that of those pieces, by hand: each side 0.05 km x 43.30 m + 0.1 km
        // x 23.21 m + 0.1 km x 4.90 m (their mean distances below 80 m). Without the preference it
        // stays at 30 m.
        let plain = vertical(flat(10, 10, 0.0));
        let v = Vertical { preferred: Some(HeightPreference { agl: 80.0, weight: 2.0 }), ..plain.clone() };
        let pts = [Point::new(0.05, 0.05), Point::new(0.95, 0.05)];
        let p = v.profile(&pts, 30.0, Some(30.0), &[], 0.0);
        let g = (15.0 * DEG).tan();
        let (z1, z2) = (30.0 + 50.0 * g, 30.0 + 150.0 * g);
        let side =
            0.05 * (80.0 - 0.5 * (30.0 + z1)) + 0.1 * (80.0 - 0.5 * (z1 + z2)) + 0.1 * (80.0 - 0.5 * (z2 + 80.0));
        let expected = 2.0 * side / 1000.0;
        assert!(p.altitudes.iter().filter(|&&z| (z - 80.0).abs() < 1e-6).count() == 5, "{:?}", p.altitudes);
        assert!((p.terms.deviation - expected).abs() < 1e-9, "{} against {expected}", p.terms.deviation);
        assert!((v.deviation_cost(p.terms.deviation) - 2.0 * p.terms.deviation).abs() < 1e-15);
        assert!(v.check(&p.points, &p.altitudes, 0.0).first_failure.is_none());
        let q = plain.profile(&pts, 30.0, Some(30.0), &[], 0.0);
        assert!(q.altitudes.iter().all(|&z| (30.0..30.01).contains(&z)) && q.terms.deviation == 0.0);
        assert_eq!(plain.deviation_cost(q.terms.deviation), 0.0);
        // Outside the band it is refused, naming the field.
        let bad = Vertical { preferred: Some(HeightPreference { agl: 150.0, weight: 1.0 }), ..plain };
        assert!(bad.validate().unwrap_err().to_string().contains("preferred_agl_m"));
    }

    #[test]
    fn a_volume_is_passed_above_or_below_as_the_target_asks() {
        let mut v = vertical(flat(10, 40, 0.0));
        v.agl_high = 1000.0;
        v.volumes.push(Volume {
            threat: Threat::circle(0, 2.0, 0.5, 0.3).expect("circle"),
            floor: 150.0,
            ceiling: 250.0,
        });
        let pts = [Point::new(0.05, 0.5), Point::new(3.95, 0.5)];
        for (target, above) in [(400.0, true), (60.0, false)] {
            let p = v.profile(&pts, 200.0, None, &[target, target], 0.0);
            assert_eq!(p.terms.violation, 0.0);
            let check = v.check(&p.points, &p.altitudes, 0.0);
            assert!(check.first_failure.is_none(), "{check:?} {:?}", p.altitudes);
            let over_it: Vec<f64> =
                p.points.iter().zip(&p.altitudes).filter(|(q, _)| (q.x - 2.0).abs() < 0.3).map(|(_, &z)| z).collect();
            assert!(over_it.iter().all(|&z| if above { z >= 250.0 } else { z <= 150.0 }), "{over_it:?}");
        }
    }

    #[test]
    fn an_unreachable_goal_altitude_is_a_violation() {
        let v = vertical(flat(4, 10, 0.0));
        // 0.9 km at 15 deg gains 241 m at most: 900 m cannot be reached.
        let p = v.profile(&[Point::new(0.05, 0.2), Point::new(0.95, 0.2)], 30.0, Some(900.0), &[30.0, 30.0], 0.0);
        assert!(p.terms.violation > 0.0);
    }
}

#[cfg(test)]
mod plan_tests {
    use super::*;
    use crate::config::PlannerConfig;
    use crate::cost::{CostWeights, Problem};
    use crate::world::{Bounds, World};

    const DEG: f64 = std::f64::consts::PI / 180.0;

    /// A 20 x 10 km map of 0.1 km cells: flat at 100 m, with a wall 600 m high across x = 8-10 km
    /// but for a pass at y = 7-8 km where the ground rises gently to 250 m.
    fn wall_with_a_pass() -> (World, Arc<Ground>) {
        let (rows, cols) = (100, 200);
        let z = (0..rows * cols)
            .map(|k| {
                let (r, c) = (k / cols, k % cols);
                let (x, y) = ((c as f64 + 0.5) * 0.1, (r as f64 + 0.5) * 0.1);
                let wall = (8.0..10.0).contains(&x);
                let pass = (7.0..8.0).contains(&y);
                if wall && !pass {
                    600.0
                } else {
                    // A gentle hill over the pass: 150 m up over 3 km either side of x = 9.
                    100.0 + (150.0 * (1.0 - (x - 9.0).abs() / 3.0)).max(0.0)
                }
            })
            .collect();
        let ground = Ground::from_elevation(0.0, 0.0, 0.1, 0.1, rows, cols, z).expect("grid");
        let world = World::new(Bounds::new(0.0, 20.0, 0.0, 10.0).expect("bounds"), vec![], vec![]);
        (world, Arc::new(ground))
    }

    fn vertical(ground: Arc<Ground>, start: f64, goal: f64) -> Vertical {
        Vertical {
            ground,
            agl_low: 30.0,
            agl_high: 120.0,
            climb: (15.0 * DEG).tan(),
            descent: (15.0 * DEG).tan(),
            start_altitude: start,
            goal_altitude: goal,
            vertical_margin: 0.0,
            volumes: vec![],
            climb_weight: 1.0,
            preferred: None,
        }
    }

    #[test]
    fn a_plan_over_terrain_finds_the_pass_and_checks_exactly() {
        let (world, ground) = wall_with_a_pass();
        let problem =
            Problem::new(world, Point::new(1.0, 2.0), Point::new(19.0, 2.0), 0.0, 0.05, 0.1, CostWeights::default())
                .expect("problem")
                .with_vertical(vertical(ground, 130.0, 130.0))
                .expect("3-D problem");
        let v = problem.vertical.clone().expect("vertical");
        for seed in 0..3 {
            let out = crate::chain::plan(&problem, &PlannerConfig::default(), Some(seed)).expect("plan");
            assert!(out.feasible, "seed {seed}: {:?}", out.terms);
            let p = out.profile.as_ref().expect("a profile");
            let check = v.check(&p.points, &p.altitudes, 0.1);
            assert!(check.first_failure.is_none(), "{check:?}");
            // The wall is impassable at 600 m (the band reaches 120 m above 100 m ground beside it):
            // the route crosses x = 9 km within the pass.
            let k = p.points.iter().position(|q| q.x >= 9.0).expect("crosses");
            assert!((7.0..8.0).contains(&p.points[k].y), "crosses at y = {}", p.points[k].y);
            assert!(out.terms.length >= (18.0f64.powi(2) + 0.0).sqrt());
        }
    }

    #[test]
    fn a_volume_with_a_low_ceiling_is_flown_over_where_the_band_allows() {
        // Flat 0 m ground, band 30-400 m: a zone from the ground to 200 m across the whole route's
        // width is overflown (going round is impossible: it spans the map).
        let ground = Arc::new(Ground::from_elevation(0.0, 0.0, 0.1, 0.1, 100, 200, vec![0.0; 20_000]).expect("grid"));
        let world = World::new(Bounds::new(0.0, 20.0, 0.0, 10.0).expect("bounds"), vec![], vec![]);
        let zone = Threat::polygon(
            0,
            &[Point::new(9.0, -1.0), Point::new(11.0, -1.0), Point::new(11.0, 11.0), Point::new(9.0, 11.0)],
        )
        .expect("polygon");
        let mut v = vertical(ground, 50.0, 50.0);
        v.agl_high = 400.0;
        v.vertical_margin = 10.0;
        v.volumes.push(Volume { threat: zone, floor: f64::NEG_INFINITY, ceiling: 200.0 });
        let problem =
            Problem::new(world, Point::new(1.0, 5.0), Point::new(19.0, 5.0), 0.0, 0.05, 0.2, CostWeights::default())
                .expect("problem")
                .with_vertical(v.clone())
                .expect("3-D problem");
        let out = crate::chain::plan(&problem, &PlannerConfig::default(), Some(1)).expect("plan");
        let p = out.profile.as_ref().expect("profile");
        let check = v.check(&p.points, &p.altitudes, 0.2);
        let k = check.first_failure.unwrap_or(0);
        assert!(
            out.feasible,
            "{:?} {check:?} at {:?} {:?} -> {:?} {:?}",
            out.terms,
            p.points[k],
            p.altitudes[k],
            p.points[k + 1],
            p.altitudes[k + 1]
        );
        assert!(v.check(&p.points, &p.altitudes, 0.2).first_failure.is_none());
        for (q, z) in p.points.iter().zip(&p.altitudes) {
            if (8.8..=11.2).contains(&q.x) {
                assert!(*z >= 210.0 - 1e-6, "at x = {} only {z} m", q.x);
            }
        }
    }
}
