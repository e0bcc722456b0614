//! The DDS side: one ROS 2 node per process (ros2-client on RustDDS), its spinner thread
//! (it answers discovery, so matches are seen), and the publishers and subscriptions of the
//! message types the bridge and the simulated robot use, with the QoS ROS 2 drivers use
//! for them.

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
};

use crate::config::{CmdType, PoseType, DOMAIN_ID};
use crate::msgs::{
    self, Header, Odometry, PlanarPose, PoseStamped, PoseWithCovarianceStamped, Time, Twist,
    TwistStamped,
};

/// Why the ROS 2 side could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// `ROS_DOMAIN_ID` is set but not a domain.
    #[error("ROS_DOMAIN_ID={0:?} is not a DDS domain (an integer 0 to 232)")]
    DomainEnv(String),
    /// A name is not a ROS 2 name.
    #[error("{what}: {why}")]
    Name {
        /// Which name.
        what: String,
        /// Why.
        why: String,
    },
    /// DDS refused to make an entity.
    #[error("cannot create {what}: {why}")]
    Create {
        /// Which.
        what: String,
        /// Why.
        why: String,
    },
}

/// The domain to join: `flag` when given, else `ROS_DOMAIN_ID` (as every ROS 2 node
/// reads it), else 0.
pub fn domain_id(flag: Option<u16>) -> Result<u16, NodeError> {
    if let Some(d) = flag {
        return Ok(d);
    }
    match std::env::var("ROS_DOMAIN_ID") {
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => v
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| DOMAIN_ID.contains(*d as f64))
            .ok_or(NodeError::DomainEnv(v)),
        Err(_) => Ok(0),
    }
}

/// QoS of a command topic: reliable, volatile, keep the last 10 (what `rclcpp`'s
/// `create_publisher(topic, 10)` gives, and what `diff_drive_controller` and RosAria
/// subscribe with).
pub fn command_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// QoS the bridge subscribes to poses with: best effort, keep the last 5 (`rclcpp`'s
/// SensorDataQoS). It matches reliable publishers as well as best-effort ones, and a lost
/// pose is never worth a retransmission: the next one is newer.
pub fn pose_qos() -> QosProfile {
    QosProfile::subscription_default().history(History::KeepLast { depth: 5 })
}

/// A node and the thread that spins it.
pub struct RosNode {
    /// The node.
    pub node: Node,
}

