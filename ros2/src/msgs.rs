//! The ROS 2 messages the bridge and the simulated robot exchange, mirrored field by field
//! from their `.msg` definitions (CDR is positional: the order of the fields is the wire
//! format). Type names are ROS 2's, so a Fast DDS or Cyclone DDS node sees
//! `geometry_msgs::msg::dds_::Twist_` on `rt/<namespace>/cmd_vel`.

use ros2_client::{Message, MessageTypeName};
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use paracord_executor::driver::PoseSigma;

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds (ROS time, the system clock).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds within the second.
    pub nanosec: u32,
}

impl Time {
    /// The time `ns` nanoseconds after the Unix epoch.
    pub fn from_ns(ns: u64) -> Time {
        Time {
            sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds after the Unix epoch (0 for a negative time).
    pub fn as_ns(&self) -> u64 {
        (self.sec.max(0) as u64) * 1_000_000_000 + self.nanosec as u64
    }
}

/// `std_msgs/msg/Header`.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct Header {
    /// When the data was measured or commanded.
    pub stamp: Time,
    /// The frame the data is in.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Twist`: what a ROS 2 base takes on `cmd_vel`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// Linear velocity in the base's frame, m/s (x forward).
    pub linear: Vector3,
    /// Angular velocity, rad/s (z counter-clockwise).
    pub angular: Vector3,
}
impl Message for Twist {}

impl Twist {
    /// Forward speed `v` and turn rate `omega` of a planar base.
    pub fn planar(v: f64, omega: f64) -> Twist {
        Twist {
            linear: Vector3 {
                x: v,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: omega,
                ..Vector3::default()
            },
        }
    }
}

/// `geometry_msgs/msg/TwistStamped`: Twist with a header (what `diff_drive_controller`
/// takes since ROS 2 Jazzy).
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct TwistStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The command.
    pub twist: Twist,
}
impl Message for TwistStamped {}

/// `geometry_msgs/msg/Point`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct Point {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Quaternion {
        Quaternion::from_yaw(0.0)
    }
}

impl Quaternion {
    /// A rotation by `yaw` rad about z.
    pub fn from_yaw(yaw: f64) -> Quaternion {
        let (s, c) = (0.5 * yaw).sin_cos();
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The rotation's yaw about z, rad in (-pi, pi] (roll and pitch ignored, as for a
    /// base on the floor).
    pub fn yaw(&self) -> f64 {
        (2.0 * (self.w * self.z + self.x * self.y))
            .atan2(1.0 - 2.0 * (self.y * self.y + self.z * self.z))
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// Position, m.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// A planar pose at (`x`, `y`) heading `yaw`.
    pub fn planar(x: f64, y: f64, yaw: f64) -> Pose {
        Pose {
            position: Point { x, y, z: 0.0 },
            orientation: Quaternion::from_yaw(yaw),
        }
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance of (x, y, z, roll, pitch, yaw).
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6x6 covariance.
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

/// `nav_msgs/msg/Odometry`: what a ROS 2 base publishes on `odom`.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct Odometry {
    /// Stamp; `frame_id` is the odometry frame.
    pub header: Header,
    /// The base's frame (the twist is in it).
    pub child_frame_id: String,
    /// The base's pose in the odometry frame.
    pub pose: PoseWithCovariance,
    /// The base's velocity in its own frame.
    pub twist: TwistWithCovariance,
}
impl Message for Odometry {}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}
impl Message for PoseStamped {}

/// `geometry_msgs/msg/PoseWithCovarianceStamped` (what AMCL publishes).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct PoseWithCovarianceStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose and its covariance.
    pub pose: PoseWithCovariance,
}
impl Message for PoseWithCovarianceStamped {}

/// A measured planar pose, whichever message brought it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarPose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
    /// Forward speed, m/s, when the message has one (Odometry).
    pub v: Option<f64>,
    /// The message's stamp, ns after the Unix epoch.
    pub stamp_ns: u64,
    /// The pose's noise from the message's covariance (unstated for PoseStamped, and
    /// where the covariance is 0 or negative).
    pub sigma: PoseSigma,
}

impl PlanarPose {
    fn of(pose: &Pose, v: Option<f64>, stamp: Time, covariance: Option<&[f64; 36]>) -> PlanarPose {
        PlanarPose {
            x: pose.position.x,
            y: pose.position.y,
            yaw: pose.orientation.yaw(),
            v,
            stamp_ns: stamp.as_ns(),
            sigma: covariance
                .map(PoseSigma::from_covariance)
                .unwrap_or_default(),
        }
    }

    /// True when every number is finite (a message with NaN is refused).
    pub fn is_finite(&self) -> bool {
        self.x.is_finite()
            && self.y.is_finite()
            && self.yaw.is_finite()
            && self.v.is_none_or(f64::is_finite)
    }
}

impl From<&Odometry> for PlanarPose {
    fn from(m: &Odometry) -> PlanarPose {
        PlanarPose::of(
            &m.pose.pose,
            Some(m.twist.twist.linear.x),
            m.header.stamp,
            Some(&m.pose.covariance),
        )
    }
}

impl From<&PoseStamped> for PlanarPose {
    fn from(m: &PoseStamped) -> PlanarPose {
        PlanarPose::of(&m.pose, None, m.header.stamp, None)
    }
}

impl From<&PoseWithCovarianceStamped> for PlanarPose {
    fn from(m: &PoseWithCovarianceStamped) -> PlanarPose {
        PlanarPose::of(&m.pose.pose, None, m.header.stamp, Some(&m.pose.covariance))
    }
}

/// The ROS 2 type name of `geometry_msgs/msg/Twist`.
pub fn twist_type() -> MessageTypeName {
    MessageTypeName::new("geometry_msgs", "Twist")
}

