//! The bridge's file (`config/ros2/bridge.toml` documents every key): the command rate and
//! the timeouts, the DDS domain, and per robot its namespace, topics, message types and
//! odometry frame. Every key is optional; a robot without a `[robot.NAME]` table gets the
//! defaults (`/<robot>/cmd_vel`, `/<robot>/odom`, Twist and Odometry, odometry frame =
//! world frame). Unknown keys are errors; every error names the file, the line and column,
//! and the key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use paracord_executor::control::{out_of_range, OutOfRange};
use paracord_executor::input::{ParseError, Problem};
use paracord_shared::limits::{self, Range};
use serde::Deserialize;
use toml::Spanned;

use crate::frame::Frame;

/// What the bridge publishes on a robot's command topic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum CmdType {
    /// `geometry_msgs/msg/Twist` (RosAria, most bases, Nav2's default).
    #[default]
    Twist,
    /// `geometry_msgs/msg/TwistStamped` (diff_drive_controller since Jazzy), stamped with
    /// the executor's send time on the ROS clock.
    TwistStamped,
}

/// What the bridge reads on a robot's pose topic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum PoseType {
    /// `nav_msgs/msg/Odometry` (pose and speed).
    #[default]
    Odometry,
    /// `geometry_msgs/msg/PoseStamped` (a localisation's pose; the speed is estimated).
    PoseStamped,
    /// `geometry_msgs/msg/PoseWithCovarianceStamped` (AMCL's).
    PoseWithCovarianceStamped,
}

/// The DDS domains ROS 2 nodes can use (RTPS's port mapping ends at 232).
pub const DOMAIN_ID: Range = Range::within(0.0, 232.0);
/// How old the newest pose may be before the robot counts as unseen, s.
pub const POSE_TIMEOUT: Range = Range::above(0.0, 10.0);
/// A robot's `pose_sigma` (m) and `heading_sigma` (rad): as the executor's.
pub const SIGMA: Range = Range::within(0.001, 1.0);
/// A heading, rad.
pub const YAW: Range = Range::within(-2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI);

/// One robot's ROS 2 side.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotTopics {
    /// The ROS namespace of its topics (`/A1`).
    pub namespace: String,
    /// The command topic, relative to the namespace (`cmd_vel`).
    pub cmd_topic: String,
    /// The command's type.
    pub cmd_type: CmdType,
    /// The pose topic, relative to the namespace (`odom`).
    pub pose_topic: String,
    /// The pose's type.
    pub pose_type: PoseType,
    /// The robot's odometry frame in the world frame.
    pub odom_to_world: Frame,
    /// `header.frame_id` of a TwistStamped (`base_link`).
    pub base_frame: String,
    /// The noise of its pose on each of x and y, m, where its messages state none
    /// (PoseStamped, or a covariance of 0 or -1); `None`: the executor's `pose_sigma`.
    pub pose_sigma: Option<f64>,
    /// The noise of its heading, rad, where its messages state none.
    pub heading_sigma: Option<f64>,
    /// The robot's body (footprint, top speed, acceleration limits), declared to the
    /// executor, which refuses a schedule that does not fit it; `None`: the schedule's
    /// is declared (and cannot be checked).
    pub body: Option<paracord_executor::driver::RobotBody>,
}

impl RobotTopics {
    /// The defaults for robot `name`: `/<name>/cmd_vel` (Twist), `/<name>/odom`
    /// (Odometry), odometry frame = world frame.
    pub fn defaults(name: &str) -> RobotTopics {
        RobotTopics {
            namespace: format!("/{name}"),
            cmd_topic: "cmd_vel".into(),
            cmd_type: CmdType::Twist,
            pose_topic: "odom".into(),
            pose_type: PoseType::Odometry,
            odom_to_world: Frame::IDENTITY,
            base_frame: "base_link".into(),
            pose_sigma: None,
            heading_sigma: None,
            body: None,
        }
    }
}