impl RosNode {
    /// Joins `domain` as node `namespace`/`name` and starts its spinner.
    pub fn start(domain: u16, namespace: &str, name: &str) -> Result<RosNode, NodeError> {
        let create = |what: &str, e: &dyn std::fmt::Debug| NodeError::Create {
            what: what.to_string(),
            why: format!("{e:?}"),
        };
        let ctx = Context::with_options(ContextOptions::new().domain_id(domain))
            .map_err(|e| create(&format!("a DDS participant in domain {domain}"), &e))?;
        let node_name = NodeName::new(namespace, name).map_err(|e| NodeError::Name {
            what: format!("node {namespace}/{name}"),
            why: format!("{e:?}"),
        })?;
        let mut node = ctx
            .new_node(
                node_name,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(|e| create("the ROS 2 node", &e))?;
        let spinner = node
            .spinner()
            .map_err(|e| create("the node's spinner", &e))?;
        std::thread::Builder::new()
            .name("ros2-spin".into())
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    eprintln!("ros2 spinner ended: {e:?}");
                }
            })
            .map_err(|e| create("the spinner thread", &e))?;
        Ok(RosNode { node })
    }

    fn topic(
        &self,
        namespace: &str,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, NodeError> {
        let name = Name::new(namespace, topic).map_err(|e| NodeError::Name {
            what: format!("topic {namespace}/{topic}"),
            why: format!("{e:?}"),
        })?;
        self.node
            .create_topic(&name, type_name, qos)
            .map_err(|e| NodeError::Create {
                what: format!("topic {namespace}/{topic}"),
                why: format!("{e:?}"),
            })
    }

    /// A publisher of `M` (ROS 2 type `type_name`) on `namespace`/`topic` with `qos`.
    fn publisher<M: serde::Serialize>(
        &mut self,
        namespace: &str,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> Result<Publisher<M>, NodeError> {
        let t = self.topic(namespace, topic, type_name, qos)?;
        self.node
            .create_publisher(&t, None)
            .map_err(|e| NodeError::Create {
                what: format!("a publisher on {namespace}/{topic}"),
                why: format!("{e:?}"),
            })
    }

    /// A subscription to `M` (ROS 2 type `type_name`) on `namespace`/`topic` with `qos`.
    fn subscription<M: 'static>(
        &mut self,
        namespace: &str,
        topic: &str,
        type_name: MessageTypeName,
        qos: QosProfile,
    ) -> Result<Subscription<M>, NodeError> {
        let t = self.topic(namespace, topic, type_name, &qos)?;
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(|e| NodeError::Create {
                what: format!("a subscription to {namespace}/{topic}"),
                why: format!("{e:?}"),
            })
    }

    /// A publisher of commands on `namespace`/`topic`.
    pub fn command_publisher(
        &mut self,
        namespace: &str,
        topic: &str,
        kind: CmdType,
        frame_id: &str,
    ) -> Result<CmdPublisher, NodeError> {
        let qos = command_qos();
        Ok(match kind {
            CmdType::Twist => {
                CmdPublisher::Twist(self.publisher(namespace, topic, msgs::twist_type(), &qos)?)
            }
            CmdType::TwistStamped => CmdPublisher::Stamped(
                self.publisher(namespace, topic, msgs::twist_stamped_type(), &qos)?,
                frame_id.to_string(),
            ),
        })
    }

    /// A subscription to poses on `namespace`/`topic`.
    pub fn pose_subscription(
        &mut self,
        namespace: &str,
        topic: &str,
        kind: PoseType,
    ) -> Result<PoseSubscription, NodeError> {
        let qos = pose_qos();
        Ok(match kind {
            PoseType::Odometry => PoseSubscription::Odometry(self.subscription(
                namespace,
                topic,
                msgs::odometry_type(),
                qos,
            )?),
            PoseType::PoseStamped => PoseSubscription::Stamped(self.subscription(
                namespace,
                topic,
                msgs::pose_stamped_type(),
                qos,
            )?),
            PoseType::PoseWithCovarianceStamped => {
                PoseSubscription::WithCovariance(self.subscription(
                    namespace,
                    topic,
                    msgs::pose_with_covariance_stamped_type(),
                    qos,
                )?)
            }
        })
    }

    /// A subscription to commands on `namespace`/`topic` (the simulated robot's side).
    pub fn command_subscription(
        &mut self,
        namespace: &str,
        topic: &str,
        kind: CmdType,
    ) -> Result<CmdSubscription, NodeError> {
        let qos = command_qos();
        Ok(match kind {
            CmdType::Twist => CmdSubscription::Twist(self.subscription(
                namespace,
                topic,
                msgs::twist_type(),
                qos,
            )?),
            CmdType::TwistStamped => CmdSubscription::Stamped(self.subscription(
                namespace,
                topic,
                msgs::twist_stamped_type(),
                qos,
            )?),
        })
    }

    /// A publisher of poses of type `kind` on `namespace`/`topic` (the simulated robot's
    /// side), with the QoS of `diff_drive_controller`'s odometry (reliable, keep the last
    /// 10).
    pub fn pose_publisher(
        &mut self,
        namespace: &str,
        topic: &str,
        kind: PoseType,
    ) -> Result<PosePublisher, NodeError> {
        let qos = command_qos();
        Ok(match kind {
            PoseType::Odometry => PosePublisher::Odometry(self.publisher(
                namespace,
                topic,
                msgs::odometry_type(),
                &qos,
            )?),
            PoseType::PoseStamped => PosePublisher::Stamped(self.publisher(
                namespace,
                topic,
                msgs::pose_stamped_type(),
                &qos,
            )?),
            PoseType::PoseWithCovarianceStamped => PosePublisher::WithCovariance(self.publisher(
                namespace,
                topic,
                msgs::pose_with_covariance_stamped_type(),
                &qos,
            )?),
        })
    }
}

/// A pose publisher of any of the three types.
pub enum PosePublisher {
    /// Odometry.
    Odometry(Publisher<Odometry>),
    /// PoseStamped.
    Stamped(Publisher<PoseStamped>),
    /// PoseWithCovarianceStamped.
    WithCovariance(Publisher<PoseWithCovarianceStamped>),
}

impl PosePublisher {
    /// Publishes `odom` as this publisher's type (the pose and header of it; the twist
    /// only in an Odometry). False when DDS refused the sample.
    pub fn publish(&self, odom: Odometry) -> bool {
        match self {
            PosePublisher::Odometry(p) => p.publish(odom).is_ok(),
            PosePublisher::Stamped(p) => p
                .publish(PoseStamped {
                    header: odom.header,
                    pose: odom.pose.pose,
                })
                .is_ok(),
            PosePublisher::WithCovariance(p) => p
                .publish(PoseWithCovarianceStamped {
                    header: odom.header,
                    pose: odom.pose,
                })
                .is_ok(),
        }
    }
}

