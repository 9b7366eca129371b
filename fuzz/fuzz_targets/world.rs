//! World construction and its clearance queries: any bytes either fail validation with an error or
//! give a world whose indexed queries equal brute force over every threat, and whose tangent graph
//! (circles, polygon vertices and ellipses' ovals) ends with a route from start to goal whose
//! polyline (arcs as their tangent lines) keeps the inflation but for its corners' stand-off, is no
//! shorter than the graph's length and barely longer.
#![no_main]

use libfuzzer_sys::fuzz_target;
use uavpso_rs::error::MAX_COORDINATE;

#[path = "common.rs"]
mod common;

fn in_range(p: &uavpso_rs::Point) -> bool {
    p.x.abs() <= MAX_COORDINATE && p.y.abs() <= MAX_COORDINATE
}

fuzz_target!(|data: &[u8]| {
    let mut b = common::Bytes::new(data);
    let Some(world) = common::world(&mut b) else { return };
    let track: Vec<_> = (0..2 + b.count(6)).map(|_| b.point(-20.0, 170.0)).collect();
    for w in track.windows(2) {
        let (a, c) = (w[0], w[1]);
        // Query points are the caller's to keep in range (the Python boundary checks them).
        if ![a, c].iter().all(in_range) {
            continue;
        }
        let indexed = world.static_clearance(&a, &c);
        let brute = world.threats().iter().map(|t| t.segment_clearance(&a, &c)).fold(f64::INFINITY, f64::min);
        assert!(
            indexed == brute || (indexed - brute).abs() <= 1e-9 * brute.abs().max(1.0),
            "{indexed} vs {brute} {world:?} {a:?} {c:?}"
        );
        for margin in [0.0, 1.0] {
            let clear = world.static_segment_clear(&a, &c, margin);
            let exact = world.threats().iter().all(|t| t.segment_clear(&a, &c, margin));
            assert_eq!(clear, exact, "{world:?} {a:?} {c:?} {margin}");
        }
        let blocked = world.point_blocked(&a, 0.5);
        assert_eq!(blocked, world.threats().iter().any(|t| t.point_clearance(&a) < 0.5));
    }
    let (start, goal) = (track[0], track[track.len() - 1]);
    let inflation = b.number(0.0, 2.0);
    if inflation.is_finite()
        && (0.0..=10.0).contains(&inflation)
        && [start, goal].iter().all(|p| world.bounds.contains(p))
    {
        let graph = uavpso_rs::visibility::TangentGraph::build(&world, inflation, start, goal);
        let length = graph.start_distance();
        if let Some(route) = graph.route(0.05) {
            assert!(length >= (goal - start).norm() * (1.0 - 1e-12) - 1e-9, "{length} {world:?} {start:?} {goal:?}");
            assert!(route[0] == start && route[route.len() - 1] == goal);
            // Arcs are sampled by the tangent lines 0.05 rad apart: longer than the arc, by at most
            // 1 / cos(0.025) - 1 = 3e-4 of it (the clearance of arcs is sampled in the graph and
            // checked exactly by its users).
            let polyline: f64 = route.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            // Tangent segments and arcs are exact; the polyline's corners stand off an arc of up to
            // 1.5 km per 0.05 rad step (30 km shapes) by at most 1.5 * 0.05 / 8 km, about 10 m.
            let clearance = world.static_path_clearance(&route);
            assert!(
                clearance >= inflation - 0.02 - 1e-6 * inflation.max(1.0),
                "{clearance} {inflation} {world:?} {start:?} {goal:?}"
            );
            assert!(
                polyline >= length * (1.0 - 1e-9) - 1e-9 && polyline <= length * 1.001 + 1e-9,
                "{polyline} {length} {world:?} {start:?} {goal:?}"
            );
        } else {
            assert!(length.is_infinite());
        }
    }
    if track.iter().all(in_range) {
        if let Some((clearance, _)) = world.check_track(&track, 0.0, 0.1, 0.5, None) {
            let direct = world.path_clearance(&track, 0.0, 0.1);
            assert!(
                clearance == direct || (clearance - direct).abs() <= 1e-9 * direct.abs().max(1.0),
                "{clearance} {direct} {world:?} {track:?}"
            );
        }
    }
});
