//! World construction and its clearance queries: any bytes either fail validation with an error or
//! give a world whose indexed queries equal brute force over every threat.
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
