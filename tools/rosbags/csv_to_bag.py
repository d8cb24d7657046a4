#!/usr/bin/env python3
"""Writes a CSV v1 demonstration as a rosbag2 bag with the Python `rosbags` package.

An independent writer for skillseg's bag reader (crates/skillseg-ros2): the messages are
serialised by rosbags' own CDR code and stored by its own MCAP or SQLite writer, so a test
that reads the bag back checks skillseg against another implementation, not against itself.

The bag uses skillseg's default topic map and publishes as a robot would:

- /wrench (geometry_msgs/msg/WrenchStamped): every CSV sample, stamped ORIGIN + time;
- /ee_pose (geometry_msgs/msg/PoseStamped): at --pose-hz on its own clock (starting
  --phase-ms after the first sample), the CSV pose interpolated there (linear, slerp);
- /gripper/joint_states (sensor_msgs/msg/JointState): at --joints-hz, two finger joints of
  half the interpolated width each;
- /gripper/state (std_msgs/msg/Int8) and /skill_label (std_msgs/msg/String): on change,
  unstamped (receive time only);

every message received --delay-ms after its stamp, in receive order.

    python3 tools/rosbags/csv_to_bag.py DEMO.csv OUT_DIR --storage mcap \
        --pose-hz 100 --joints-hz 30

OUT_DIR must not exist; rosbags makes it with metadata.yaml and one storage file.
"""

import argparse
import bisect
import csv
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

ORIGIN_NS = 1_700_000_000_000_000_000


def read_csv(path):
    """The CSV v1 rows as dictionaries of floats (label kept as text)."""
    with open(path, newline="", encoding="utf-8-sig") as handle:
        rows = []
        for row in csv.DictReader(handle):
            sample = {key: float(value) for key, value in row.items() if key != "label"}
            sample["label"] = (row.get("label") or "").strip()
            rows.append(sample)
    if len(rows) < 2:
        sys.exit(f"{path}: needs at least two samples")
    return rows


def slerp(q0, q1, fraction):
    """Slerp of two (w, x, y, z) quaternions along the shorter arc."""
    dot = sum(a * b for a, b in zip(q0, q1))
    if dot < 0.0:
        q1, dot = [-c for c in q1], -dot
    if dot > 0.9995:
        mixed = [a + (b - a) * fraction for a, b in zip(q0, q1)]
    else:
        angle = math.acos(min(dot, 1.0))
        s0 = math.sin((1.0 - fraction) * angle) / math.sin(angle)
        s1 = math.sin(fraction * angle) / math.sin(angle)
        mixed = [s0 * a + s1 * b for a, b in zip(q0, q1)]
    norm = math.sqrt(sum(c * c for c in mixed))
    return [c / norm for c in mixed]


