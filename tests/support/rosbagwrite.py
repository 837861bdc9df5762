"""Write sensor_msgs/Imu bags with rosbags' own writers (ROS 1 .bag, ROS 2 sqlite3 and mcap)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

IMU = "sensor_msgs/msg/Imu"


def _messages(store, stamps_ns, gyro, accel, frame, cov):
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Quat, Vec = T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"]
    no_orient = np.array([-1.0] + [0.0] * 8)
    for k, ns in enumerate(stamps_ns):
        sec, nsec = divmod(int(ns), 1_000_000_000)
        hdr = Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=frame) if "seq" not in Header.__dataclass_fields__ \
            else Header(seq=k, stamp=Time(sec=sec, nanosec=nsec), frame_id=frame)
        yield int(ns), T[IMU](
            header=hdr, orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0), orientation_covariance=no_orient,
            angular_velocity=Vec(x=float(gyro[k, 0]), y=float(gyro[k, 1]), z=float(gyro[k, 2])),
            angular_velocity_covariance=np.asarray(cov[0], dtype=np.float64),
            linear_acceleration=Vec(x=float(accel[k, 0]), y=float(accel[k, 1]), z=float(accel[k, 2])),
            linear_acceleration_covariance=np.asarray(cov[1], dtype=np.float64))


def write_bag(path, topics, *, kind="ros1", frame="imu_link", extra_topics=(), receive_delay_ns=300_000,
              receive_ns=None, compression=None, chunk_bytes=None):
    """topics: {name: (stamps_ns, gyro (n,3) rad/s, accel (n,3) m/s^2, (gyro_cov9, accel_cov9))}.

    kind: "ros1" (.bag), "sqlite3" or "mcap" (a ROS 2 folder). Bag receive stamps are the header
    stamps plus ``receive_delay_ns`` (or ``receive_ns``, one array for every topic). extra_topics: names of std_msgs/String topics to add.
    compression: "bz2" or "lz4" chunks (ros1), "zstd" chunks (mcap); chunk_bytes: a ROS 1 chunk's
    size threshold (rosbags' default 1 MiB; an MCAP chunk is always about 1 MiB).
    """
    path = Path(path)
    store = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.ROS2_HUMBLE)
    if kind == "ros1":
        writer = Writer1(path)
        ser = store.serialize_ros1
        if compression:
            writer.set_compression(Writer1.CompressionFormat[compression.upper()])
        if chunk_bytes:
            writer.chunk_threshold = chunk_bytes
    else:
        plugin = StoragePlugin.MCAP if kind == "mcap" else StoragePlugin.SQLITE3
        writer = Writer2(path, version=9, storage_plugin=plugin)
        ser = store.serialize_cdr
        if compression:
            from rosbags.rosbag2 import CompressionFormat, CompressionMode

            writer.set_compression(CompressionMode.STORAGE, CompressionFormat[compression.upper()])
    with writer:
        for name, (stamps, gyro, accel, cov) in topics.items():
            conn = writer.add_connection(name, IMU, typestore=store)
            for k, (ns, msg) in enumerate(_messages(store, stamps, gyro, accel, frame, cov)):
                rx = int(receive_ns[k]) if receive_ns is not None else ns + receive_delay_ns
                writer.write(conn, rx, ser(msg, IMU))
        for name in extra_topics:
            conn = writer.add_connection(name, "std_msgs/msg/String", typestore=store)
            for k in range(5):
                writer.write(conn, 1_000_000_000 + k, ser(store.types["std_msgs/msg/String"](data=f"m{k}"),
                                                          "std_msgs/msg/String"))
    return path
