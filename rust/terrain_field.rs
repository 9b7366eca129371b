//! The 3-D cost-to-go and guide: a distance to the goal over the ground cells that knows which
//! altitudes can still reach the goal within the band and the climb limits.
//!
//! A Dijkstra sweep from the goal over the 16-connected cell graph: the 8 neighbours and the 8
//! knight moves. On the 8-connected graph every staircase of straight and diagonal steps ties, and
//! the one a sweep picks can bend far from the straight line the terrain allows; with knight moves
//! the metric errs by at most 2.7% on square cells (4.0% on Jacksboro's 75 x 92 m) instead of 8.2%.
//! Each cell's label is its distance to the goal along the best route found and the interval of
//! altitudes at the cell's centre from which that route stays in the band and within the climb
//! limits (backward from the goal's own altitude). A step from a labelled cell to a neighbour keeps
//! the altitudes that reach the label's interval within the gradients over the step and lie in the
//! band of both cells (at their shared edge a point belongs to both); a knight move, which crosses
//! two cells between its ends, keeps the whole step within the band of all four (conservative: a
//! step it refuses may exist); a step that keeps none is closed. Cells the unbounded threats
//! (inflated by the margin and half a cell's diagonal) come near are closed. Bounded volumes are
//! left to the profile (above or below them is the swarm's choice).
//!
//! Given the start, the sweep is goal-directed (A*: a label's priority is its distance plus the
//! straight distance from its cell to the start, a consistent bound) and stops once the priorities
//! pass the start's first route: a cell left unlabelled then costs at least
//! what the sweep reached less its distance from the start, a bound that no path through it can
//! beat, so the search never prefers one. On a 30 km crossing of Jacksboro it labels 4-10% of the
//! cells.
//!
//! Carrying a couple of intervals per cell is a heuristic (a longer route with a wider interval can be
//! lost to a shorter, narrower one); it is a guide, and every path is checked exactly. What it
//! finds is what the 2-D field cannot: passes through ridges, valleys along them, and where the
//! ground rises faster than the UAV can climb.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::geometry::Point;
use crate::termination::Until;
use crate::vertical::{Vertical, larger, meet, smaller};
use crate::world::World;

/// Distances of unreachable cells, as a multiple of the grid's diagonal.
const UNREACHABLE_DIAGONALS: f64 = 4.0;

/// Labels kept per cell: routes to the goal of different altitude intervals (a longer route whose
/// interval holds altitudes the shorter one's does not is kept too). Two: on Jacksboro's three
/// crossings three or six labels gave routes no shorter (and one a little longer), at up to twice
/// the sweep's time.
const LABELS: usize = 2;

/// One route to the goal from a cell's centre: its length, the altitudes (m) there from which it
/// holds, and the next label along it (`NONE` at the goal).
#[derive(Clone, Copy, Debug)]
struct Label {
    distance: f64,
    interval: (f64, f64),
    next: u32,
}

const NONE: u32 = u32::MAX;

/// Where a goal-directed sweep stopped: every label whose priority (distance plus the straight
/// distance from its cell to `start`) was below `reached` was settled.
#[derive(Clone, Copy, Debug)]
struct Focus {
    start: Point,
    reached: f64,
}

/// The terrain-aware distance to the goal (see the module docs).
#[derive(Clone, Debug)]
pub struct TerrainField {
    rows: usize,
    cols: usize,
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    /// `LABELS` slots per cell (cell k's are `k * LABELS ..`), unused ones at infinite distance.
    labels: Vec<Label>,
    goal: Point,
    /// The climb and descent gradients the field was built for.
    climb: f64,
    descent: f64,
    /// Cells closed to every altitude (their band empty: a threat, no data).
    closed: Vec<bool>,
    /// Set when the sweep was goal-directed and stopped short of the whole grid.
    focus: Option<Focus>,
    /// What an unreachable point costs to go, km.
    pub unreachable: f64,
}

impl TerrainField {
    /// The field over `vertical`'s ground toward `goal` (at the goal altitude), avoiding `world`'s
    /// threats inflated by `margin`; goal-directed toward `start` when given (see the module docs),
    /// else over every cell.
    pub fn build(vertical: &Vertical, world: &World, start: Option<Point>, goal: Point, margin: f64) -> Self {
        match Self::build_until(vertical, world, start, goal, margin, Until::NEVER) {
            Some(field) => field,
            None => unreachable!("a build that never gives up always finishes"),
        }
    }