/// The bridge's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct BridgeConfig {
    /// Commands are published on every new setpoint and at least this often, Hz.
    pub rate_hz: f64,
    /// A robot whose newest pose is older than this is unseen: the bridge stops reporting
    /// it (the executor holds the fleet) and commands it zero, s.
    pub pose_timeout: f64,
    /// Setpoints older than this make the bridge command zero (the driver's watchdog), s.
    pub setpoint_timeout: f64,
    /// The DDS domain (`None`: `ROS_DOMAIN_ID`, else 0).
    pub domain_id: Option<u16>,
    /// Default command type of robots without their own.
    pub cmd_type: CmdType,
    /// Default pose type of robots without their own.
    pub pose_type: PoseType,
    /// Robots with settings of their own, by name.
    pub robots: BTreeMap<String, RobotTopics>,
    /// The robots whose table sets `cmd_type` (the others take the default, also when a
    /// flag changes it after the file was read).
    own_cmd_type: std::collections::BTreeSet<String>,
    /// The robots whose table sets `pose_type`.
    own_pose_type: std::collections::BTreeSet<String>,
    /// The file these came from (for errors about robot names), with its text.
    source: Option<(PathBuf, String)>,
}

impl Default for BridgeConfig {
    fn default() -> BridgeConfig {
        BridgeConfig {
            rate_hz: 50.0,
            pose_timeout: 0.25,
            setpoint_timeout: paracord_executor::driver::DEFAULT_WATCHDOG,
            domain_id: None,
            cmd_type: CmdType::Twist,
            pose_type: PoseType::Odometry,
            robots: BTreeMap::new(),
            own_cmd_type: Default::default(),
            own_pose_type: Default::default(),
            source: None,
        }
    }
}

impl BridgeConfig {
    /// The topics of robot `name`: its own table's, or the defaults with the file's
    /// default types.
    pub fn topics(&self, name: &str) -> RobotTopics {
        let mut t = self
            .robots
            .get(name)
            .cloned()
            .unwrap_or_else(|| RobotTopics::defaults(name));
        if !self.own_cmd_type.contains(name) {
            t.cmd_type = self.cmd_type;
        }
        if !self.own_pose_type.contains(name) {
            t.pose_type = self.pose_type;
        }
        t
    }

    /// Refuses a `[robot.NAME]` table of a robot the schedule does not have (`known`).
    pub fn check_robots(&self, known: &[String]) -> Result<(), ParseError> {
        for name in self.robots.keys() {
            if known.iter().any(|k| k == name) {
                continue;
            }
            let why = format!(
                "no robot {name:?} in the schedule (it has {})",
                known.join(", ")
            );
            let problem = Problem::Invalid {
                key: format!("robot.{name}"),
                why,
            };
            return Err(match &self.source {
                Some((file, text)) => {
                    let at = text.find(&format!("[robot.{name}]"));
                    ParseError::at(file, text, at, problem)
                }
                None => ParseError::at(Path::new("(flags)"), "", None, problem),
            });
        }
        Ok(())
    }
}

type Num = Option<Spanned<f64>>;

/// The version of the bridge settings' format this build reads (the file's optional
/// `version` key).
pub const VERSION: u32 = 1;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct File {
    version: Option<Spanned<i64>>,
    rate_hz: Num,
    pose_timeout: Num,
    setpoint_timeout: Num,
    domain_id: Option<Spanned<i64>>,
    cmd_type: Option<CmdType>,
    pose_type: Option<PoseType>,
    #[serde(default)]
    robot: BTreeMap<String, RobotFile>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    namespace: Option<Spanned<String>>,
    cmd_topic: Option<Spanned<String>>,
    cmd_type: Option<CmdType>,
    pose_topic: Option<Spanned<String>>,
    pose_type: Option<PoseType>,
    odom_to_world: Option<Spanned<[f64; 3]>>,
    base_frame: Option<Spanned<String>>,
    pose_sigma: Option<Spanned<f64>>,
    heading_sigma: Option<Spanned<f64>>,
    length: Option<Spanned<f64>>,
    width: Option<Spanned<f64>>,
    footprint: Option<Spanned<Vec<[f64; 2]>>>,
    max_speed: Option<Spanned<f64>>,
    max_accel: Option<Spanned<f64>>,
    max_decel: Option<Spanned<f64>>,
}

