//! A robot's odometry frame in the scenario's world frame: odometry starts at the robot's
//! own origin (where it was switched on), the paths are in the world frame, so the bridge
//! maps every measured pose through the transform of its robot (`odom_to_world`).

use paracord_shared::geometry::wrap_angle;

/// Where the odometry frame's origin is in the world frame and how it is turned: a world
/// point is `(x, y) + R(yaw) p` for a point `p` of the odometry frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Origin's world x, m.
    pub x: f64,
    /// Origin's world y, m.
    pub y: f64,
    /// Rotation from the odometry frame to the world frame, rad.
    pub yaw: f64,
}

impl Default for Frame {
    fn default() -> Frame {
        Frame::IDENTITY
    }
}

impl Frame {
    /// The odometry frame is the world frame.
    pub const IDENTITY: Frame = Frame {
        x: 0.0,
        y: 0.0,
        yaw: 0.0,
    };

    /// The frame whose origin is the world pose (`x`, `y`, `yaw`): the odometry frame of
    /// a robot switched on there.
    pub fn at(x: f64, y: f64, yaw: f64) -> Frame {
        Frame { x, y, yaw }
    }

    /// The world pose of the odometry-frame pose (`x`, `y`, `yaw`).
    pub fn to_world(&self, x: f64, y: f64, yaw: f64) -> (f64, f64, f64) {
        let (s, c) = self.yaw.sin_cos();
        (
            self.x + c * x - s * y,
            self.y + s * x + c * y,
            wrap_angle(self.yaw + yaw),
        )
    }

    /// The odometry-frame pose of the world pose (`x`, `y`, `yaw`).
    pub fn to_odom(&self, x: f64, y: f64, yaw: f64) -> (f64, f64, f64) {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.x, y - self.y);
        (
            c * dx + s * dy,
            -s * dx + c * dy,
            wrap_angle(yaw - self.yaw),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_switched_on_at_its_start_sees_its_start_at_the_odometry_origin() {
        let f = Frame::at(2.0, -1.0, std::f64::consts::FRAC_PI_2);
        let (x, y, yaw) = f.to_world(0.0, 0.0, 0.0);
        assert_eq!((x, y), (2.0, -1.0));
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // One metre forward in odometry is one metre along +y in the world.
        let (x, y, _) = f.to_world(1.0, 0.0, 0.0);
        assert!(
            (x - 2.0).abs() < 1e-12 && (y - 0.0).abs() < 1e-12,
            "{x} {y}"
        );
    }

    #[test]
    fn to_odom_inverts_to_world() {
        let f = Frame::at(-3.5, 0.25, -2.5);
        for &(x, y, yaw) in &[(0.0, 0.0, 0.0), (1.0, 2.0, 3.0), (-4.0, 0.5, -1.0)] {
            let (wx, wy, wyaw) = f.to_world(x, y, yaw);
            let (ox, oy, oyaw) = f.to_odom(wx, wy, wyaw);
            assert!((ox - x).abs() < 1e-12 && (oy - y).abs() < 1e-12);
            assert!(wrap_angle(oyaw - yaw).abs() < 1e-12);
        }
    }
}