    /// As `build`, giving up (`None`) once `until` is reached (a deadline, a cancel): the sweep
    /// checks it after each distance bucket.
    pub fn build_until(
        vertical: &Vertical,
        world: &World,
        start: Option<Point>,
        goal: Point,
        margin: f64,
        until: Until<'_>,
    ) -> Option<Self> {
        let g = &vertical.ground;
        let (rows, cols) = (g.rows, g.cols);
        let n = rows * cols;
        let centre =
            |k: usize| Point::new(g.x0 + ((k % cols) as f64 + 0.5) * g.dx, g.y0 + ((k / cols) as f64 + 0.5) * g.dy);
        let half_diagonal = 0.5 * (g.dx * g.dx + g.dy * g.dy).sqrt();
        let bands: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let (top, bottom) = g.cell(k / cols, k % cols);
                let threatened = world.threats().iter().any(|t| t.point_clearance(&centre(k)) < margin + half_diagonal);
                if top.is_nan() || threatened {
                    return (f64::INFINITY, f64::NEG_INFINITY);
                }
                let mut band = (top + vertical.agl_low, bottom + vertical.agl_high);
                // Near a bounded volume's footprint the band loses the volume's vertical extent; of
                // what is left below its floor and above its ceiling the field keeps the wider part
                // (one interval a cell: conservative, so its routes do not run into a zone).
                for v in
                    vertical.volumes.iter().filter(|v| v.threat.point_clearance(&centre(k)) < margin + half_diagonal)
                {
                    let below = (band.0, band.1.min(v.floor - vertical.vertical_margin));
                    let above = (band.0.max(v.ceiling + vertical.vertical_margin), band.1);
                    band = if below.1 - below.0 >= above.1 - above.0 { below } else { above };
                }
                band
            })
            .collect();
        let (width, height) = (cols as f64 * g.dx, rows as f64 * g.dy);
        let empty = Label { distance: f64::INFINITY, interval: (f64::INFINITY, f64::NEG_INFINITY), next: NONE };
        let mut field = Self {
            rows,
            cols,
            x0: g.x0,
            y0: g.y0,
            dx: g.dx,
            dy: g.dy,
            labels: vec![empty; n * LABELS],
            goal,
            climb: vertical.climb,
            descent: vertical.descent,
            closed: bands.iter().map(|b| b.0 > b.1).collect(),
            focus: None,
            unreachable: UNREACHABLE_DIAGONALS * (width * width + height * height).sqrt(),
        };
        let Some(goal_cell) = field.cell_of(&goal) else { return Some(field) };
        // The goal's cell: the altitudes at its centre that reach the goal's altitude.
        let run = (centre(goal_cell) - goal).norm() * 1000.0;
        let z = vertical.goal_altitude;
        let (lo, hi) = bands[goal_cell];
        let first = (lo.max(z - vertical.climb * run), hi.min(z + vertical.descent * run));
        if first.0 > first.1 {
            return Some(field);
        }
        let d0 = (centre(goal_cell) - goal).norm();
        field.labels[goal_cell * LABELS] = Label { distance: d0, interval: first, next: NONE };
        // Per cell, the shortest distance of a label holding the cell's whole band (-inf: closed,
        // never entered): a step no shorter than it can add nothing there.
        let mut covered: Vec<f64> =
            bands.iter().map(|b| if b.0 > b.1 { f64::NEG_INFINITY } else { f64::INFINITY }).collect();
        if first.0 <= lo && first.1 >= hi {
            covered[goal_cell] = d0;
        }
        // The priority's bound: the straight distance from a cell's centre to the start (none
        // without a start, or one off the grid: a full sweep).
        let start_cell = start.and_then(|s| field.cell_of(&s).map(|k| (s, k)));
        let mut queue = BucketQueue::new(g.dx.min(g.dy), n * LABELS);
        let toward = start_cell.map(|(s, _)| s);
        queue.push(d0 + field.to_start(toward, goal_cell), (goal_cell * LABELS) as u32);
        // (row step, column step, length km); a knight move's two crossed cells follow from its signs.
        let steps: Vec<(isize, isize, f64)> = [
            (-1, -1),
            (-1, 0),
            (-1, 1),
            (0, -1),
            (0, 1),
            (1, -1),
            (1, 0),
            (1, 1),
            (-2, -1),
            (-2, 1),
            (-1, -2),
            (-1, 2),
            (1, -2),
            (1, 2),
            (2, -1),
            (2, 1),
        ]
        .into_iter()
        .map(|(dr, dc): (isize, isize)| (dr, dc, ((dr as f64 * g.dy).powi(2) + (dc as f64 * g.dx).powi(2)).sqrt()))
        .collect();
        let sweep = Sweep { bands: &bands, steps: &steps, vertical, toward };
        let mut stop = f64::INFINITY;
        while let Some(slots) = queue.next_bucket() {
            if until.reached() {
                return None;
            }
            if queue.floor() > stop {
                field.focus = toward.map(|s| Focus { start: s, reached: queue.floor() });
                break;
            }
            for slot in slots {
                let label = field.labels[slot as usize];
                let cell = slot as usize / LABELS;
                if start_cell.is_some_and(|(_, k)| k == cell) && stop.is_infinite() {
                    // The start's first route: its priority is its length from the start. Going on
                    // past it (by 1% + 0.5 km until 2026-12-17, for exact labels on the routes a
                    // little off it) labelled twice the cells and gave Jacksboro's crossings the
                    // same plans, bit for bit.
                    stop = label.distance + field.to_start(toward, cell);
                }
                field.relax(&sweep, slot, label, &mut queue, &mut covered);
            }
        }
        Some(field)
    }

    /// A goal-directed sweep's bound for cell `k`: the straight distance from its centre to the start
    /// (`toward`; none in a full sweep).
    fn to_start(&self, toward: Option<Point>, k: usize) -> f64 {
        toward.map_or(0.0, |s| (self.centre(k) - s).norm())
    }

    /// Relaxes the steps from the label in `slot` (settled) to its cell's neighbours.
    fn relax(&mut self, sweep: &Sweep<'_>, slot: u32, label: Label, queue: &mut BucketQueue, covered: &mut [f64]) {
        let Sweep { bands, steps, vertical, toward } = *sweep;
        let (rows, cols) = (self.rows, self.cols);
        let at = |r: isize, c: isize| r as usize * cols + c as usize;
        let u = slot as usize / LABELS;
        let (ru, cu) = ((u / cols) as isize, (u % cols) as isize);
        let iu = label.interval;
        for &(dr, dc, d) in steps {
            let (rv, cv) = (ru + dr, cu + dc);
            if rv < 0 || cv < 0 || rv >= rows as isize || cv >= cols as isize {
                continue;
            }
            let v = at(rv, cv);
            // A label there as short that holds the whole band holds whatever this step could give
            // (`admit` would drop it): skip the step's work. Most steps end behind the frontier so,
            // and `covered` answers for them from 8 bytes a cell (a closed cell's is -inf).
            let distance = label.distance + d;
            if covered[v] <= distance {
                continue;
            }
            let mut through = meet(bands[u], bands[v]);
            let iv = if dr.abs() + dc.abs() == 3 {
                // A knight move crosses, between its ends, the two cells beside its middle; the
                // whole step is kept in the band of all four, so its ends are too.
                let between = if dc.abs() == 2 {
                    [at(ru, cu + dc.signum()), at(rv, cu + dc.signum())]
                } else {
                    [at(ru + dr.signum(), cu), at(ru + dr.signum(), cv)]
                };
                for k in between {
                    through = meet(through, bands[k]);
                }
                step_back(meet(iu, through), through, through, 1000.0 * d, vertical.climb, vertical.descent)
            } else {
                // A diagonal step passes the two cells beside it at the shared corner: all four meet.
                if dr != 0 && dc != 0 {
                    for k in [at(ru, cv), at(rv, cu)] {
                        through = meet(through, bands[k]);
                    }
                }
                step_back(iu, through, bands[v], 1000.0 * d, vertical.climb, vertical.descent)
            };
            let Some(iv) = iv else { continue };
            let candidate = Label { distance, interval: iv, next: slot };
            if let Some(at) = self.admit(v, candidate) {
                let band = bands[v];
                if iv.0 <= band.0 && iv.1 >= band.1 {
                    covered[v] = covered[v].min(distance);
                }
                let bound = toward.map_or(0.0, |s| (self.centre_of(rv as usize, cv as usize) - s).norm());
                queue.push(candidate.distance + bound, (v * LABELS + at) as u32);
            }
        }
    }

    /// Files `candidate` among cell `v`'s labels unless one of them is as short and holds every
    /// altitude it does. It replaces a label it beats so (shorter and holding every altitude that one
    /// did, so the routes through that slot stay feasible), else takes a free slot, else is dropped:
    /// a label is never replaced by one that holds less, which would leave the routes through it
    /// infeasible. Returns its slot.
    fn admit(&mut self, v: usize, candidate: Label) -> Option<usize> {
        let slots = &mut self.labels[v * LABELS..(v + 1) * LABELS];
        let holds = |a: (f64, f64), b: (f64, f64)| a.0 <= b.0 && a.1 >= b.1;
        if slots.iter().any(|l| l.distance <= candidate.distance && holds(l.interval, candidate.interval)) {
            return None;
        }
        let at = slots
            .iter()
            .position(|l| candidate.distance <= l.distance && holds(candidate.interval, l.interval))
            .or_else(|| slots.iter().position(|l| !l.distance.is_finite()))?;
        slots[at] = candidate;
        Some(at)
    }

    fn cell_of(&self, p: &Point) -> Option<usize> {
        let c = ((p.x - self.x0) / self.dx).floor();
        let r = ((p.y - self.y0) / self.dy).floor();
        if c < 0.0 || r < 0.0 || c >= (self.cols + 1) as f64 || r >= (self.rows + 1) as f64 {
            return None;
        }
        let (r, c) = ((r as usize).min(self.rows - 1), (c as usize).min(self.cols - 1));
        Some(r * self.cols + c)
    }

    fn centre(&self, k: usize) -> Point {
        self.centre_of(k / self.cols, k % self.cols)
    }

    fn centre_of(&self, row: usize, col: usize) -> Point {
        Point::new(self.x0 + (col as f64 + 0.5) * self.dx, self.y0 + (row as f64 + 0.5) * self.dy)
    }

    /// The label of cell `k` best from `p` (in the cell) at altitude `z`: the shortest one whose
    /// interval the UAV reaches at the centre within the climb limits, else the one that needs the
    /// least more change of altitude; with that shortfall, m.
    fn best(&self, k: usize, p: &Point, z: f64, climb: f64, descent: f64) -> Option<(&Label, f64)> {
        let run = (self.centre(k) - *p).norm() * 1000.0;
        let (lo, hi) = (z - descent * run, z + climb * run);
        self.labels[k * LABELS..(k + 1) * LABELS]
            .iter()
            .filter(|l| l.distance.is_finite())
            .map(|l| {
                let (a, b) = l.interval;
                (
                    l,
                    if hi < a {
                        a - hi
                    } else if lo > b {
                        lo - b
                    } else {
                        0.0
                    },
                )
            })
            .min_by(|a, b| (a.1 / 1000.0 + a.0.distance).total_cmp(&(b.1 / 1000.0 + b.0.distance)))
    }

    /// The cost to go from `p` at altitude `z` (m): the distance to the goal from its cell's centre
    /// plus the way there, and the altitude the climb limits leave it short of the route's interval
    /// (counted like length); `unreachable` where no route was found.
    /// A cell a goal-directed sweep left unlabelled (open, but beyond where it stopped) costs the
    /// bound the sweep proved: at least the straight way to the goal, and at least what it reached
    /// less the way from the start.
    pub fn value(&self, p: &Point, z: f64) -> f64 {
        let Some(k) = self.cell_of(p) else { return self.unreachable };
        let centre = self.centre(k);
        match (self.best(k, p, z, self.climb, self.descent), self.focus) {
            (Some((l, off)), _) => l.distance + (centre - *p).norm() + off / 1000.0,
            (None, Some(f)) if !self.closed[k] => {
                (centre - self.goal).norm().max(f.reached - (centre - f.start).norm()) + (centre - *p).norm()
            }
            (None, _) => self.unreachable,
        }
    }

    /// Whether the sweep stopped short of the whole grid (goal-directed, see the module docs).
    pub fn is_focused(&self) -> bool {
        self.focus.is_some()
    }

    /// Whether a route to the goal was found from `p`'s cell.
    pub fn reaches(&self, p: &Point) -> bool {
        self.cell_of(p).is_some_and(|k| self.labels[k * LABELS].distance.is_finite())
    }

    /// The route from `start` at altitude `z` to the goal through the cells' centres (None when none
    /// was found).
    pub fn route(&self, start: Point, z: f64) -> Option<Vec<Point>> {
        let k = self.cell_of(&start)?;
        let (first, _) = self.best(k, &start, z, self.climb, self.descent)?;
        let mut label = *first;
        // From the start to its cell's centre (inside the cell: no other ground on the way).
        let mut out = vec![start, self.centre(k)];
        for _ in 0..self.labels.len() {
            if label.next == NONE {
                out.push(self.goal);
                return Some(out);
            }
            out.push(self.centre(label.next as usize / LABELS));
            label = self.labels[label.next as usize];
        }
        None
    }
}

