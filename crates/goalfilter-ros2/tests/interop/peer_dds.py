"""An independent ROS 2 peer on DDS, for checking goalfilter's DDS wire: Eclipse Cyclone DDS
(the `cyclonedds` Python package, the C library ROS 2's rmw_cyclonedds_cpp is built on) for
discovery, RTPS and CDR, with the ROS 2 message types written out here from their definitions
under the DDS names ROS gives them, and nothing of goalfilter's own code.

    unshare -rn sh -c 'ip link set lo up && python3 peer_dds.py GOALFILTER_BINARY'

It must run in a network namespace that holds only loopback (it checks), and Cyclone is told
to use loopback with multicast off, peers found by unicast on 127.0.0.1. It starts
`goalfilter sim-node --transport dds` (interfaces 127.0.0.1, the cyclonedds service mapping),
reads its rt/tf and rt/joint_states, publishes TwistStamped on rt/servo_node/delta_twist_cmds
pushing the end effector along +x for a second, and checks in /tf that it moved. Then it
closes the gripper through the action's send_goal and get_result services as
rmw_cyclonedds_cpp frames them (a 16-byte header of client id and sequence number before the
request, carried back before the reply).

Then the other way round: the peer is the arm (rt/tf with the hand, and the gripper action
served in rmw_cyclonedds_cpp's framing, the header given back as it came), and
`goalfilter demo --robot ros2 --transport dds --user udp:...` is goalfilter on it; the peer
closes the gripper through the demo's UDP input. The bridge asks for the goal's result only
once it has matched the send_goal reply, and reports a result it cannot match as a failed
command after its 3 s timeout: so a get_result request, and a summary with no failed command
3.5 s later, say that goalfilter's client matched both replies. Exits 0 on success, 1 with the
reason otherwise.
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

CYCLONE = (
    '<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/>'
    "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
    "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
    '<Peers><Peer Address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
)
os.environ["CYCLONEDDS_URI"] = CYCLONE

from cyclonedds.core import Policy, Qos  # noqa: E402 (after the configuration is set)
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float64, int8, int32, int64, sequence, uint8, uint32, uint64  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

DOMAIN = 7
SUCCEEDED = 4


def fail(why):
    print(f"peer_dds.py: FAILED: {why}")
    sys.exit(1)


# The ROS 2 messages, under the DDS names rosidl gives them (pkg::msg::dds_::Name_).
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header
    twist: Twist


@dataclass
class Transform(IdlStruct, typename="geometry_msgs::msg::dds_::Transform_"):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TransformStamped_"):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename="tf2_msgs::msg::dds_::TFMessage_"):
    transforms: sequence[TransformStamped]


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


@dataclass
class UUID(IdlStruct, typename="unique_identifier_msgs::msg::dds_::UUID_"):
    uuid: array[uint8, 16]


@dataclass
class GripperCommand(IdlStruct, typename="control_msgs::msg::dds_::GripperCommand_"):
    position: float64
    max_effort: float64


@dataclass
class GripperGoal(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_Goal_"):
    command: GripperCommand


@dataclass
class GripperResult(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_Result_"):
    position: float64
    effort: float64
    stalled: bool
    reached_goal: bool


# Service requests and replies as rmw_cyclonedds_cpp frames them: its header (the client's id,
# the call's sequence number) before the message's own fields.
@dataclass
class SendGoalRequest(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_SendGoal_Request_"):
    client: uint64
    seq: int64
    goal_id: UUID
    goal: GripperGoal


@dataclass
class SendGoalResponse(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_SendGoal_Response_"):
    client: uint64
    seq: int64
    accepted: bool
    stamp: Time


@dataclass
class GetResultRequest(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_GetResult_Request_"):
    client: uint64
    seq: int64
    goal_id: UUID


@dataclass
class GetResultResponse(IdlStruct, typename="control_msgs::action::dds_::GripperCommand_GetResult_Response_"):
    client: uint64
    seq: int64
    status: int8
    result: GripperResult


# ROS 2's default QoS, and plain CDR (XCDR1), as rmw_cyclonedds_cpp asks for.
QOS = Qos(
    Policy.Reliability.Reliable(max_blocking_time=100_000_000),
    Policy.Durability.Volatile,
    Policy.History.KeepLast(10),
    Policy.DataRepresentation(use_cdrv0_representation=True),
)
CLIENT = 0x0123456789ABCDEF


def call(dp, service, request, response_type, seq, timeout_s=5.0):
    """One call of `service` in rmw_cyclonedds_cpp's framing: the reply whose header is ours."""
    base = f"{service.strip('/')}"
    writer = DataWriter(dp, Topic(dp, f"rq/{base}Request", type(request), qos=QOS), qos=QOS)
    reader = DataReader(dp, Topic(dp, f"rr/{base}Reply", response_type, qos=QOS), qos=QOS)
    deadline = time.time() + timeout_s
    # Requests written before the server's reader is matched are lost (volatile): resend until
    # an answer comes, as a client that waits for its service would.
    while time.time() < deadline:
        writer.write(request)
        until = time.time() + 0.5
        while time.time() < until:
            for answer in reader.take(N=10):
                if answer.client == CLIENT and answer.seq == seq:
                    return answer
            time.sleep(0.01)
    fail(f"{service}: no answer with our header in {timeout_s} s")


