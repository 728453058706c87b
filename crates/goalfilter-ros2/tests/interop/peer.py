"""An independent ROS 2 peer on rmw_zenoh's wire, for checking goalfilter's: it uses the
eclipse-zenoh Python package for the transport and rosbags for CDR and REP-2016 type hashes
(neither written by us), and nothing of goalfilter's own code.

    python3 peer.py GOALFILTER_BINARY

starts `goalfilter sim-node --zenoh-router` on a free loopback port, subscribes to its /tf
and /joint_states by the keys rmw_zenoh would use (hashes from rosbags), decodes them with
rosbags, then publishes TwistStamped commands (encoded by rosbags, with rmw_zenoh's attachment)
pushing the end effector along +x for a second, and checks in /tf that it moved. Then it is a
client of the gripper's control_msgs/action/GripperCommand: it closes the gripper through the
action's send_goal service and asks get_result for how the goal ended, requests and answers
encoded and decoded by rosbags (the action's message types registered from control_msgs'
definitions; a service's own hash, which rosbags does not compute, is read from the server's
liveliness token). Exits 0 on success, 1 with the reason otherwise. Multicast scouting is off;
only 127.0.0.1 is used.
"""

import socket
import struct
import subprocess
import sys
import time

import numpy as np  # rosbags' arrays (it depends on numpy)
import zenoh
from rosbags.typesys import Stores, get_typestore, get_types_from_msg

TS = get_typestore(Stores.ROS2_JAZZY)
# control_msgs is not in rosbags' store: its gripper action's messages, from their definitions.
GRIPPER = {
    "control_msgs/msg/GripperCommand": "float64 position\nfloat64 max_effort",
    "control_msgs/action/GripperCommand_Goal": "control_msgs/msg/GripperCommand command",
    "control_msgs/action/GripperCommand_Result": "float64 position\nfloat64 effort\nbool stalled\nbool reached_goal",
    "control_msgs/action/GripperCommand_SendGoal_Request": "unique_identifier_msgs/msg/UUID goal_id\ncontrol_msgs/action/GripperCommand_Goal goal",
    "control_msgs/action/GripperCommand_SendGoal_Response": "bool accepted\nbuiltin_interfaces/msg/Time stamp",
    "control_msgs/action/GripperCommand_GetResult_Request": "unique_identifier_msgs/msg/UUID goal_id",
    "control_msgs/action/GripperCommand_GetResult_Response": "int8 status\ncontrol_msgs/action/GripperCommand_Result result",
}
_types = {}
for _name, _text in GRIPPER.items():
    _types.update(get_types_from_msg(_text, _name))
TS.register(_types)
T = TS.types
SUCCEEDED = 4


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


def service_key(session, name):
    """The key of the service server `name` (e.g. /a/_action/send_goal), from its liveliness
    token: <domain>/<name>/<dds type>/<hash>."""
    mangled = name.replace("/", "%")
    deadline = time.time() + 5
    while time.time() < deadline:
        for reply in session.liveliness().get("@ros2_lv/0/**", timeout=1.0):
            parts = str(reply.ok.key_expr).split("/")
            # @ros2_lv/domain/zid/nid/eid/SS/enclave/namespace/node/name/type/hash/qos
            if len(parts) >= 12 and parts[5] == "SS" and parts[9] == mangled:
                return f"0/{name.strip('/')}/{parts[10]}/{parts[11]}"
        time.sleep(0.1)
    fail(f"no service server for {name} among the liveliness tokens")


def call(session, key, request, request_type, response_type, seq):
    """One service call, with rmw_zenoh's attachment; the decoded answer."""
    now = time.time()
    attachment = struct.pack("<qq", seq, int(now * 1e9)) + bytes([16]) + bytes(range(100, 116))
    payload = bytes(TS.serialize_cdr(request, request_type))
    for reply in session.get(key, payload=payload, attachment=attachment, timeout=5.0):
        if reply.ok is None:
            fail(f"{key}: an error reply")
        return TS.deserialize_cdr(bytes(reply.ok.payload.to_bytes()), response_type)
    fail(f"{key}: no answer in 5 s")


def close_the_gripper(session):
    """Closes the gripper through its action (the hand is at home, near nothing): how the
    goal ended, and where the fingers stopped."""
    action = "/gripper_controller/gripper_cmd/_action"
    goal_id = T["unique_identifier_msgs/msg/UUID"](uuid=np.arange(16, dtype=np.uint8))
    request = T["control_msgs/action/GripperCommand_SendGoal_Request"](
        goal_id=goal_id,
        goal=T["control_msgs/action/GripperCommand_Goal"](
            command=T["control_msgs/msg/GripperCommand"](position=0.0, max_effort=20.0)
        ),
    )
    accepted = call(
        session,
        service_key(session, f"{action}/send_goal"),
        request,
        "control_msgs/action/GripperCommand_SendGoal_Request",
        "control_msgs/action/GripperCommand_SendGoal_Response",
        1,
    )
    if not accepted.accepted:
        fail("the gripper refused its goal")
    time.sleep(0.1)
    ended = call(
        session,
        service_key(session, f"{action}/get_result"),
        T["control_msgs/action/GripperCommand_GetResult_Request"](goal_id=goal_id),
        "control_msgs/action/GripperCommand_GetResult_Request",
        "control_msgs/action/GripperCommand_GetResult_Response",
        2,
    )
    return ended.status, ended.result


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
        # /tf and /joint_states go out in the same step, /tf first: wait for both (the first
        # /tf alone can come before its step's joints).
        deadline = time.time() + 5
        while not (ee and joints) and time.time() < deadline:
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
        status, result = close_the_gripper(session)
        if status != SUCCEEDED or result.stalled or not result.reached_goal:
            fail(f"closing on nothing: status {status}, result {result}")
        print(f"peer.py: ok: /tf and /joint_states decoded by rosbags; 1 s of twists at 0.1 m/s moved the end effector {moved:.3f} m; the gripper's action closed it (status {status}, position {result.position} m, not stalled)")
        session.close()
    finally:
        node.terminate()
        out, _ = node.communicate(timeout=10)
        print(out.strip())


main()
