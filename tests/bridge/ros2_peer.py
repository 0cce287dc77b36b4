#!/usr/bin/env python3
"""The ROS 2 peer of `vrpg bridge ros2` (docs/bridge.md): a standard DDS implementation (Eclipse Cyclone DDS,
the `cyclonedds` wheel from PyPI) publishes nav_msgs/Odometry on /odom (REP-103: ENU, yaw counter-clockwise
from East, FLU twist) and /clock, and checks the geometry_msgs/Twist (/cmd_vel) and TwistStamped
(/cmd_vel_stamped) the bridge answers with against a hand computation of the scenario's law in NED
(tests/bridge/ros2_check.toml: the auxiliary Lyapunov law (43), paper Eq. 43, on the circle R = 30 m, no
observer). The frame conversion here is written out independently of the bridge's.

  python ros2_peer.py DOMAIN        (the bridge runs `vrpg bridge ros2 tests/bridge/ros2_check.toml --domain DOMAIN`)
Exit 0 when every answer matches to 1e-9, else 1 with the reason.
"""
import math
import sys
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
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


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
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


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


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time = field(default_factory=Time)


def ssa(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


# The scenario (tests/bridge/ros2_check.toml).
R, UD, EX, K1, K2 = 30.0, 0.5, 0.8, 0.8, 1.0
U_BOX, R_BOX = (0.0, 1.0), (-0.2, 0.2)


def by_hand(t, x, y, psi):
    """(u_r, r_r) of law (43) in NED for pose (x North, y East, psi clockwise from North) at time t."""
    zeta = UD / R * t  # zeta' = U_d / R on the circle (Eq. 8), zeta(0) = 0
    pd = (R * math.cos(zeta), R * math.sin(zeta))
    gamma = math.atan2(R * math.cos(zeta), -R * math.sin(zeta))  # tangent of P_d'(zeta) = R(-sin, cos)
    pv = (x + EX * math.cos(psi), y + EX * math.sin(psi))  # VRP (Eq. 6)
    dx, dy = pd[0] - pv[0], pd[1] - pv[1]
    xe = math.cos(psi) * dx + math.sin(psi) * dy  # Eq. (11): R(psi)^T (P_d - P_v)
    ye = -math.sin(psi) * dx + math.cos(psi) * dy
    psie = ssa(gamma - psi)
    u = UD * math.cos(psie) + K1 * xe  # (43a)
    r = (UD * math.sin(psie) + K2 * ye) / EX  # (43b)
    return min(max(u, U_BOX[0]), U_BOX[1]), min(max(r, R_BOX[0]), R_BOX[1])


def odometry(t, x, y, psi, u, v, r):
    """REP-103 Odometry of a NED pose, written out here: ENU position (East, North), yaw CCW from East."""
    yaw = math.pi / 2 - psi
    return Odometry(
        header=Header(stamp=Time(int(t), int(round((t - int(t)) * 1e9))), frame_id="odom"),
        child_frame_id="base_link",
        pose=PoseWithCovariance(pose=Pose(position=Point(x=y, y=x), orientation=Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2)))),
        twist=TwistWithCovariance(twist=Twist(linear=Vector3(x=u, y=-v), angular=Vector3(z=-r))),
    )


def main():
    domain = int(sys.argv[1])
    rel = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.Volatile, Policy.History.KeepLast(10))
    dp = DomainParticipant(domain)
    w_odom = DataWriter(dp, Topic(dp, "rt/odom", Odometry, qos=rel), qos=rel)
    w_clock = DataWriter(dp, Topic(dp, "rt/clock", Clock, qos=rel), qos=rel)
    r_twist = DataReader(dp, Topic(dp, "rt/cmd_vel", Twist, qos=rel), qos=rel)
    r_stamped = DataReader(dp, Topic(dp, "rt/cmd_vel_stamped", TwistStamped, qos=rel), qos=rel)
    # Poses chosen all round: inside and outside the circle, headings in every quadrant, one saturating.
    poses = [(0.0, 20.0, 5.0, math.radians(60)), (0.1, 28.0, -3.0, math.radians(100)),
             (0.2, 31.0, 2.0, math.radians(-150)), (0.3, -5.0, 29.0, math.radians(200)),
             (0.4, 29.5, 1.5, math.radians(91)), (0.5, 30.0556, -0.52, math.radians(90.48)),
             (0.6, 30.02, -0.45, math.radians(89.0))]  # the last two: VRP near P_d, nothing saturates
    deadline = time.time() + 60
    checked = 0
    for (t, x, y, psi) in poses:
        want = by_hand(t, x, y, psi)
        got = None
        resend = 0.0
        while got is None:
            if time.time() > deadline:
                print(f"FAIL: no answer from the bridge for t = {t} s")
                return 1
            if time.time() - resend > 0.5:  # until the bridge has discovered us
                w_odom.write(odometry(t, x, y, psi, 0.5, 0.0, 0.0))
                w_clock.write(Clock(clock=Time(int(t), int(round((t - int(t)) * 1e9)))))
                resend = time.time()
            for s in r_stamped.take(N=20):
                st = s.header.stamp.sec + s.header.stamp.nanosec * 1e-9
                if abs(st - t) < 1e-6:
                    got = s
            time.sleep(0.01)
        u, r = got.twist.linear.x, -got.twist.angular.z  # FLU angular.z is counter-clockwise: r = -z
        err = max(abs(u - want[0]), abs(r - want[1]))
        print(f"t = {t:.1f} s pose NED ({x}, {y}, {math.degrees(psi):.0f} deg): bridge u_r = {u:.9f} m/s, "
              f"r_r = {r:.9f} rad/s; by hand {want[0]:.9f}, {want[1]:.9f}; |diff| {err:.1e}; "
              f"frame {got.header.frame_id}")
        if not err < 1e-9:
            print("FAIL: the answer differs from the hand computation")
            return 1
        checked += 1
    plain = r_twist.take(N=100)
    if not plain:
        print("FAIL: nothing on /cmd_vel")
        return 1
    last = plain[-1]
    if abs(last.linear.x - got.twist.linear.x) > 0 or abs(last.angular.z - got.twist.angular.z) > 0:
        print("FAIL: /cmd_vel and /cmd_vel_stamped disagree")
        return 1
    # End of the mission: the bridge exits when the clock reaches the scenario's duration (1 s).
    for _ in range(20):
        w_clock.write(Clock(clock=Time(1, 0)))
        time.sleep(0.05)
    print(f"ros2 peer: {checked} answers match the hand computation (ENU/FLU <-> NED, law (43)); "
          f"{len(plain)} Twist messages on /cmd_vel")
    return 0


if __name__ == "__main__":
    sys.exit(main())