def serve(reader, writer, answer):
    """Answers every request waiting, its header given back; how many were answered."""
    n = 0
    for request in reader.take(N=10):
        writer.write(answer(request.client, request.seq))
        n += 1
    return n


def goalfilter_calls_cyclone(dp, binary, config):
    """goalfilter's bridge calls the gripper of an arm that is this peer."""
    action = "gripper_controller/gripper_cmd/_action"
    tf = DataWriter(dp, Topic(dp, "rt/tf", TFMessage, qos=QOS), qos=QOS)
    goals = DataReader(dp, Topic(dp, f"rq/{action}/send_goalRequest", SendGoalRequest, qos=QOS), qos=QOS)
    accepted = DataWriter(dp, Topic(dp, f"rr/{action}/send_goalReply", SendGoalResponse, qos=QOS), qos=QOS)
    results = DataReader(dp, Topic(dp, f"rq/{action}/get_resultRequest", GetResultRequest, qos=QOS), qos=QOS)
    ended = DataWriter(dp, Topic(dp, f"rr/{action}/get_resultReply", GetResultResponse, qos=QOS), qos=QOS)
    hand = TFMessage(
        transforms=[
            TransformStamped(
                header=Header(stamp=Time(0, 0), frame_id="world"),
                child_frame_id="tool0",
                transform=Transform(Vector3(0.4, 0.0, 0.3), Quaternion(0.0, 0.0, 0.0, 1.0)),
            )
        ]
    )
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    demo = subprocess.Popen(
        [binary, "demo", "--robot", "ros2", "--scene", "kitchen", "--config", config, "--user", "udp:127.0.0.1:9872",
         "--condition", "teleop", "--seconds", "30", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    start, asked, served = time.time(), None, [0, 0]
    seq = 0
    while asked is None or time.time() - asked < 3.5:
        if time.time() - start > 25:
            demo.kill()
            fail("goalfilter never asked for the gripper goal's result")
        seq += 1
        closed = time.time() - start > 2
        tf.write(hand)
        sample = {"seq": seq, "linear_m_per_s": [0, 0, 0], "gripper": "closed" if closed else "open"}
        udp.sendto(json.dumps(sample).encode(), ("127.0.0.1", 9872))
        served[0] += serve(goals, accepted, lambda c, s: SendGoalResponse(c, s, True, Time(0, 0)))
        served[1] += serve(
            results, ended, lambda c, s: GetResultResponse(c, s, SUCCEEDED, GripperResult(0.0, 0.0, False, True))
        )
        if served[1] and asked is None:
            asked = time.time()
        time.sleep(0.02)
    for _ in range(5):
        udp.sendto(b'{"quit": true}', ("127.0.0.1", 9872))
        tf.write(hand)
        time.sleep(0.02)
    out, err = demo.communicate(timeout=20)
    if demo.returncode != 0:
        fail(f"demo failed: {err}")
    summary = json.loads(out)
    if summary["ended"] != "device_finished" or summary["command_failures"] != 0:
        fail(f"goalfilter did not match Cyclone DDS's replies: {summary['command_failures']} failed commands, "
             f"the first: {summary['first_command_failure']}")
    print(
        f"peer_dds.py: ok: goalfilter's bridge, as the client of a gripper served in rmw_cyclonedds_cpp's framing, "
        f"matched its replies ({served[0]} send_goal, {served[1]} get_result requests; no failed command 3.5 s after "
        f"the result)"
    )


def main():
    names = sorted(name for _, name in socket.if_nameindex())
    if names != ["lo"]:
        fail(f"run me in a network namespace holding only loopback (unshare -rn); interfaces here: {names}")
    binary = sys.argv[1]
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        f.write(
            f'[ros2]\ntransport = "dds"\ndomain = {DOMAIN}\n'
            '[ros2.dds]\ninterfaces = ["127.0.0.1"]\nservices = "cyclonedds"\n'
        )
        config = f.name
    node = subprocess.Popen(
        [binary, "sim-node", "--scene", "kitchen", "--config", config, "--domain", str(DOMAIN), "--seconds", "20"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        dp = DomainParticipant(DOMAIN)
        tf = DataReader(dp, Topic(dp, "rt/tf", TFMessage, qos=QOS), qos=QOS)
        joints_reader = DataReader(dp, Topic(dp, "rt/joint_states", JointState, qos=QOS), qos=QOS)
        ee, joints = [], []

        def drain():
            for msg in tf.take(N=100):
                for t in msg.transforms:
                    if t.header.frame_id == "world" and t.child_frame_id == "tool0":
                        ee.append(t.transform.translation.x)
            joints.extend(joints_reader.take(N=100))

        deadline = time.time() + 10
        while not (ee and joints) and time.time() < deadline:
            drain()
            time.sleep(0.01)
        if not ee:
            fail("no rt/tf with world→tool0 arrived in 10 s")
        if "oven" not in list(joints[-1].name):
            fail(f"no rt/joint_states naming the oven's joint: {joints[-1:]}")
        start_x = ee[-1]
        twists = DataWriter(dp, Topic(dp, "rt/servo_node/delta_twist_cmds", TwistStamped, qos=QOS), qos=QOS)
        for _ in range(100):
            now = time.time()
            twists.write(
                TwistStamped(
                    header=Header(stamp=Time(sec=int(now), nanosec=int((now % 1) * 1e9)), frame_id="world"),
                    twist=Twist(linear=Vector3(0.1, 0.0, 0.0), angular=Vector3(0.0, 0.0, 0.0)),
                )
            )
            drain()
            time.sleep(0.01)
        time.sleep(0.2)
        drain()
        moved = ee[-1] - start_x
        if not 0.05 < moved < 0.15:
            fail(f"the end effector moved {moved:.3f} m along x under 1 s at 0.1 m/s")
        action = "/gripper_controller/gripper_cmd/_action"
        goal_id = UUID(uuid=list(range(16)))
        accepted = call(
            dp,
            f"{action}/send_goal",
            SendGoalRequest(CLIENT, 1, goal_id, GripperGoal(GripperCommand(position=0.0, max_effort=20.0))),
            SendGoalResponse,
            1,
        )
        if not accepted.accepted:
            fail("the gripper refused its goal")
        time.sleep(0.1)
        ended = call(dp, f"{action}/get_result", GetResultRequest(CLIENT, 2, goal_id), GetResultResponse, 2)
        result = ended.result
        if ended.status != SUCCEEDED or result.stalled or not result.reached_goal:
            fail(f"closing on nothing: status {ended.status}, result {result}")
        print(
            f"peer_dds.py: ok: rt/tf and rt/joint_states read by Cyclone DDS; 1 s of twists at 0.1 m/s "
            f"moved the end effector {moved:.3f} m; the gripper's action closed it in rmw_cyclonedds_cpp's "
            f"framing (status {ended.status}, position {result.position} m, not stalled)"
        )
        node.terminate()
        out, _ = node.communicate(timeout=10)
        print(out.strip())
        goalfilter_calls_cyclone(dp, binary, config)
    finally:
        if node.poll() is None:
            node.terminate()
            node.communicate(timeout=10)
        os.unlink(config)


main()