/// The altitudes at a cell's centre from which a straight step of `run` m to a neighbour's centre
/// reaches the neighbour's interval `ahead` (the altitude linear along the step crosses their shared
/// edge, or corner, midway, where it must be in `through`), within the climb and descent gradients
/// and the cell's own `band`. The pairs (here, there) that work form a convex polygon; its
/// projection onto "here" is the interval between its lowest and highest points.
fn step_back(
    ahead: (f64, f64),
    through: (f64, f64),
    band: (f64, f64),
    run: f64,
    climb: f64,
    descent: f64,
) -> Option<(f64, f64)> {
    let (c, d) = (climb * run, descent * run);
    // "There" (z1) is where "here" (z0) climbs or descends to: z1 - c <= z0 <= z1 + d; the midpoint in
    // `through`: 2 lo - z1 <= z0 <= 2 hi - z1. Where both leave room: z1 in [lo - d / 2, hi + c / 2].
    let (a, b) = (larger(ahead.0, through.0 - d / 2.0), smaller(ahead.1, through.1 + c / 2.0));
    if a > b || through.0 > through.1 {
        return None;
    }
    // Lowest z0: max(z1 - c, 2 lo - z1), least at z1 = lo + c / 2; highest: min(z1 + d, 2 hi - z1),
    // greatest at z1 = hi - d / 2.
    let low = |z1: f64| larger(z1 - c, 2.0 * through.0 - z1);
    let high = |z1: f64| smaller(z1 + d, 2.0 * through.1 - z1);
    let within = |z: f64| smaller(larger(z, a), b); // a <= b here
    let here = (low(within(through.0 + c / 2.0)), high(within(through.1 - d / 2.0)));
    let here = meet(here, band);
    (here.0 <= here.1).then_some(here)
}

