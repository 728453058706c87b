"""Writes the CDR payloads `tests/cdr.rs` checks our encoding against, with rosbags (an
independent implementation of ROS 2's CDR and REP-2016 hashes, from PyPI).

    python3 -m pip install rosbags==0.11.9
    python3 crates/goalfilter-ros2/tests/interop/cdr_vectors.py

prints one `(type, hex)` line per message: the same messages `tests/cdr.rs` builds.
"""

import numpy as np
from rosbags.typesys import Stores, get_typestore

ts = get_typestore(Stores.ROS2_JAZZY)
T = ts.types


def time(sec, nanosec):
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


def header(frame):
    return T["std_msgs/msg/Header"](stamp=time(12, 345_000_000), frame_id=frame)


def vec3(x, y, z):
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def point(x, y, z):
    return T["geometry_msgs/msg/Point"](x=x, y=y, z=z)


def quat(x, y, z, w):
    return T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)


def pose():
    return T["geometry_msgs/msg/Pose"](
        position=point(0.5, -0.25, 0.125), orientation=quat(0.0, 0.0, 0.6, 0.8)
    )


def color(r, g, b, a):
    return T["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=a)


MESSAGES = {
    "geometry_msgs/msg/TwistStamped": T["geometry_msgs/msg/TwistStamped"](
        header=header("world"),
        twist=T["geometry_msgs/msg/Twist"](
            linear=vec3(0.1, -0.2, 0.05), angular=vec3(0.0, 0.0, 0.5)
        ),
    ),
    "geometry_msgs/msg/PoseStamped": T["geometry_msgs/msg/PoseStamped"](
        header=header("world"), pose=pose()
    ),
    "tf2_msgs/msg/TFMessage": T["tf2_msgs/msg/TFMessage"](
        transforms=[
            T["geometry_msgs/msg/TransformStamped"](
                header=header("world"),
                child_frame_id=child,
                transform=T["geometry_msgs/msg/Transform"](
                    translation=vec3(0.5, -0.25, 0.125), rotation=quat(0.0, 0.0, 0.6, 0.8)
                ),
            )
            for child in ["ee", "oven"]
        ]
    ),
    "sensor_msgs/msg/Joy": T["sensor_msgs/msg/Joy"](
        header=header("joy"),
        axes=np.array([0.5, -1.0, 0.0, 0.25], dtype=np.float32),
        buttons=np.array([0, 1, 0, 0, 1], dtype=np.int32),
    ),
    "sensor_msgs/msg/JointState": T["sensor_msgs/msg/JointState"](
        header=header("world"),
        name=["oven_door", "drawer"],
        position=np.array([0.75, 0.1], dtype=np.float64),
        velocity=np.array([], dtype=np.float64),
        effort=np.array([], dtype=np.float64),
    ),
    "std_msgs/msg/String": T["std_msgs/msg/String"](data='{"map": "open(oven)"}'),
    "visualization_msgs/msg/MarkerArray": T["visualization_msgs/msg/MarkerArray"](
        markers=[
            T["visualization_msgs/msg/Marker"](
                header=header("world"),
                ns="goals",
                id=3,
                type=4,
                action=0,
                pose=pose(),
                scale=vec3(0.01, 0.0, 0.0),
                color=color(0.2, 0.4, 0.6, 1.0),
                lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=500_000_000),
                frame_locked=False,
                points=[point(0.0, 0.0, 0.0), point(0.1, 0.2, 0.3)],
                colors=[],
                texture_resource="",
                texture=T["sensor_msgs/msg/CompressedImage"](
                    header=T["std_msgs/msg/Header"](stamp=time(0, 0), frame_id=""),
                    format="",
                    data=np.array([], dtype=np.uint8),
                ),
                uv_coordinates=[],
                text="open(oven) 0.82",
                mesh_resource="",
                mesh_file=T["visualization_msgs/msg/MeshFile"](
                    filename="", data=np.array([], dtype=np.uint8)
                ),
                mesh_use_embedded_materials=False,
            )
        ]
    ),
    # A 4 × 2 YUYV camera frame (rows padded to 10 bytes), and a JPEG-compressed one's
    # first bytes: what a camera driver and image_transport's compressed topic send.
    "sensor_msgs/msg/Image": T["sensor_msgs/msg/Image"](
        header=header("camera"),
        height=2,
        width=4,
        encoding="yuv422_yuy2",
        is_bigendian=0,
        step=10,
        data=np.arange(20, dtype=np.uint8),
    ),
    "sensor_msgs/msg/CompressedImage": T["sensor_msgs/msg/CompressedImage"](
        header=header("camera"),
        format="rgb8; jpeg compressed bgr8",
        data=np.array([0xFF, 0xD8, 0xFF, 0xE0, 0x00], dtype=np.uint8),
    ),
}

for name, msg in MESSAGES.items():
    print(f'("{name}", "{bytes(ts.serialize_cdr(msg, name)).hex()}"),')
