#!/usr/bin/env python3
"""A ROS 2 robot on Eclipse Cyclone DDS (not RustDDS), for paracord's interop test.

It speaks ROS 2's wire format by hand, as every ROS 2 node on Cyclone DDS does: the DDS
topics rt/NAMESPACE/cmd_vel (geometry_msgs::msg::dds_::Twist_) and rt/NAMESPACE/odom
(nav_msgs::msg::dds_::Odometry_). It integrates a unicycle from the Twist it takes (speed
changes at most --accel m/s^2; a command older than 0.5 s is zero) and publishes Odometry
at 50 Hz; it writes its true pose at every step to --trace, in the format of
paracord-ros2-sim (t_ns on CLOCK_MONOTONIC, x, y, yaw, v, omega, timed_out, cmd_v,
cmd_omega, commands). Runs until SIGTERM or SIGINT.
"""

import argparse
import math
import signal
import time
from dataclasses import dataclass, field

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float64, int32, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", required=True)
    p.add_argument("--domain-id", type=int, default=0)
    p.add_argument("--x", type=float, default=0.0)
    p.add_argument("--y", type=float, default=0.0)
    p.add_argument("--yaw", type=float, default=0.0)
    p.add_argument("--max-speed", type=float, default=1.0)
    p.add_argument("--accel", type=float, default=1.0)
    p.add_argument("--trace", required=True)
    a = p.parse_args()

    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))

    dp = DomainParticipant(a.domain_id)
    reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
    cmd = DataReader(dp, Topic(dp, f"rt/{a.robot}/cmd_vel", Twist), qos=reliable)
    odom = DataWriter(dp, Topic(dp, f"rt/{a.robot}/odom", Odometry), qos=reliable)
    print(f"cyclone_robot {a.robot}: rt/{a.robot}/cmd_vel -> rt/{a.robot}/odom, domain {a.domain_id},", flush=True)

    x, y, yaw, v, w = a.x, a.y, a.yaw, 0.0, 0.0
    cmd_v, cmd_w, cmd_at, commands = 0.0, 0.0, None, 0
    step = 0.002
    last = time.monotonic_ns()
    next_odom = last
    with open(a.trace, "w") as trace:
        trace.write("t_ns,x,y,yaw,v,omega,timed_out,cmd_v,cmd_omega,commands\n")
        while not stop:
            now = time.monotonic_ns()
            for s in cmd.take(N=64):
                if isinstance(s, Twist):
                    cmd_v = max(-a.max_speed, min(a.max_speed, s.linear.x))
                    cmd_w = s.angular.z
                    cmd_at = now
                    commands += 1
            timed_out = cmd_at is None or now - cmd_at > 500_000_000
            tv, tw = (0.0, 0.0) if timed_out else (cmd_v, cmd_w)
            dt = (now - last) * 1e-9
            last = now
            dv = max(-a.accel * dt, min(a.accel * dt, tv - v))
            v += dv
            w = tw
            mid = yaw + 0.5 * w * dt
            x += v * dt * math.cos(mid)
            y += v * dt * math.sin(mid)
            yaw = math.atan2(math.sin(yaw + w * dt), math.cos(yaw + w * dt))
            trace.write(f"{now},{x:.6f},{y:.6f},{yaw:.6f},{v:.6f},{w:.6f},{int(timed_out)},{cmd_v:.6f},{cmd_w:.6f},{commands}\n")
            if now >= next_odom:
                next_odom += 20_000_000
                t = time.time_ns()
                m = Odometry()
                m.header = Header(stamp=Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000), frame_id="odom")
                m.child_frame_id = "base_link"
                m.pose.pose.position = Point(x=x, y=y)
                m.pose.pose.orientation = Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))
                m.twist.twist.linear = Vector3(x=v)
                m.twist.twist.angular = Vector3(z=w)
                odom.write(m)
            time.sleep(max(0.0, step - (time.monotonic_ns() - now) * 1e-9))
    print(f"cyclone_robot {a.robot}: {commands} commands, at ({x:.3f}, {y:.3f}, {yaw:.3f})", flush=True)


if __name__ == "__main__":
    main()