/// The departure search: altitude layers at most this far apart (m), within this radius of the start
/// (km). Closer where one cell's step climbs or descends less (a metre a cell at 60 degrees: 1.7 m),
/// so that a step can reach the next layer: on coarser layers a departure could never change height.
const DEPARTURE_LAYER_M: f64 = 2.5;
/// The states (cells of the window times layers) the departure search may hold: where the climb per
/// step is so small that its layers would be more, they are coarsened to this many.
const DEPARTURE_MAX_STATES: f64 = 4_194_304.0;
/// The radius is at most `DEPARTURE_RADIUS_CELLS` cells: on a fine grid (a metre a cell) a way out
/// is a few cells long, and a window of kilometres would hold millions of states to search when
/// none exists.
const DEPARTURE_RADIUS_KM: f64 = 2.0;
const DEPARTURE_RADIUS_CELLS: f64 = 32.0;

impl TerrainField {
    /// Whether no route of the field leaves `start` at altitude `z` within the climb limits (true
    /// where it has none there at all).
    pub fn needs_departure(&self, start: Point, z: f64) -> bool {
        let Some(k) = self.cell_of(&start) else { return true };
        !self.best(k, &start, z, self.climb, self.descent).is_some_and(|(_, short)| short == 0.0)
    }

    /// Whether every open cell of the departure's window round `start` holds a label: a departure
    /// the field did not find there is not one the focus cut off.
    pub fn complete_near(&self, start: Point) -> bool {
        let Some(k0) = self.cell_of(&start) else { return true };
        if self.focus.is_none() {
            return true;
        }
        let (r0, c0, r1, c1) = self.departure_window(k0);
        (r0..=r1).all(|r| {
            (c0..=c1).all(|c| {
                let k = r * self.cols + c;
                self.closed[k] || self.labels[k * LABELS].distance.is_finite()
            })
        })
    }

