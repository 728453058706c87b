"""An independent ROS 2 peer on rmw_zenoh's wire, for checking goalfilter's: it uses the
eclipse-zenoh Python package for the transport and rosbags for CDR and REP-2016 type hashes
(neither written by us), and nothing of goalfilter's own code.

    python3 peer.py GOALFILTER_BINARY

starts `goalfilter sim-node --zenoh-router` on a free loopback port, subscribes to its /tf
and /joint_states by the keys rmw_zenoh would use (hashes from rosbags), decodes them with
rosbags, then publishes TwistStamped commands (encoded by rosbags, with rmw_zenoh's attachment)
pushing the end effector along +x for a second, and checks in /tf that it moved. Exits 0 on
success, 1 with the reason otherwise. Multicast scouting is off; only 127.0.0.1 is used.
"""

import socket
import struct
import subprocess
import sys
import time

import zenoh
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types


def key(topic, typ):
    pkg, kind, name = typ.split("/")
    return f"0/{topic.strip('/')}/{pkg}::{kind}::dds_::{name}_/{TS.hash_rihs01(typ)}"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def fail(why):
    print(f"peer.py: FAILED: {why}")
    sys.exit(1)


def main():
    binary = sys.argv[1]
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    node = subprocess.Popen(
        [binary, "sim-node", "--scene", "kitchen", "--zenoh-router", "--zenoh", endpoint, "--seconds", "20"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        time.sleep(1.0)
        conf = zenoh.Config()
        conf.insert_json5("mode", '"peer"')
        conf.insert_json5("scouting/multicast/enabled", "false")
        conf.insert_json5("connect/endpoints", f'["{endpoint}"]')
        conf.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
        session = zenoh.open(conf)
        ee = []
        joints = []

        def on_tf(sample):
            msg = TS.deserialize_cdr(bytes(sample.payload.to_bytes()), "tf2_msgs/msg/TFMessage")
            for t in msg.transforms:
                if t.header.frame_id == "world" and t.child_frame_id == "tool0":
                    ee.append(t.transform.translation.x)

        def on_joints(sample):
            joints.append(TS.deserialize_cdr(bytes(sample.payload.to_bytes()), "sensor_msgs/msg/JointState"))

        session.declare_subscriber(key("/tf", "tf2_msgs/msg/TFMessage"), on_tf)
        session.declare_subscriber(key("/joint_states", "sensor_msgs/msg/JointState"), on_joints)
        deadline = time.time() + 5
        while not ee and time.time() < deadline:
            time.sleep(0.01)
        if not ee:
            fail("no /tf with world→tool0 arrived in 5 s")
        if not joints or "oven" not in list(joints[-1].name):
            fail(f"no /joint_states naming the oven's joint: {joints[-1:]}")
        start_x = ee[-1]
        pub = session.declare_publisher(key("/servo_node/delta_twist_cmds", "geometry_msgs/msg/TwistStamped"))
        gid = bytes(range(16))
        for seq in range(1, 101):
            now = time.time()
            msg = T["geometry_msgs/msg/TwistStamped"](
                header=T["std_msgs/msg/Header"](
                    stamp=T["builtin_interfaces/msg/Time"](sec=int(now), nanosec=int((now % 1) * 1e9)),
                    frame_id="world",
                ),
                twist=T["geometry_msgs/msg/Twist"](
                    linear=T["geometry_msgs/msg/Vector3"](x=0.1, y=0.0, z=0.0),
                    angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                ),
            )
            # rmw_zenoh's attachment: sequence number, source time (ns), then the GID with its length.
            attachment = struct.pack("<qq", seq, int(now * 1e9)) + bytes([16]) + gid
            pub.put(bytes(TS.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped")), attachment=attachment)
            time.sleep(0.01)
        time.sleep(0.2)
        moved = ee[-1] - start_x
        if not 0.05 < moved < 0.15:
            fail(f"the end effector moved {moved:.3f} m along x under 1 s at 0.1 m/s")
        print(f"peer.py: ok: /tf and /joint_states decoded by rosbags; 1 s of twists at 0.1 m/s moved the end effector {moved:.3f} m")
        session.close()
    finally:
        node.terminate()
        out, _ = node.communicate(timeout=10)
        print(out.strip())


main()
