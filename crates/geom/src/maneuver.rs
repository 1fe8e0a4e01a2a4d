//! Poses and manoeuvres of a car-like vehicle: straight pieces and arcs of one turning radius,
//! each driven forward or in reverse.

use geo::Coord;

/// Where a vehicle is and which way it faces (`heading` in radians, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position of the reference point (the footprint's centre).
    pub x: f64,
    /// Position of the reference point.
    pub y: f64,
    /// Heading in radians.
    pub heading: f64,
}

impl Pose {
    /// A pose at `(x, y)` facing `heading` radians.
    pub fn new(x: f64, y: f64, heading: f64) -> Self {
        Pose { x, y, heading }
    }

    /// The position.
    pub fn xy(&self) -> Coord<f64> {
        Coord { x: self.x, y: self.y }
    }

    /// The unit heading vector.
    pub fn dir(&self) -> Coord<f64> {
        Coord { x: self.heading.cos(), y: self.heading.sin() }
    }
}

/// How the wheels are steered during a piece.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Steer {
    /// Full lock to the left: the centre of rotation is on the vehicle's left.
    Left,
    /// Straight ahead.
    Straight,
    /// Full lock to the right.
    Right,
}

/// One piece of a manoeuvre: a steering and a signed length in map units (negative in reverse).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// The steering.
    pub steer: Steer,
    /// The distance driven by the reference point; negative in reverse.
    pub length: f64,
}

impl Piece {
    /// Whether the piece is driven in reverse.
    pub fn is_reverse(&self) -> bool {
        self.length < 0.0
    }

    /// The centre of rotation of a turning piece started at `from` with radius `r`.
    pub fn center(&self, from: Pose, r: f64) -> Option<Coord<f64>> {
        let (s, c) = from.heading.sin_cos();
        match self.steer {
            Steer::Left => Some(Coord { x: from.x - r * s, y: from.y + r * c }),
            Steer::Right => Some(Coord { x: from.x + r * s, y: from.y - r * c }),
            Steer::Straight => None,
        }
    }

    /// The pose after driving `t` (signed, the same sign as the piece) of the piece from `from`.
    pub fn advance(&self, from: Pose, r: f64, t: f64) -> Pose {
        let h = from.heading;
        match self.steer {
            Steer::Straight => Pose::new(from.x + t * h.cos(), from.y + t * h.sin(), h),
            Steer::Left => {
                let v = t / r;
                Pose::new(from.x + r * ((h + v).sin() - h.sin()), from.y + r * (h.cos() - (h + v).cos()), h + v)
            }
            Steer::Right => {
                let v = t / r;
                Pose::new(from.x + r * (h.sin() - (h - v).sin()), from.y + r * ((h - v).cos() - h.cos()), h - v)
            }
        }
    }

    /// The signed change of heading over the whole piece.
    pub fn turn(&self, r: f64) -> f64 {
        match self.steer {
            Steer::Left => self.length / r,
            Steer::Right => -self.length / r,
            Steer::Straight => 0.0,
        }
    }
}

/// The most pieces a manoeuvre holds (a Reeds-Shepp word has at most five).
pub const MAX_PIECES: usize = 5;

/// A sequence of at most [`MAX_PIECES`] pieces driven with one turning radius, stored inline.
///
/// ```
/// use viaplan_geom::{Maneuver, Piece, Pose, Steer};
/// // A quarter circle to the left, then 2 units straight.
/// let m = Maneuver::new(1.0, &[
///     Piece { steer: Steer::Left, length: std::f64::consts::FRAC_PI_2 },
///     Piece { steer: Steer::Straight, length: 2.0 },
/// ]);
/// let end = m.end(Pose::new(0.0, 0.0, 0.0));
/// assert!((end.x - 1.0).abs() < 1e-12 && (end.y - 3.0).abs() < 1e-12);
/// assert_eq!(m.cusps(), 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maneuver {
    radius: f64,
    pieces: [Piece; MAX_PIECES],
    len: u8,
}

impl Maneuver {
    /// A manoeuvre from its pieces; pieces shorter than 1e-12 of the radius are dropped.
    ///
    /// # Panics
    /// With more than [`MAX_PIECES`] pieces left.
    pub fn new(radius: f64, pieces: &[Piece]) -> Self {
        let mut m = Maneuver { radius, pieces: [Piece { steer: Steer::Straight, length: 0.0 }; MAX_PIECES], len: 0 };
        for p in pieces.iter().filter(|p| p.length.abs() > 1e-12 * radius) {
            assert!((m.len as usize) < MAX_PIECES, "a manoeuvre holds at most {MAX_PIECES} pieces");
            m.pieces[m.len as usize] = *p;
            m.len += 1;
        }
        m
    }

    /// The turning radius of every arc.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The pieces, in driving order.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces[..self.len as usize]
    }

    /// The distance driven.
    pub fn length(&self) -> f64 {
        self.pieces().iter().map(|p| p.length.abs()).sum()
    }

    /// How many times the gear changes.
    pub fn cusps(&self) -> usize {
        self.pieces().windows(2).filter(|w| w[0].is_reverse() != w[1].is_reverse()).count()
    }

    /// Every piece forward.
    pub fn is_forward(&self) -> bool {
        self.pieces().iter().all(|p| !p.is_reverse())
    }

    /// Every piece in reverse.
    pub fn is_reverse(&self) -> bool {
        self.pieces().iter().all(Piece::is_reverse)
    }

    /// Where the manoeuvre ends when started at `from`.
    pub fn end(&self, from: Pose) -> Pose {
        self.pieces().iter().fold(from, |p, piece| piece.advance(p, self.radius, piece.length))
    }
}