    /// The rows and columns (first and last) of the departure's window round cell `k0`.
    fn departure_window(&self, k0: usize) -> (usize, usize, usize, usize) {
        let (rc, cc) = (k0 / self.cols, k0 % self.cols);
        let (wr, wc) = (
            (DEPARTURE_RADIUS_KM / self.dy).ceil().min(DEPARTURE_RADIUS_CELLS) as usize,
            (DEPARTURE_RADIUS_KM / self.dx).ceil().min(DEPARTURE_RADIUS_CELLS) as usize,
        );
        let (r0, c0) = (rc.saturating_sub(wr), cc.saturating_sub(wc));
        let (r1, c1) = ((rc + wr).min(self.rows - 1), (cc + wc).min(self.cols - 1));
        (r0, c0, r1, c1)
    }

    /// A way out of a start the field's routes cannot leave at its altitude `z` (the band's floor on
    /// a slope, a cell edge too close to climb over): the shortest path over the cell centres within
    /// `DEPARTURE_RADIUS_KM` (and `DEPARTURE_RADIUS_CELLS`) of `start`, its altitude on layers through
    /// `z` (`DEPARTURE_LAYER_M` apart at most), to a centre at an altitude one of the field's routes
    /// holds from there. Each step keeps the band of both cells at the edge it crosses (all four at a
    /// corner) and the climb limits, so the polyline admits a feasible profile. Returns its points (the start first) and the altitude it ends at, or
    /// None when the field's own route leaves the start (no departure needed) or no way out is found.
    pub fn departure(&self, vertical: &Vertical, start: Point, z: f64) -> Option<(Vec<Point>, f64)> {
        let k0 = self.cell_of(&start)?;
        if !self.needs_departure(start, z) {
            return None;
        }
        let g = &vertical.ground;
        let (rc, cc) = (k0 / self.cols, k0 % self.cols);
        let (r0, c0, r1, c1) = self.departure_window(k0);
        let (nr, nc) = (r1 - r0 + 1, c1 - c0 + 1);
        let band = |r: usize, c: usize| {
            let (top, bottom) = g.cell(r, c);
            if top.is_nan() {
                (f64::INFINITY, f64::NEG_INFINITY)
            } else {
                (top + vertical.agl_low + 1e-3, bottom + vertical.agl_high - 1e-3)
            }
        };
        let (mut lo, mut hi, mut highest_floor) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let (a, b) = band(r, c);
                if a <= b {
                    lo = lo.min(a);
                    hi = hi.max(b);
                    highest_floor = highest_floor.max(a);
                }
            }
        }
        if lo > hi {
            return None;
        }
        let (up, down) = (vertical.climb * (1.0 - 1e-9), vertical.descent * (1.0 - 1e-9));
        // Under an unbounded (or very high) ceiling the layers stop where a climb across the window
        // from the start or the highest floor would: no departure needs more.
        let span_m = 1000.0 * ((nr as f64 * self.dy).powi(2) + (nc as f64 * self.dx).powi(2)).sqrt();
        hi = hi.min(highest_floor.max(z) + up * span_m);
        // The layers: no farther apart than the least a straight step climbs or descends (a hair
        // less, so that the step reaches the next one), nor than the states allow.
        let step_m = 1000.0 * self.dx.min(self.dy);
        let cells = (nr * nc) as f64;
        let layer_m =
            (0.999 * up.min(down) * step_m).min(DEPARTURE_LAYER_M).max((hi - lo) * cells / DEPARTURE_MAX_STATES);
        // Layers through the start's own altitude: from a start on a cell's centre the first state
        // is that altitude itself (nothing else is reachable over no run).
        let base = ((lo - z) / layer_m).ceil();
        let layers = (((hi - z) / layer_m).floor() - base) as usize + 1;
        let altitude = |j: usize| z + (base + j as f64) * layer_m;
        let layer_range = |(a, b): (f64, f64)| -> Option<(usize, usize)> {
            let first = (((a - z) / layer_m).ceil() - base).max(0.0);
            let last = (((b - z) / layer_m).floor() - base).min(layers as f64 - 1.0);
            (first <= last).then_some((first as usize, last as usize))
        };
        let n = nr * nc * layers;
        let mut dist = vec![f64::INFINITY; n];
        let mut parent = vec![u32::MAX; n];
        let id = |r: usize, c: usize, j: usize| ((r - r0) * nc + (c - c0)) * layers + j;
        // A* toward the goal: a state's priority is its distance plus its cell centre's straight
        // distance to the goal, a consistent bound on what any field route from there adds.
        let to_goal = |r: usize, c: usize| (self.centre(r * self.cols + c) - self.goal).norm();
        let priority = |s: usize, d: f64| {
            let cell = s / layers;
            d + to_goal(r0 + cell / nc, c0 + cell % nc)
        };
        let mut heap = BinaryHeap::new();
        // From the start to its own cell's centre (inside the cell: its band alone).
        let run = (self.centre(k0) - start).norm();
        if let Some((j0, j1)) = layer_range(meet((z - down * run * 1000.0, z + up * run * 1000.0), band(rc, cc))) {
            for j in j0..=j1 {
                let dz = (altitude(j) - z) / 1000.0;
                let d = (run * run + dz * dz).sqrt();
                let s = id(rc, cc, j);
                dist[s] = d;
                heap.push((Reverse(priority(s, d).to_bits()), s as u32));
            }
        }
        let steps: [(isize, isize); 8] = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)];
        let mut best: Option<(f64, u32)> = None;
        while let Some((Reverse(bits), s)) = heap.pop() {
            let d = dist[s as usize];
            let p = f64::from_bits(bits);
            if p != priority(s as usize, d) {
                continue; // shortened since it was queued
            }
            if best.is_some_and(|(b, _)| p >= b) {
                break; // every route on from here is longer than the best found
            }
            let (cell, j) = (s as usize / layers, s as usize % layers);
            let (r, c) = (r0 + cell / nc, c0 + cell % nc);
            let zu = altitude(j);
            let k = r * self.cols + c;
            if let Some((label, 0.0)) = self.best(k, &self.centre(k), zu, 0.0, 0.0) {
                let total = d + label.distance;
                if best.is_none_or(|(b, _)| total < b) {
                    best = Some((total, s));
                }
            }
            for (dr, dc) in steps {
                let (rv, cv) = (r as isize + dr, c as isize + dc);
                if rv < r0 as isize || cv < c0 as isize || rv > r1 as isize || cv > c1 as isize {
                    continue;
                }
                let (rv, cv) = (rv as usize, cv as usize);
                let mut through = meet(band(r, c), band(rv, cv));
                if dr != 0 && dc != 0 {
                    through = meet(meet(through, band(r, cv)), band(rv, c));
                }
                let step = ((dr as f64 * self.dy).powi(2) + (dc as f64 * self.dx).powi(2)).sqrt();
                let m = step * 1000.0;
                // z' within the climb limits of z, in v's band, and the crossing (midway) in `through`.
                let reach = meet(
                    meet((zu - down * m, zu + up * m), band(rv, cv)),
                    (2.0 * through.0 - zu, 2.0 * through.1 - zu),
                );
                let Some((j0, j1)) = layer_range(reach) else { continue };
                for jv in j0..=j1 {
                    let dz = (altitude(jv) - zu) / 1000.0;
                    let next = d + (step * step + dz * dz).sqrt();
                    let t = id(rv, cv, jv);
                    if next < dist[t] {
                        dist[t] = next;
                        parent[t] = s;
                        heap.push((Reverse(priority(t, next).to_bits()), t as u32));
                    }
                }
            }
        }
        let (_, mut s) = best?;
        let end_altitude = altitude(s as usize % layers);
        let mut cells = Vec::new();
        loop {
            let cell = s as usize / layers;
            cells.push(Point::new(
                self.x0 + ((c0 + cell % nc) as f64 + 0.5) * self.dx,
                self.y0 + ((r0 + cell / nc) as f64 + 0.5) * self.dy,
            ));
            if parent[s as usize] == u32::MAX {
                break;
            }
            s = parent[s as usize];
        }
        cells.push(start);
        cells.reverse();
        Some((cells, end_altitude))
    }
}

