"""Ground-truth poses from bag topics: PoseStamped, PoseWithCovarianceStamped, Odometry,
TransformStamped and tf2_msgs/TFMessage.

Motion-capture topics (``/vrpn_client_node/<body>/pose``, as in the TIERS datasets) are found
by name first, then any other pose or odometry topic, and only then ``/tf`` (which also holds
odometry estimates and static frames, so it is a last resort).
"""

from __future__ import annotations

import re

import numpy as np
from scipy.spatial.transform import Rotation

from lidarenh.io.trajectory import Trajectory

POSE_TYPES = (
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/TransformStamped",
)
TF_TYPE = "tf2_msgs/msg/TFMessage"
# names that say "this is ground truth", best first
TRUTH_NAMES = re.compile(r"vrpn|mocap|optitrack|vicon|qualisys|ground_?truth|groundtruth|gt\b")


def truth_candidates(connections: list) -> list[str]:
    """Topics that could hold ground truth, most likely first."""
    def rank(conn) -> tuple:
        named = bool(TRUTH_NAMES.search(conn.topic.lower()))
        is_tf = conn.msgtype == TF_TYPE
        return (is_tf, not named, POSE_TYPES.index(conn.msgtype) if not is_tf else 0, conn.topic)

    usable = [
        c for c in connections
        if c.msgtype in POSE_TYPES or (c.msgtype == TF_TYPE and "static" not in c.topic)
    ]
    seen, topics = set(), []
    for conn in sorted(usable, key=rank):
        if conn.topic not in seen:
            seen.add(conn.topic)
            topics.append(conn.topic)
    return topics


def stamp_ns(header, fallback: int) -> int:
    """Header stamp in ns, or `fallback` (the bag time) when the stamp is zero."""
    ns = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    return ns or int(fallback)


def _pose_matrix(position, orientation) -> np.ndarray:
    """4x4 from a geometry_msgs Point/Vector3 and Quaternion."""
    out = np.eye(4)
    q = np.array([orientation.x, orientation.y, orientation.z, orientation.w], dtype=np.float64)
    if np.linalg.norm(q) > 0:
        out[:3, :3] = Rotation.from_quat(q).as_matrix()
    out[:3, 3] = [position.x, position.y, position.z]
    return out


def poses_of(
    msg, msgtype: str, bag_time: int, child: str | None
) -> list[tuple[int, np.ndarray, str]]:
    """(stamp ns, 4x4 pose, label) entries one message contributes."""
    if msgtype == "geometry_msgs/msg/PoseStamped":
        return [(stamp_ns(msg.header, bag_time), _pose_matrix(msg.pose.position,
                                                               msg.pose.orientation), "")]
    if msgtype in ("geometry_msgs/msg/PoseWithCovarianceStamped", "nav_msgs/msg/Odometry"):
        pose = msg.pose.pose
        return [(stamp_ns(msg.header, bag_time), _pose_matrix(pose.position, pose.orientation),
                 "")]
    transforms = [msg] if msgtype == "geometry_msgs/msg/TransformStamped" else msg.transforms
    out = []
    for tf in transforms:
        label = f"{tf.header.frame_id}->{tf.child_frame_id}"
        if child is None or tf.child_frame_id == child:
            tr = tf.transform
            out.append((stamp_ns(tf.header, bag_time), _pose_matrix(tr.translation, tr.rotation),
                        label))
    return out


def trajectory_from_entries(entries: list[tuple[int, np.ndarray, str]], topic: str) -> Trajectory:
    """Trajectory of the entries; for TF, the transform pair seen most often."""
    labels = [e[2] for e in entries]
    label = max(set(labels), key=labels.count) if entries else ""
    chosen = [e for e in entries if e[2] == label]
    stamps = np.array([e[0] for e in chosen], dtype=np.int64)
    poses = np.array([e[1] for e in chosen]).reshape(-1, 4, 4)
    # Repeated stamps (republished poses) would break interpolation: keep the first of each.
    stamps, first = np.unique(stamps, return_index=True)
    name = f"{topic} ({label})" if label else topic
    return Trajectory(stamps, poses[first], frame=name)