/// Why the bridge's file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{}: cannot read", .0.display())]
    Read(PathBuf, #[source] std::io::Error),
    /// The file is not right.
    #[error(transparent)]
    Parse(#[from] ParseError),
}

/// Reads the bridge's file.
pub fn load(path: &Path) -> Result<BridgeConfig, ConfigError> {
    let text =
        std::fs::read_to_string(path).map_err(|e| ConfigError::Read(path.to_path_buf(), e))?;
    Ok(parse(&text, path)?)
}

/// True when `name` is a ROS 2 name: `namespace` absolute (`/a/b`), a topic relative
/// (`cmd_vel`, `base/odom`), of letters, digits and underscores, no empty token and no
/// token starting with a digit.
fn valid_name(name: &str, absolute: bool) -> Result<(), String> {
    let body = if absolute {
        match name.strip_prefix('/') {
            Some("") => return Ok(()),
            Some(rest) => rest,
            None => {
                return Err(format!(
                    "{name:?} must start with / (an absolute namespace)"
                ))
            }
        }
    } else if name.starts_with('/') || name.starts_with('~') {
        return Err(format!(
            "{name:?} must be relative to the robot's namespace (no leading / or ~)"
        ));
    } else {
        name
    };
    for token in body.split('/') {
        let first = token.chars().next();
        if token.is_empty()
            || first.is_some_and(|c| c.is_ascii_digit())
            || !token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || token.contains("__")
        {
            return Err(format!(
                "{name:?} is not a ROS 2 name (tokens of letters, digits and single underscores, not starting with a digit, separated by /)"
            ));
        }
    }
    Ok(())
}

/// Parses the bridge's file text; `path` names it in errors.
pub fn parse(text: &str, path: &Path) -> Result<BridgeConfig, ParseError> {
    let f: File = toml::from_str(text).map_err(|e| ParseError::toml(path, text, e))?;
    paracord_executor::input::check_version(&f.version, VERSION, path, text)?;
    let at = |span: std::ops::Range<usize>, problem: Problem, key: &str| {
        ParseError::at(path, text, Some(span.start), problem).of_key(key)
    };
    let number = |v: &Num, key: &'static str, range: Range, unit: &'static str, default: f64| {
        let Some(v) = v else { return Ok(default) };
        match out_of_range(key, *v.get_ref(), range, unit) {
            Some(e) => Err(at(v.span(), Problem::OutOfRange(e), key)),
            None => Ok(*v.get_ref()),
        }
    };
    let d = BridgeConfig::default();
    let mut c = BridgeConfig {
        rate_hz: number(&f.rate_hz, "rate_hz", limits::RATE_HZ, "Hz", d.rate_hz)?,
        pose_timeout: number(
            &f.pose_timeout,
            "pose_timeout",
            POSE_TIMEOUT,
            "s",
            d.pose_timeout,
        )?,
        setpoint_timeout: number(
            &f.setpoint_timeout,
            "setpoint_timeout",
            limits::WATCHDOG,
            "s",
            d.setpoint_timeout,
        )?,
        domain_id: None,
        cmd_type: f.cmd_type.unwrap_or_default(),
        pose_type: f.pose_type.unwrap_or_default(),
        robots: BTreeMap::new(),
        own_cmd_type: Default::default(),
        own_pose_type: Default::default(),
        source: Some((path.to_path_buf(), text.to_string())),
    };
    if let Some(id) = &f.domain_id {
        let value = *id.get_ref();
        if !DOMAIN_ID.contains(value as f64) {
            let e = OutOfRange {
                key: "domain_id",
                value: value as f64,
                range: DOMAIN_ID,
                unit: "",
            };
            return Err(at(id.span(), Problem::OutOfRange(e), "domain_id"));
        }
        c.domain_id = Some(value as u16);
    }
    for (name, r) in &f.robot {
        let key = |k: &str| format!("robot.{name}.{k}");
        let mut t = c.topics(name);
        let name_of = |v: &Option<Spanned<String>>, k: &str, absolute: bool, into: &mut String| {
            if let Some(v) = v {
                valid_name(v.get_ref(), absolute)
                    .map_err(|why| at(v.span(), Problem::Invalid { key: key(k), why }, &key(k)))?;
                *into = v.get_ref().clone();
            }
            Ok::<(), ParseError>(())
        };
        name_of(&r.namespace, "namespace", true, &mut t.namespace)?;
        name_of(&r.cmd_topic, "cmd_topic", false, &mut t.cmd_topic)?;
        name_of(&r.pose_topic, "pose_topic", false, &mut t.pose_topic)?;
        if let Some(frame) = &r.base_frame {
            if frame.get_ref().is_empty() || frame.get_ref().chars().any(char::is_control) {
                let why = "must be a frame name (not empty, no control characters)".into();
                return Err(at(
                    frame.span(),
                    Problem::Invalid {
                        key: key("base_frame"),
                        why,
                    },
                    &key("base_frame"),
                ));
            }
            t.base_frame = frame.get_ref().clone();
        }
        if let Some(v) = r.cmd_type {
            t.cmd_type = v;
            c.own_cmd_type.insert(name.clone());
        }
        if let Some(v) = r.pose_type {
            t.pose_type = v;
            c.own_pose_type.insert(name.clone());
        }
        if let Some(frame) = &r.odom_to_world {
            let [x, y, yaw] = *frame.get_ref();
            let check = |k: &'static str, v: f64, range: Range, unit: &'static str| {
                out_of_range(k, v, range, unit).map_or(Ok(()), |e| {
                    Err(at(
                        frame.span(),
                        Problem::OutOfRange(e),
                        &key("odom_to_world"),
                    ))
                })
            };
            check("odom_to_world x", x, limits::COORDINATE, "m")?;
            check("odom_to_world y", y, limits::COORDINATE, "m")?;
            check("odom_to_world yaw", yaw, YAW, "rad")?;
            t.odom_to_world = Frame::at(x, y, yaw);
        }
        let sigma = |v: &Option<Spanned<f64>>, k: &'static str, unit: &'static str| {
            let Some(v) = v else { return Ok(None) };
            match out_of_range(k, *v.get_ref(), SIGMA, unit) {
                Some(e) => Err(at(v.span(), Problem::OutOfRange(e), &key(k))),
                None => Ok(Some(*v.get_ref())),
            }
        };
        t.pose_sigma = sigma(&r.pose_sigma, "pose_sigma", "m")?.or(t.pose_sigma);
        t.heading_sigma = sigma(&r.heading_sigma, "heading_sigma", "rad")?.or(t.heading_sigma);
        t.body = body(r, &key, &at)?;
        c.robots.insert(name.clone(), t);
    }
    Ok(c)
}

/// A robot table's body: `length` and `width` (a rectangle centred on the path point) or
/// `footprint` (a convex polygon, body frame), with `max_speed`, and optionally
/// `max_accel` and `max_decel`; none of them: `None`.
fn body(
    r: &RobotFile,
    key: &dyn Fn(&str) -> String,
    at: &dyn Fn(std::ops::Range<usize>, Problem, &str) -> ParseError,
) -> Result<Option<paracord_executor::driver::RobotBody>, ParseError> {
    use paracord_shared::footprint::Footprint;
    let value = |v: &Option<Spanned<f64>>, k: &'static str, range: Range, unit: &'static str| {
        let Some(v) = v else { return Ok(None) };
        match out_of_range(k, *v.get_ref(), range, unit) {
            Some(e) => Err(at(v.span(), Problem::OutOfRange(e), &key(k))),
            None => Ok(Some(*v.get_ref())),
        }
    };
    let length = value(&r.length, "length", limits::FOOTPRINT_EXTENT, "m")?;
    let width = value(&r.width, "width", limits::FOOTPRINT_EXTENT, "m")?;
    let max_speed = value(&r.max_speed, "max_speed", limits::MAX_SPEED, "m/s")?;
    let max_accel = value(&r.max_accel, "max_accel", limits::ACCEL, "m/s²")?;
    let max_decel = value(&r.max_decel, "max_decel", limits::ACCEL, "m/s²")?;
    let given = [
        r.length.as_ref().map(|v| v.span()),
        r.width.as_ref().map(|v| v.span()),
        r.footprint.as_ref().map(|v| v.span()),
        r.max_speed.as_ref().map(|v| v.span()),
        r.max_accel.as_ref().map(|v| v.span()),
        r.max_decel.as_ref().map(|v| v.span()),
    ];
    let Some(first) = given.iter().flatten().next().cloned() else {
        return Ok(None);
    };
    let invalid = |span: std::ops::Range<usize>, k: &str, why: &str| {
        at(
            span,
            Problem::Invalid {
                key: key(k),
                why: why.to_string(),
            },
            &key(k),
        )
    };
    let footprint = match (&r.footprint, length, width) {
        (Some(f), None, None) => {
            let points: Vec<_> = f
                .get_ref()
                .iter()
                .map(|p| paracord_shared::geometry::vec2(p[0], p[1]))
                .collect();
            let too_far = points
                .iter()
                .any(|p| !limits::FOOTPRINT_EXTENT.contains(p.x.abs().max(p.y.abs()).max(1e-9)));
            if too_far {
                return Err(invalid(f.span(), "footprint", "a vertex beyond 10 m"));
            }
            Footprint::polygon(&points)
                .map_err(|e| invalid(f.span(), "footprint", &e.to_string()))?
        }
        (None, Some(l), Some(w)) => Footprint::rectangle(l, w)
            .map_err(|e| invalid(first.clone(), "length", &e.to_string()))?,
        _ => {
            return Err(invalid(
                first,
                "footprint",
                "a robot's body is length and width, or footprint (a polygon), with max_speed",
            ))
        }
    };
    let Some(max_speed) = max_speed else {
        return Err(invalid(
            first,
            "max_speed",
            "a robot's body needs its max_speed (m/s)",
        ));
    };
    Ok(Some(paracord_executor::driver::RobotBody {
        footprint,
        max_speed,
        max_accel: max_accel.unwrap_or(f64::INFINITY),
        max_decel: max_decel.or(max_accel).unwrap_or(f64::INFINITY),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_str(text: &str) -> Result<BridgeConfig, String> {
        parse(text, Path::new("bridge.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn a_robot_table_declares_its_body_or_says_what_is_missing() {
        let c =
            parse_str("[robot.A1]\nlength = 0.4\nwidth = 0.3\nmax_speed = 0.5\nmax_accel = 0.3\n")
                .unwrap();
        let b = c.topics("A1").body.expect("a body");
        assert_eq!(b.footprint.vertices().len(), 4);
        assert_eq!((b.max_speed, b.max_accel, b.max_decel), (0.5, 0.3, 0.3));
        assert_eq!(c.topics("A2").body, None);
        let c = parse_str(
            "[robot.A1]\nfootprint = [[0.3, 0.0], [-0.2, 0.2], [-0.2, -0.2]]\nmax_speed = 1\n",
        )
        .unwrap();
        assert_eq!(c.topics("A1").body.unwrap().footprint.vertices().len(), 3);
        for (text, want) in [
            (
                "[robot.A1]\nlength = 0.4\nmax_speed = 1\n",
                "bridge.toml:2:10: robot.A1.footprint",
            ),
            (
                "[robot.A1]\nlength = 0.4\nwidth = 0.3\n",
                "robot.A1.max_speed: a robot's body needs",
            ),
            (
                "[robot.A1]\nlength = 0.4\nwidth = 0.3\nmax_speed = 11\n",
                "max_speed = 11 is out of range",
            ),
            (
                "[robot.A1]\nfootprint = [[0, 0], [1, 1], [2, 2]]\nmax_speed = 1\n",
                "robot.A1.footprint",
            ),
        ] {
            let e = parse_str(text).unwrap_err();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn an_empty_file_is_the_defaults() {
        let c = parse_str("").unwrap();
        assert_eq!(c.rate_hz, 50.0);
        assert_eq!(c.topics("A1"), RobotTopics::defaults("A1"));
        assert_eq!(c.topics("A1").namespace, "/A1");
    }

    #[test]
    fn the_shipped_file_documents_the_defaults() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../config/ros2/bridge.toml"
        ));
        let c = parse(&std::fs::read_to_string(path).unwrap(), path).unwrap();
        let d = BridgeConfig::default();
        assert_eq!(
            (
                c.rate_hz,
                c.pose_timeout,
                c.setpoint_timeout,
                c.domain_id,
                c.cmd_type,
                c.pose_type
            ),
            (
                d.rate_hz,
                d.pose_timeout,
                d.setpoint_timeout,
                d.domain_id,
                d.cmd_type,
                d.pose_type
            )
        );
        assert!(c.robots.is_empty());
    }

    #[test]
    fn a_robot_table_states_the_noise_of_its_pose_and_a_value_out_of_range_is_named() {
        let c = parse_str("[robot.A1]\npose_sigma = 0.03\nheading_sigma = 0.02\n").unwrap();
        let t = c.topics("A1");
        assert_eq!((t.pose_sigma, t.heading_sigma), (Some(0.03), Some(0.02)));
        assert_eq!(c.topics("A2").pose_sigma, None);
        let e = parse_str("[robot.A1]\npose_sigma = 0\n").unwrap_err();
        assert!(
            e.contains("bridge.toml:2") && e.contains("pose_sigma = 0"),
            "{e}"
        );
        assert!(e.contains("[0.001, 1]"), "{e}");
    }

    #[test]
    fn a_robot_table_overrides_its_topics_and_frame() {
        let c = parse_str(
            "cmd_type = \"twist_stamped\"\n[robot.A1]\nnamespace = \"/p3dx\"\npose_topic = \"RosAria/pose\"\nodom_to_world = [1.0, 2.0, 0.5]\n",
        )
        .unwrap();
        let t = c.topics("A1");
        assert_eq!(t.namespace, "/p3dx");
        assert_eq!(t.pose_topic, "RosAria/pose");
        assert_eq!(t.cmd_type, CmdType::TwistStamped);
        assert_eq!(t.odom_to_world, Frame::at(1.0, 2.0, 0.5));
        // A robot without a table takes the file's default types.
        assert_eq!(c.topics("A2").cmd_type, CmdType::TwistStamped);
    }

    #[test]
    fn a_default_type_changed_after_reading_reaches_every_robot_without_its_own() {
        let mut c = parse_str(
            "[robot.A1]\nodom_to_world = [1.0, 0.0, 0.0]\n[robot.A2]\ncmd_type = \"twist\"\n",
        )
        .unwrap();
        c.cmd_type = CmdType::TwistStamped;
        assert_eq!(c.topics("A1").cmd_type, CmdType::TwistStamped);
        assert_eq!(c.topics("A3").cmd_type, CmdType::TwistStamped);
        assert_eq!(c.topics("A2").cmd_type, CmdType::Twist);
    }

    #[test]
    fn errors_name_the_file_line_and_key() {
        let e = parse_str("rate_hz = 50\n\n[robot.A1]\npose_timeout = 2\n").unwrap_err();
        assert!(e.starts_with("bridge.toml:4"), "{e}");
        assert!(e.contains("pose_timeout"), "{e}");
        let e = parse_str("rate_hz = 5000\n").unwrap_err();
        assert!(
            e.starts_with("bridge.toml:1:11") && e.contains("rate_hz"),
            "{e}"
        );
        let e = parse_str("[robot.A1]\nnamespace = \"A1\"\n").unwrap_err();
        assert!(
            e.starts_with("bridge.toml:2") && e.contains("robot.A1.namespace"),
            "{e}"
        );
        let e = parse_str("[robot.A1]\ncmd_topic = \"cmd vel\"\n").unwrap_err();
        assert!(
            e.contains("robot.A1.cmd_topic") && e.contains("not a ROS 2 name"),
            "{e}"
        );
        let e = parse_str("[robot.A1]\npose_type = \"gps\"\n").unwrap_err();
        assert!(
            e.starts_with("bridge.toml:2") && e.contains("odometry"),
            "{e}"
        );
        let e = parse_str("domain_id = 300\n").unwrap_err();
        assert!(e.contains("domain_id") && e.contains("300"), "{e}");
        let e = parse_str("[robot.A1]\nodom_to_world = [0.0, 0.0, 9.0]\n").unwrap_err();
        assert!(e.starts_with("bridge.toml:2") && e.contains("yaw"), "{e}");
    }

    #[test]
    fn a_table_of_a_robot_not_in_the_schedule_is_refused_by_its_line() {
        let c = parse_str("rate_hz = 20\n[robot.B7]\nnamespace = \"/b7\"\n").unwrap();
        let e = c
            .check_robots(&["A1".to_string(), "A2".to_string()])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("bridge.toml:2") && e.contains("B7") && e.contains("A1, A2"),
            "{e}"
        );
        assert!(c.check_robots(&["B7".to_string()]).is_ok());
    }

    #[test]
    fn a_format_version_other_than_1_is_refused_with_its_line() {
        assert_eq!(
            parse_str(
                "version = 1
"
            )
            .unwrap()
            .rate_hz,
            50.0
        );
        let e = parse_str(
            "rate_hz = 40
version = 3
",
        )
        .unwrap_err();
        assert!(e.contains("bridge.toml:2:"), "{e}");
        assert!(
            e.contains("version = 3: this paracord reads version 1"),
            "{e}"
        );
    }
}