/// Dial's bucket queue for the field's sweep, by priority (the distance, plus the bound to the start
/// when goal-directed): buckets narrower than the shortest step, so in a full sweep no label settled
/// from a bucket lands in it and the labels of one bucket cannot shorten each other; a goal-directed
/// step can keep its priority (toward the start), so a bucket is swept again until nothing new lands
/// in it. Each pass over a bucket goes in slot order (memory order: the frontier's cells near each
/// other are visited together, where a heap's order jumps along the whole frontier), which also
/// makes the sweep's order, and so its result, independent of ties.
struct BucketQueue {
    width: f64,
    buckets: Vec<Vec<u32>>,
    at: usize,
    /// The bucket each slot was last queued in (`NONE` once its label is taken out): an entry left
    /// in another bucket is a label since replaced.
    queued: Vec<u32>,
}

/// What a sweep's steps read: the cells' bands, the 16 steps, the limits, and the start a
/// goal-directed sweep heads for.
#[derive(Clone, Copy)]
struct Sweep<'a> {
    bands: &'a [(f64, f64)],
    steps: &'a [(isize, isize, f64)],
    vertical: &'a Vertical,
    toward: Option<Point>,
}

impl BucketQueue {
    fn new(shortest_step: f64, slots: usize) -> Self {
        // Narrower than the step by a margin, so rounding never puts a step's end in its own bucket.
        Self { width: 0.999 * shortest_step, buckets: Vec::new(), at: 0, queued: vec![NONE; slots] }
    }

    /// Queues the label in `slot` by its priority.
    fn push(&mut self, priority: f64, slot: u32) {
        // Never behind the bucket being swept (a consistent bound's rounding could put it there).
        let b = ((priority / self.width) as usize).max(self.at);
        if b >= self.buckets.len() {
            self.buckets.resize_with(b + 1, Vec::new);
        }
        self.buckets[b].push(slot);
        self.queued[slot as usize] = b as u32;
    }

    /// The lowest priority a label still queued can have.
    fn floor(&self) -> f64 {
        self.at as f64 * self.width
    }

