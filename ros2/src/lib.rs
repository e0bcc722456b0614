//! ROS 2 robots in a paracord fleet.
//!
//! - `paracord-ros2`, the bridge: a paracord driver towards the executor (over iceoryx2,
//!   like every other driver) and one ROS 2 node towards the robots. Per robot it
//!   publishes `geometry_msgs/msg/Twist` (or `TwistStamped`) on `/<robot>/cmd_vel`, the
//!   speed and turn rate that follow the robot's paracord path at the commanded speed from
//!   its measured pose, and subscribes to `nav_msgs/msg/Odometry` on `/<robot>/odom` (or a
//!   `PoseStamped` or `PoseWithCovarianceStamped`), mapped from the robot's odometry frame
//!   into the scenario's world frame ([`frame`]). It fails closed ([`bridge`]).
//! - `paracord-ros2-sim`, a simulated ROS 2 robot: a node that takes Twist, drives the
//!   differential-drive model of paracord's simulated robot ([`robot`]) and publishes
//!   Odometry, for tests and `paracord demo --ros2` (feature `sim`, on by default: it
//!   brings the executor's harness; the bridge alone builds with `default-features =
//!   false`).
//!
//! ROS 2 over DDS is ros2-client on RustDDS: RTPS with CDR and ROS 2's topic and type
//! names (`rt/A1/cmd_vel`, `geometry_msgs::msg::dds_::Twist_`), so nodes on Fast DDS or
//! Cyclone DDS interoperate, and it builds without a ROS installation.

pub mod bridge;
pub mod config;
pub mod frame;
pub mod msgs;
pub mod node;
#[cfg(feature = "sim")]
pub mod robot;
