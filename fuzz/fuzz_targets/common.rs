//! Turns fuzz bytes into numbers: mostly values in a plausible range (so inputs reach the planner's
//! depths), sometimes raw bit patterns (NaN, infinities, huge and subnormal values, for validation).
#![allow(dead_code)]

use uavpso_rs::Point;

pub struct Bytes<'a> {
    data: &'a [u8],
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    pub fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    fn word(&mut self) -> u64 {
        (0..8).fold(0u64, |acc, _| (acc << 8) | u64::from(self.byte()))
    }

    /// A number in `[lo, hi]` seven times in eight; otherwise any f64 bit pattern.
    pub fn number(&mut self, lo: f64, hi: f64) -> f64 {
        let selector = self.byte();
        let w = self.word();
        if selector < 32 { f64::from_bits(w) } else { lo + (hi - lo) * (w >> 11) as f64 / (1u64 << 53) as f64 }
    }

    pub fn point(&mut self, lo: f64, hi: f64) -> Point {
        Point::new(self.number(lo, hi), self.number(lo, hi))
    }

    /// A count in `0..=max`.
    pub fn count(&mut self, max: usize) -> usize {
        usize::from(self.byte()) % (max + 1)
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}

/// A world on a 100 x 100 km map from the bytes: circles, ellipses and polygons, maybe moving obstacles.
/// `None` when the bytes describe an invalid one (which the constructors must have rejected cleanly).
pub fn world(b: &mut Bytes<'_>) -> Option<uavpso_rs::World> {
    use uavpso_rs::{Bounds, MovingObstacle, Threat, World};
    let bounds = Bounds::new(0.0, b.number(1.0, 150.0), 0.0, b.number(1.0, 150.0)).ok()?;
    let mut threats = Vec::new();
    for i in 0..b.count(12) {
        let c = b.point(-10.0, 160.0);
        let t = match b.byte() % 3 {
            0 => Threat::circle(i, c.x, c.y, b.number(0.0, 30.0)),
            1 => Threat::ellipse(i, c.x, c.y, b.number(0.0, 30.0), b.number(0.0, 30.0), b.number(-7.0, 7.0)),
            // Any vertices at all: crossing, collinear and repeated ones must be refused cleanly.
            _ => {
                let vertices: Vec<_> = (0..1 + b.count(7)).map(|_| c + b.point(-20.0, 20.0)).collect();
                Threat::polygon(i, &vertices)
            }
        };
        threats.push(t.ok()?);
    }
    let mut moving = Vec::new();
    for i in 0..b.count(2) {
        let positions = (0..1 + b.count(4)).map(|_| b.point(-10.0, 160.0)).collect();
        moving.push(
            MovingObstacle::new(i, positions, b.number(0.0, 10.0), b.number(-100.0, 100.0), b.number(0.0, 500.0))
                .ok()?,
        );
    }
    Some(World::new(bounds, threats, moving))
}