    /// The labels queued in the lowest non-empty bucket, in slot order, each once, taken out.
    fn next_bucket(&mut self) -> Option<Vec<u32>> {
        while self.at < self.buckets.len() {
            let mut slots = std::mem::take(&mut self.buckets[self.at]);
            slots.sort_unstable();
            slots.dedup();
            let at = self.at as u32;
            slots.retain(|&s| self.queued[s as usize] == at);
            if slots.is_empty() {
                self.at += 1;
                continue;
            }
            for &s in &slots {
                self.queued[s as usize] = NONE;
            }
            return Some(slots);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Ground;
    use crate::world::Bounds;
    use std::sync::Arc;

    use crate::testing::band_over as over;

    #[test]
    fn knight_moves_make_the_distance_along_their_directions_exact() {
        // Flat ground, 0.1 km cells: from a centre 2k columns and k rows from the goal's centre the
        // 8-connected distance is k (0.1 + 0.1 sqrt 2) = 0.2414 k; knight moves give the line, 0.2236 k.
        let v = over(60, 60, vec![100.0; 60 * 60]);
        let world = World::new(Bounds::new(0.0, 6.0, 0.0, 6.0).expect("bounds"), vec![], vec![]);
        let goal = Point::new(0.55, 0.55);
        let f = TerrainField::build(&v, &world, None, goal, 0.0);
        for k in [1usize, 5, 20] {
            let p = Point::new(0.55 + 0.2 * k as f64, 0.55 + 0.1 * k as f64);
            let value = f.value(&p, 130.0);
            assert!((value - (p - goal).norm()).abs() < 1e-9, "k = {k}: {value}");
        }
    }

    /// Rolling ground (0.1 km cells) with a wall and its pass between the ends.
    fn hills(rows: usize, cols: usize) -> Vec<f64> {
        (0..rows * cols)
            .map(|k| {
                let (r, c) = (k / cols, k % cols);
                let (x, y) = ((c as f64 + 0.5) * 0.1, (r as f64 + 0.5) * 0.1);
                let wall = if (6.0..7.0).contains(&x) && !(2.5..3.5).contains(&y) { 500.0 } else { 0.0 };
                100.0 + 40.0 * (x * 0.9).sin() * (y * 0.7).cos() + wall
            })
            .collect()
    }

    #[test]
    fn a_goal_directed_sweep_labels_fewer_cells_and_gives_the_start_the_full_sweeps_route() {
        let (rows, cols) = (80, 140);
        let v = over(rows, cols, hills(rows, cols));
        let world = World::new(Bounds::new(0.0, 14.0, 0.0, 8.0).expect("bounds"), vec![], vec![]);
        let (start, goal) = (Point::new(1.05, 2.05), Point::new(12.95, 2.05));
        let full = TerrainField::build(&v, &world, None, goal, 0.0);
        let focused = TerrainField::build(&v, &world, Some(start), goal, 0.0);
        assert!(!full.is_focused() && focused.is_focused());
        let labelled = |f: &TerrainField| f.labels.iter().step_by(LABELS).filter(|l| l.distance.is_finite()).count();
        assert!(labelled(&focused) < labelled(&full) / 2, "{} of {}", labelled(&focused), labelled(&full));
        // The start's cost to go and route: the same as the whole sweep's (through the pass).
        let (a, b) = (full.value(&start, 130.0), focused.value(&start, 130.0));
        assert!((a - b).abs() < 1e-9, "full {a}, focused {b}");
        let route = focused.route(start, 130.0).expect("a route");
        assert!(route.iter().any(|p| (6.0..7.0).contains(&p.x) && (2.5..3.5).contains(&p.y)));
    }

    #[test]
    fn an_unlabelled_cell_costs_a_lower_bound_no_path_through_it_beats() {
        // Flat ground: every label holds the whole band, so both sweeps find the 16-connected
        // distances exactly and the bound can be held against the whole sweep's.
        let (rows, cols) = (80, 140);
        let v = over(rows, cols, vec![100.0; rows * cols]);
        let world = World::new(Bounds::new(0.0, 14.0, 0.0, 8.0).expect("bounds"), vec![], vec![]);
        let (start, goal) = (Point::new(1.05, 2.05), Point::new(12.95, 3.05));
        let full = TerrainField::build(&v, &world, None, goal, 0.0);
        let focused = TerrainField::build(&v, &world, Some(start), goal, 0.0);
        let reached = focused.focus.expect("focused").reached;
        let best = focused.value(&start, 130.0);
        assert!((best - full.value(&start, 130.0)).abs() < 1e-9);
        let mut unlabelled = 0;
        for k in 0..rows * cols {
            let p = focused.centre(k);
            let (value, truth) = (focused.value(&p, 130.0), full.value(&p, 130.0));
            if focused.labels[k * LABELS].distance.is_finite() {
                assert!(value >= truth - 1e-9, "cell {k}: {value} below the whole sweep's {truth}");
                continue;
            }
            unlabelled += 1;
            // Never above the true distance, and every path through the cell at least as long as
            // where the sweep stopped, beyond the start's best.
            assert!(value <= truth + 1e-9, "cell {k}: bound {value} above {truth}");
            assert!((p - start).norm() + value >= reached - 1e-9 && reached > best, "cell {k}");
        }
        assert!(unlabelled > rows * cols / 2, "{unlabelled}");
    }

    #[test]
    fn the_departure_window_is_two_km_on_a_coarse_grid_and_at_most_32_cells_on_a_fine_one() {
        let world = World::new(Bounds::new(0.0, 20.0, 0.0, 20.0).expect("bounds"), vec![], vec![]);
        // 0.1 km cells: 2 km is 20 cells each way (41 x 41), clipped at the grid's edge.
        let coarse =
            TerrainField::build(&over(200, 200, vec![100.0; 40_000]), &world, None, Point::new(15.0, 15.0), 0.0);
        assert_eq!(coarse.departure_window(100 * 200 + 100), (80, 80, 120, 120));
        assert_eq!(coarse.departure_window(5 * 200 + 3), (0, 0, 25, 23));
        // 1 m cells: 2 km would be the whole 900 x 900 grid; 32 cells each way instead.
        let fine = Vertical {
            ground: Arc::new(
                Ground::from_elevation(0.0, 0.0, 0.001, 0.001, 900, 900, vec![100.0; 810_000]).expect("grid"),
            ),
            ..over(1, 1, vec![100.0])
        };
        let world = World::new(Bounds::new(0.0, 0.9, 0.0, 0.9).expect("bounds"), vec![], vec![]);
        let f = TerrainField::build(&fine, &world, Some(Point::new(0.1, 0.1)), Point::new(0.8, 0.8), 0.0);
        assert_eq!(f.departure_window(450 * 900 + 450), (418, 418, 482, 482));
    }

    #[test]
    fn a_start_on_a_fine_grid_climbs_in_a_departure_to_a_step_it_cannot_climb_straight() {
        // 1 m cells, 60 degree climbs (1.73 m a cell), the band 100-200 m: ground at 0 between
        // x = 30 and 50 m, 90 m east of it (the edge is crossed only between 190 and 200 m), 300 m
        // west of it (never crossed). The start, on a cell's centre 4.5 m from the edge at 151.3 m,
        // can climb 7.8 m before the edge, and no centre of the strip is 23 m from it: it must
        // first climb in a loop. The search's layers were multiples of 5 m: none at the start's
        // altitude, and none a step of 1.73 m could reach from another. It found no departure.
        let (rows, cols) = (100, 200);
        let ground = |c: usize| match c {
            0..30 => 300.0,
            30..50 => 0.0,
            _ => 90.0,
        };
        let z = (0..rows * cols).map(|k| ground(k % cols)).collect();
        let grade = 60f64.to_radians().tan();
        let v = Vertical {
            ground: Arc::new(Ground::from_elevation(0.0, 0.0, 0.001, 0.001, rows, cols, z).expect("grid")),
            agl_low: 100.0,
            agl_high: 200.0,
            climb: grade,
            descent: grade,
            start_altitude: 151.3,
            goal_altitude: 240.0,
            ..over(1, 1, vec![0.0])
        };
        let world = World::new(Bounds::new(0.0, 0.2, 0.0, 0.1).expect("bounds"), vec![], vec![]);
        let (start, goal) = (Point::new(0.0455, 0.0505), Point::new(0.1505, 0.0505));
        let f = TerrainField::build(&v, &world, None, goal, 0.0);
        assert!(f.needs_departure(start, 151.3));
        let (departure, z) = f.departure(&v, start, 151.3).expect("a departure");
        assert_eq!(departure[0], start);
        // It ends higher, at a centre of the strip from which the field's route holds.
        let end = departure[departure.len() - 1];
        assert!(z > 151.3 + 5.0 && (0.030..0.050).contains(&end.x) && !f.needs_departure(end, z), "{end:?} at {z}");
        // The departure and the field's route on from its end fly, by the exact check.
        let route = f.route(end, z).expect("a route");
        let path: Vec<Point> = departure.iter().chain(route.iter().skip(1)).copied().collect();
        let p = v.profile(&path, 151.3, Some(240.0), &vec![100.0; path.len()], 0.0);
        assert_eq!(p.terms.violation, 0.0);
        assert!(v.check(&p.points, &p.altitudes, 0.0).first_failure.is_none());
    }

    #[test]
    fn a_cancel_stops_the_sweep() {
        let v = over(60, 60, vec![100.0; 60 * 60]);
        let world = World::new(Bounds::new(0.0, 6.0, 0.0, 6.0).expect("bounds"), vec![], vec![]);
        let cancel = crate::termination::Cancel::new();
        let until = Until { deadline: None, cancel: Some(cancel.flag()) };
        assert!(TerrainField::build_until(&v, &world, None, Point::new(0.55, 0.55), 0.0, until).is_some());
        cancel.cancel();
        assert!(TerrainField::build_until(&v, &world, None, Point::new(0.55, 0.55), 0.0, until).is_none());
    }

    #[test]
    fn the_field_routes_through_the_pass_of_a_wall() {
        let (rows, cols) = (100, 200);
        let z = (0..rows * cols)
            .map(|k| {
                let (r, c) = (k / cols, k % cols);
                let (x, y) = ((c as f64 + 0.5) * 0.1, (r as f64 + 0.5) * 0.1);
                if (8.0..10.0).contains(&x) && !(7.0..8.0).contains(&y) { 600.0 } else { 100.0 }
            })
            .collect();
        let v = over(rows, cols, z);
        let world = World::new(Bounds::new(0.0, 20.0, 0.0, 10.0).expect("bounds"), vec![], vec![]);
        let f = TerrainField::build(&v, &world, None, Point::new(19.0, 2.0), 0.1);
        let route = f.route(Point::new(1.0, 2.0), 130.0).expect("a route");
        let crossing = route.iter().find(|p| p.x >= 9.0).expect("crosses");
        assert!((7.0..8.0).contains(&crossing.y), "{crossing:?}");
        // Its length: no shorter than the straight line via the pass.
        let via = (Point::new(9.0, 7.5) - Point::new(1.0, 2.0)).norm()
            + (Point::new(19.0, 2.0) - Point::new(9.0, 7.5)).norm();
        assert!(f.value(&Point::new(1.0, 2.0), 130.0) >= via - 0.2);
        // Inside the wall there is no route (the band over 600 m never meets the one over 100 m).
        assert!(!f.reaches(&Point::new(9.0, 2.0)));
    }
}
