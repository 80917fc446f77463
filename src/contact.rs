//! Tyre–road contact: where a tyre meets the ground, a pure function of the road and the
//! wheel's position (no rapier types). Between the terrain (a height query) and the tyre
//! (a force law), as in Adams and Chrono. Today the single point under the wheel centre;
//! an enveloping contact (Schmeitz's tandem cams) will take the wheel pose and return the
//! effective height, slope and forward shift through the same type.

use crate::road::Road;

/// The ground under a tyre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Ground height at the contact, m.
    pub height_m: f64,
    /// Unit ground normal, world.
    pub normal: [f64; 3],
    /// Friction scale (1 = the tyre data's own road).
    pub friction: f64,
}

impl Contact {
    /// Flat ground at `height_m` with the tyre data's friction (a rig post).
    pub fn flat(height_m: f64) -> Self {
        Self {
            height_m,
            normal: [0.0, 0.0, 1.0],
            friction: 1.0,
        }
    }
}

/// The point contact under a wheel centre at road coordinates (`x_m`, `y_m`).
pub fn point_contact(road: &dyn Road, x_m: f64, y_m: f64) -> Contact {
    Contact {
        height_m: road.height_m(x_m, y_m),
        normal: road.normal(x_m, y_m),
        friction: road.friction(x_m, y_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::RoadModel;

    #[test]
    fn on_flat_ground_the_contact_is_level_at_zero() {
        let c = point_contact(&RoadModel::flat(), 12.0, -0.7);
        assert_eq!(c, Contact::flat(0.0));
    }
}