def at(rows, times, time):
    """Position, orientation (w, x, y, z) and width interpolated at `time`, held outside."""
    after = min(max(bisect.bisect_right(times, time), 1), len(rows) - 1)
    a, b = rows[after - 1], rows[after]
    fraction = min(max((time - a["time"]) / (b["time"] - a["time"]), 0.0), 1.0)

    def lerp(key):
        return a[key] + (b[key] - a[key]) * fraction

    position = [lerp("pos_x"), lerp("pos_y"), lerp("pos_z")]
    quat = lambda r: [r["quat_w"], r["quat_x"], r["quat_y"], r["quat_z"]]  # noqa: E731
    return position, slerp(quat(a), quat(b), fraction), lerp("gripper_width")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--storage", choices=["mcap", "sqlite3"], default="mcap")
    parser.add_argument("--pose-hz", type=float, default=100.0)
    parser.add_argument("--joints-hz", type=float, default=30.0)
    parser.add_argument("--phase-ms", type=float, default=3.0)
    parser.add_argument("--delay-ms", type=float, default=1.5)
    args = parser.parse_args()

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {
        name: store.types[name]
        for name in [
            "builtin_interfaces/msg/Time",
            "std_msgs/msg/Header",
            "std_msgs/msg/Int8",
            "std_msgs/msg/String",
            "geometry_msgs/msg/Vector3",
            "geometry_msgs/msg/Wrench",
            "geometry_msgs/msg/WrenchStamped",
            "geometry_msgs/msg/Point",
            "geometry_msgs/msg/Quaternion",
            "geometry_msgs/msg/Pose",
            "geometry_msgs/msg/PoseStamped",
            "sensor_msgs/msg/JointState",
        ]
    }
    Time = types["builtin_interfaces/msg/Time"]
    Header = types["std_msgs/msg/Header"]
    Vector3 = types["geometry_msgs/msg/Vector3"]

    def header(stamp_ns, frame):
        return Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame)

    rows = read_csv(args.csv)
    times = [row["time"] for row in rows]
    start, end = times[0], times[-1]
    delay_ns = round(args.delay_ms * 1e6)

    def stamp_of(time):
        return ORIGIN_NS + round((time - start) * 1e9)

    # (receive time, topic, message) for every message; sorted at the end.
    out = []
    for index, row in enumerate(rows):
        stamp = stamp_of(row["time"])
        wrench = types["geometry_msgs/msg/Wrench"](
            force=Vector3(x=row["force_x"], y=row["force_y"], z=row["force_z"]),
            torque=Vector3(x=row["torque_x"], y=row["torque_y"], z=row["torque_z"]),
        )
        out.append((stamp + delay_ns, "/wrench",
                    types["geometry_msgs/msg/WrenchStamped"](header=header(stamp, "ft_sensor"),
                                                             wrench=wrench)))
        previous = rows[index - 1] if index > 0 else None
        if previous is None or previous["gripper_state"] != row["gripper_state"]:
            out.append((stamp + delay_ns, "/gripper/state",
                        types["std_msgs/msg/Int8"](data=int(row["gripper_state"]))))
        if row["label"] and (previous is None or previous["label"] != row["label"]):
            out.append((stamp + delay_ns, "/skill_label",
                        types["std_msgs/msg/String"](data=row["label"])))

    def clock(rate_hz):
        """Stamps (seconds) of a topic at its own rate, from the phase to the end."""
        time, step = start + args.phase_ms * 1e-3, 1.0 / rate_hz
        while time <= end:
            yield time
            time += step

    for time in clock(args.pose_hz):
        position, (w, x, y, z), _ = at(rows, times, time)
        stamp = stamp_of(time)
        pose = types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=position[0], y=position[1], z=position[2]),
            orientation=types["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
        )
        out.append((stamp + delay_ns, "/ee_pose",
                    types["geometry_msgs/msg/PoseStamped"](header=header(stamp, "base"), pose=pose)))
    for time in clock(args.joints_hz):
        _, _, width = at(rows, times, time)
        stamp = stamp_of(time)
        out.append((stamp + delay_ns, "/gripper/joint_states",
                    types["sensor_msgs/msg/JointState"](
                        header=header(stamp, ""),
                        name=["left_finger_joint", "right_finger_joint"],
                        position=np.array([width / 2.0, width / 2.0]),
                        velocity=np.array([], dtype=np.float64),
                        effort=np.array([], dtype=np.float64))))
    out.sort(key=lambda item: item[0])

    topic_types = {
        "/wrench": "geometry_msgs/msg/WrenchStamped",
        "/ee_pose": "geometry_msgs/msg/PoseStamped",
        "/gripper/joint_states": "sensor_msgs/msg/JointState",
        "/gripper/state": "std_msgs/msg/Int8",
        "/skill_label": "std_msgs/msg/String",
    }
    storage = StoragePlugin.MCAP if args.storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(args.out, version=9, storage_plugin=storage) as writer:
        connections = {
            topic: writer.add_connection(topic, msgtype, typestore=store)
            for topic, msgtype in topic_types.items()
        }
        for received, topic, message in out:
            data = store.serialize_cdr(message, topic_types[topic])
            writer.write(connections[topic], received, data)
    counts = {topic: sum(1 for _, t, _ in out if t == topic) for topic in topic_types}
    print(f"{args.out}: {', '.join(f'{t} {n}' for t, n in counts.items())}")


if __name__ == "__main__":
    main()