/// A command publisher of either type.
pub enum CmdPublisher {
    /// Twist.
    Twist(Publisher<Twist>),
    /// TwistStamped, with its header's frame.
    Stamped(Publisher<TwistStamped>, String),
}

impl CmdPublisher {
    /// Publishes forward speed `v` and turn rate `omega`, stamped (when the type has a
    /// stamp) with `stamp_ns` on the ROS clock. False when DDS refused the sample.
    pub fn publish(&self, v: f64, omega: f64, stamp_ns: u64) -> bool {
        let twist = Twist::planar(v, omega);
        match self {
            CmdPublisher::Twist(p) => p.publish(twist).is_ok(),
            CmdPublisher::Stamped(p, frame) => p
                .publish(TwistStamped {
                    header: Header {
                        stamp: Time::from_ns(stamp_ns),
                        frame_id: frame.clone(),
                    },
                    twist,
                })
                .is_ok(),
        }
    }

    /// Subscriptions matched to it (known once the node's spinner has seen them).
    pub fn matched(&self, node: &Node) -> usize {
        match self {
            CmdPublisher::Twist(p) => p.get_subscription_count(node),
            CmdPublisher::Stamped(p, _) => p.get_subscription_count(node),
        }
    }
}

/// A pose subscription of any of the three types.
pub enum PoseSubscription {
    /// Odometry.
    Odometry(Subscription<Odometry>),
    /// PoseStamped.
    Stamped(Subscription<PoseStamped>),
    /// PoseWithCovarianceStamped.
    WithCovariance(Subscription<PoseWithCovarianceStamped>),
}

/// Takes everything waiting on `sub` and returns the newest message's pose, if any, and
/// how many messages were refused (their numbers not finite).
fn drain<M>(sub: &Subscription<M>, refused: &mut u64) -> Option<PlanarPose>
where
    for<'a> PlanarPose: From<&'a M>,
    M: serde::de::DeserializeOwned + 'static,
{
    let mut newest = None;
    // Bounded: a flood of samples cannot keep the bridge here.
    for _ in 0..256 {
        match sub.take() {
            Ok(Some((m, _))) => {
                let p = PlanarPose::from(&m);
                if p.is_finite() {
                    newest = Some(p);
                } else {
                    *refused += 1;
                }
            }
            Ok(None) => break,
            Err(_) => {
                *refused += 1;
                break;
            }
        }
    }
    newest
}

impl PoseSubscription {
    /// The newest pose received since the last call, if any; `refused` counts messages
    /// that were not poses (NaN or infinite numbers, undecodable).
    pub fn newest(&self, refused: &mut u64) -> Option<PlanarPose> {
        match self {
            PoseSubscription::Odometry(s) => drain(s, refused),
            PoseSubscription::Stamped(s) => drain(s, refused),
            PoseSubscription::WithCovariance(s) => drain(s, refused),
        }
    }

    /// Publishers matched to it.
    pub fn matched(&self, node: &Node) -> usize {
        match self {
            PoseSubscription::Odometry(s) => s.get_publisher_count(node),
            PoseSubscription::Stamped(s) => s.get_publisher_count(node),
            PoseSubscription::WithCovariance(s) => s.get_publisher_count(node),
        }
    }
}

/// A command received: forward speed, turn rate and, for TwistStamped, its stamp (ns on
/// the ROS clock).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
    /// The stamp of a TwistStamped.
    pub stamp_ns: Option<u64>,
}

/// A command subscription of either type.
pub enum CmdSubscription {
    /// Twist.
    Twist(Subscription<Twist>),
    /// TwistStamped.
    Stamped(Subscription<TwistStamped>),
}

impl CmdSubscription {
    /// The next command waiting, if any (commands with numbers that are not finite are
    /// skipped and counted in `refused`).
    pub fn next(&self, refused: &mut u64) -> Option<Command> {
        loop {
            let c = match self {
                CmdSubscription::Twist(s) => match s.take() {
                    Ok(Some((t, _))) => Command {
                        v: t.linear.x,
                        omega: t.angular.z,
                        stamp_ns: None,
                    },
                    Ok(None) => return None,
                    Err(_) => {
                        *refused += 1;
                        return None;
                    }
                },
                CmdSubscription::Stamped(s) => match s.take() {
                    Ok(Some((t, _))) => Command {
                        v: t.twist.linear.x,
                        omega: t.twist.angular.z,
                        stamp_ns: Some(t.header.stamp.as_ns()),
                    },
                    Ok(None) => return None,
                    Err(_) => {
                        *refused += 1;
                        return None;
                    }
                },
            };
            if c.v.is_finite() && c.omega.is_finite() {
                return Some(c);
            }
            *refused += 1;
        }
    }
}