/// The ROS 2 type name of `geometry_msgs/msg/TwistStamped`.
pub fn twist_stamped_type() -> MessageTypeName {
    MessageTypeName::new("geometry_msgs", "TwistStamped")
}

/// The ROS 2 type name of `nav_msgs/msg/Odometry`.
pub fn odometry_type() -> MessageTypeName {
    MessageTypeName::new("nav_msgs", "Odometry")
}

/// The ROS 2 type name of `geometry_msgs/msg/PoseStamped`.
pub fn pose_stamped_type() -> MessageTypeName {
    MessageTypeName::new("geometry_msgs", "PoseStamped")
}

/// The ROS 2 type name of `geometry_msgs/msg/PoseWithCovarianceStamped`.
pub fn pose_with_covariance_stamped_type() -> MessageTypeName {
    MessageTypeName::new("geometry_msgs", "PoseWithCovarianceStamped")
}

/// Nanoseconds since the Unix epoch now (the ROS clock of a node without simulated time).
pub fn ros_now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_round_trips_through_the_quaternion() {
        for k in -31..=31 {
            let yaw = k as f64 * 0.1;
            let back = Quaternion::from_yaw(yaw).yaw();
            assert!((back - yaw).abs() < 1e-12, "{yaw} came back as {back}");
        }
    }

    #[test]
    fn the_pose_covariance_becomes_the_reported_sigma_and_an_unknown_one_none() {
        let pose = PoseWithCovariance {
            pose: Pose::planar(1.0, 2.0, 0.3),
            covariance: {
                let mut c = [0.0; 36];
                (c[0], c[7], c[35]) = (0.0004, 0.0009, 0.0025);
                c
            },
        };
        let m = PoseWithCovarianceStamped {
            header: Header {
                stamp: Time::from_ns(5),
                frame_id: "map".into(),
            },
            pose: pose.clone(),
        };
        let p = PlanarPose::from(&m);
        // The larger of the x and y deviations (3 cm), and the yaw's (0.05 rad).
        assert!((p.sigma.position - 0.03).abs() < 1e-12, "{:?}", p.sigma);
        assert!((p.sigma.heading - 0.05).abs() < 1e-12, "{:?}", p.sigma);
        // Unknown by the ROS conventions: zero, or -1 in the first entry.
        for bad in [0.0, -1.0, f64::NAN] {
            let mut m = m.clone();
            m.pose.covariance[0] = bad;
            assert_eq!(PlanarPose::from(&m).sigma.position, 0.0, "{bad}");
        }
        let plain = PoseStamped {
            header: m.header.clone(),
            pose: pose.pose,
        };
        assert_eq!(PlanarPose::from(&plain).sigma, PoseSigma::default());
    }

    fn cdr<T: Serialize>(m: &T) -> Vec<u8> {
        cdr_encoding::to_vec::<_, byteorder::LittleEndian>(m).unwrap()
    }

    /// The bytes any ROS 2 node puts on the wire (CDR, little endian, after the 4-byte
    /// encapsulation header): six doubles for a Twist.
    #[test]
    fn a_twist_is_six_little_endian_doubles() {
        let bytes = cdr(&Twist::planar(0.25, -0.5));
        let mut expect = Vec::new();
        for x in [0.25f64, 0.0, 0.0, 0.0, 0.0, -0.5] {
            expect.extend_from_slice(&x.to_le_bytes());
        }
        assert_eq!(bytes, expect);
    }

    /// Odometry: the header's stamp and frame (a string is its length with the NUL, its
    /// bytes and the NUL), the child frame, padding to 8 bytes, then 7 + 36 + 6 + 36
    /// doubles: 720 bytes with "odom" and "base_link".
    #[test]
    fn odometry_has_ros_2_s_layout() {
        let mut cov = [0.0; 36];
        cov[35] = 9.0;
        let m = Odometry {
            header: Header {
                stamp: Time { sec: 7, nanosec: 8 },
                frame_id: "odom".into(),
            },
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose::planar(1.5, -2.0, 0.0),
                covariance: cov,
            },
            twist: TwistWithCovariance {
                twist: Twist::planar(0.3, 0.1),
                covariance: cov,
            },
        };
        let b = cdr(&m);
        assert_eq!(b.len(), 720);
        assert_eq!(&b[0..4], &7i32.to_le_bytes());
        assert_eq!(&b[4..8], &8u32.to_le_bytes());
        assert_eq!(&b[8..12], &5u32.to_le_bytes());
        assert_eq!(&b[12..17], b"odom\0");
        assert_eq!(&b[20..24], &10u32.to_le_bytes());
        assert_eq!(&b[24..34], b"base_link\0");
        assert_eq!(&b[40..48], &1.5f64.to_le_bytes());
        assert_eq!(&b[48..56], &(-2.0f64).to_le_bytes());
        // After the pose (7 doubles) and its covariance (36) comes the twist's linear x.
        let twist_at = 40 + (7 + 36) * 8;
        assert_eq!(&b[twist_at..twist_at + 8], &0.3f64.to_le_bytes());
        let (back, _) = cdr_encoding::from_bytes::<Odometry, byteorder::LittleEndian>(&b).unwrap();
        assert_eq!(back, m);
        assert_eq!(PlanarPose::from(&back).v, Some(0.3));
    }

    #[test]
    fn time_splits_into_seconds_and_nanoseconds() {
        let t = Time::from_ns(1_765_000_000_123_456_789);
        assert_eq!((t.sec, t.nanosec), (1_765_000_000, 123_456_789));
        assert_eq!(t.as_ns(), 1_765_000_000_123_456_789);
    }
}
