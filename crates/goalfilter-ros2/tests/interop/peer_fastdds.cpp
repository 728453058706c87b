// An independent ROS 2 peer on eProsima Fast DDS (Debian's libfastrtps-dev), the DDS that
// ROS 2's default middleware, rmw_fastrtps_cpp, is built on; nothing of goalfilter's code.
//
//     g++ -std=c++17 -O1 peer_fastdds.cpp -o peer_fastdds -lfastrtps -lfastcdr
//     unshare -rn sh -c 'ip link set lo up && ./peer_fastdds GOALFILTER_BINARY'
//
// It must run in a network namespace holding only loopback (it checks). Fast DDS is given UDP on
// 127.0.0.1 only, and peers by unicast to 127.0.0.1. It starts `goalfilter sim-node
// --transport dds` (127.0.0.1, the fastdds service mapping), reads rt/tf, publishes
// TwistStamped on rt/servo_node/delta_twist_cmds pushing the end effector along +x for a
// second, and checks in /tf that it moved. Then it calls the gripper action's send_goal and
// get_result services as rmw_fastrtps_cpp's clients do: the request's related sample identity
// names the client's reply reader, and a reply is the client's when its related sample
// identity names that reader and the request's sequence number.
//
// Then the other way round: it is the arm (rt/tf with the hand, and the gripper action served
// as rmw_fastrtps_cpp's servers serve it: the reply names the request's sample identity, its
// writer replaced by the reader the request names) and `goalfilter demo --robot ros2
// --transport dds --user udp:…` is goalfilter on it; the peer closes the gripper through the
// demo's UDP input. The bridge asks for the goal's result only once it has matched the
// send_goal reply, and reports a result reply it cannot match as a failed command after its
// timeout: so a get_result request, and a summary without a failed command 3.5 s later, say
// that goalfilter's client matched both of Fast DDS's replies.
//
// Payloads are plain CDR, written and read by the few lines of CdrIn/CdrOut below. Exits 0 on
// success, 1 with the reason.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/WriteParams.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <arpa/inet.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SampleIdentity;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

constexpr int kDomain = 9;
pid_t g_node = 0;

[[noreturn]] void fail(const std::string& why) {
    std::printf("peer_fastdds: FAILED: %s\n", why.c_str());
    if (g_node > 0) kill(g_node, SIGTERM);
    std::exit(1);
}

// A sample as bytes: the 4-byte encapsulation header and the CDR that follows.
struct Raw {
    std::vector<uint8_t> bytes;
};

// Any ROS type, under its DDS name, carried as bytes.
class RawType : public TopicDataType {
public:
    explicit RawType(const std::string& name) {
        setName(name.c_str());
        m_typeSize = 64 * 1024;
        m_isGetKeyDefined = false;
    }
    bool serialize(void* data, SerializedPayload_t* payload) override {
        auto* raw = static_cast<Raw*>(data);
        if (raw->bytes.size() > payload->max_size) return false;
        std::memcpy(payload->data, raw->bytes.data(), raw->bytes.size());
        payload->length = static_cast<uint32_t>(raw->bytes.size());
        payload->encapsulation = raw->bytes.size() > 1 && raw->bytes[1] == 1 ? CDR_LE : CDR_BE;
        return true;
    }
    bool deserialize(SerializedPayload_t* payload, void* data) override {
        static_cast<Raw*>(data)->bytes.assign(payload->data, payload->data + payload->length);
        return true;
    }
    std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
        return [data]() { return static_cast<uint32_t>(static_cast<Raw*>(data)->bytes.size()); };
    }
    void* createData() override { return new Raw(); }
    void deleteData(void* data) override { delete static_cast<Raw*>(data); }
    bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

// Little-endian plain CDR, aligned from the byte after the encapsulation header.
struct CdrOut {
    std::vector<uint8_t> b{0x00, 0x01, 0x00, 0x00};
    void align(size_t n) {
        while ((b.size() - 4) % n) b.push_back(0);
    }
    template <typename T>
    void put(T v) {
        align(sizeof(T));
        uint8_t tmp[sizeof(T)];
        std::memcpy(tmp, &v, sizeof(T));
        b.insert(b.end(), tmp, tmp + sizeof(T));
    }
    void str(const std::string& s) {
        put<uint32_t>(static_cast<uint32_t>(s.size() + 1));
        b.insert(b.end(), s.begin(), s.end());
        b.push_back(0);
    }
};

struct CdrIn {
    const std::vector<uint8_t>& b;
    size_t at = 4;
    void align(size_t n) {
        while ((at - 4) % n) at++;
    }
    template <typename T>
    T get() {
        align(sizeof(T));
        if (at + sizeof(T) > b.size()) fail("a sample shorter than its type");
        T v;
        std::memcpy(&v, &b[at], sizeof(T));
        at += sizeof(T);
        return v;
    }
    std::string str() {
        uint32_t n = get<uint32_t>();
        if (n == 0 || at + n > b.size()) fail("a bad string");
        std::string s(reinterpret_cast<const char*>(&b[at]), n - 1);
        at += n;
        return s;
    }
};

// The end effector's x in a TFMessage, if it holds world → tool0.
bool tool_x(const std::vector<uint8_t>& bytes, double* x) {
    CdrIn in{bytes};
    uint32_t n = in.get<uint32_t>();
    for (uint32_t i = 0; i < n; i++) {
        in.get<int32_t>();
        in.get<uint32_t>();
        std::string parent = in.str();
        std::string child = in.str();
        double values[7];
        for (double& v : values) v = in.get<double>();
        if (parent == "world" && child == "tool0") {
            *x = values[0];
            return true;
        }
    }
    return false;
}

struct Endpoints {
    DomainParticipant* dp;
    Publisher* pub;
    Subscriber* sub;

    Topic* topic(const std::string& name, const std::string& type) {
        if (auto* known = dynamic_cast<Topic*>(dp->lookup_topicdescription(name))) return known;
        TypeSupport ts(new RawType(type));
        ts.register_type(dp);
        Topic* t = dp->create_topic(name, type, TOPIC_QOS_DEFAULT);
        if (!t) fail("cannot create the topic " + name);
        return t;
    }
    DataWriter* writer(const std::string& name, const std::string& type) {
        DataWriterQos q = DATAWRITER_QOS_DEFAULT;
        q.reliability().kind = RELIABLE_RELIABILITY_QOS;
        q.durability().kind = VOLATILE_DURABILITY_QOS;
        q.history().kind = KEEP_LAST_HISTORY_QOS;
        q.history().depth = 10;
        DataWriter* w = pub->create_datawriter(topic(name, type), q);
        if (!w) fail("cannot create a writer on " + name);
        return w;
    }
    DataReader* reader(const std::string& name, const std::string& type) {
        DataReaderQos q = DATAREADER_QOS_DEFAULT;
        q.reliability().kind = RELIABLE_RELIABILITY_QOS;
        q.durability().kind = VOLATILE_DURABILITY_QOS;
        q.history().kind = KEEP_LAST_HISTORY_QOS;
        q.history().depth = 100;
        DataReader* r = sub->create_datareader(topic(name, type), q);
        if (!r) fail("cannot create a reader on " + name);
        return r;
    }
};

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

// One call as rmw_fastrtps_cpp's clients make it: the reply, which names our reader and our
// request's sequence number in its related sample identity.
std::vector<uint8_t> call(Endpoints& e, const std::string& service, const std::string& type,
                          const std::vector<uint8_t>& request) {
    DataWriter* w = e.writer("rq" + service + "Request", type + "_Request_");
    DataReader* r = e.reader("rr" + service + "Reply", type + "_Response_");
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    // Until the server's endpoints are matched, a volatile request is lost: resend until answered.
    while (std::chrono::steady_clock::now() < deadline) {
        Raw out{request};
        eprosima::fastrtps::rtps::WriteParams params;
        params.related_sample_identity().writer_guid() = r->guid();
        if (!w->write(&out, params)) fail("cannot write to " + service);
        SampleIdentity sent = params.sample_identity();
        for (int i = 0; i < 50; i++) {
            Raw in;
            SampleInfo info;
            while (r->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK) {
                if (!info.valid_data) continue;
                if (info.related_sample_identity.writer_guid() == r->guid() &&
                    info.related_sample_identity.sequence_number() == sent.sequence_number()) {
                    return in.bytes;
                }
            }
            sleep_ms(10);
        }
    }
    fail(service + ": no reply naming our reader and request in 10 s");
}

// A service served as rmw_fastrtps_cpp serves it.
struct Served {
    DataReader* requests;
    DataWriter* replies;
    int taken = 0;

    Served(Endpoints& e, const std::string& service, const std::string& type)
        : requests(e.reader("rq" + service + "Request", type + "_Request_")),
          replies(e.writer("rr" + service + "Reply", type + "_Response_")) {}

    // Answers every request waiting with `reply`.
    void serve(const std::vector<uint8_t>& reply) {
        Raw in;
        SampleInfo info;
        while (requests->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) continue;
            SampleIdentity id = info.sample_identity;
            if (info.related_sample_identity.writer_guid() != eprosima::fastrtps::rtps::GUID_t::unknown())
                id.writer_guid() = info.related_sample_identity.writer_guid();
            eprosima::fastrtps::rtps::WriteParams params;
            params.related_sample_identity(id);
            Raw out{reply};
            if (!replies->write(&out, params)) fail("cannot reply");
            taken++;
        }
    }
};

// Runs `argv` with its stdout into a pipe; the child's pid, the pipe's read end in `*out`.
pid_t spawn(const std::vector<std::string>& args, int* out) {
    int fds[2];
    if (pipe(fds) != 0) fail("pipe");
    pid_t pid = fork();
    if (pid == 0) {
        dup2(fds[1], 1);
        close(fds[0]);
        std::vector<char*> argv;
        for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
        argv.push_back(nullptr);
        execv(argv[0], argv.data());
        std::perror("exec");
        _exit(127);
    }
    close(fds[1]);
    *out = fds[0];
    return pid;
}

// goalfilter's bridge calls the gripper of an arm that is this peer.
void goalfilter_calls_fast_dds(Endpoints& e, const std::string& binary, const std::string& config) {
    DataWriter* tf = e.writer("rt/tf", "tf2_msgs::msg::dds_::TFMessage_");
    const std::string action = "/gripper_controller/gripper_cmd/_action";
    Served goals(e, action + "/send_goal", "control_msgs::action::dds_::GripperCommand_SendGoal");
    Served results(e, action + "/get_result", "control_msgs::action::dds_::GripperCommand_GetResult");
    CdrOut accepted;
    accepted.put<uint8_t>(1);
    accepted.put<int32_t>(0);
    accepted.put<uint32_t>(0);
    CdrOut ended;
    ended.put<int8_t>(4);
    for (double v : {0.0, 0.0}) ended.put<double>(v);
    ended.put<uint8_t>(0);
    ended.put<uint8_t>(1);
    auto hand = [&]() {
        CdrOut m;
        m.put<uint32_t>(1);
        m.put<int32_t>(0);
        m.put<uint32_t>(0);
        m.str("world");
        m.str("tool0");
        for (double v : {0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 1.0}) m.put<double>(v);
        Raw raw{m.b};
        tf->write(&raw);
    };
    int sock = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(9871);
    to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    auto say = [&](const std::string& json) {
        sendto(sock, json.data(), json.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
    };
    int out = -1;
    pid_t demo = spawn({binary, "demo", "--robot", "ros2", "--scene", "kitchen", "--config", config, "--user",
                        "udp:127.0.0.1:9871", "--condition", "teleop", "--seconds", "30", "--json"},
                       &out);
    // Open for 2 s (discovery), then closed until the result was asked for and 3.5 s more.
    auto start = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point asked{};
    for (int seq = 1;; seq++) {
        auto now = std::chrono::steady_clock::now();
        if (now - start > std::chrono::seconds(25)) fail("goalfilter never asked for the gripper goal's result");
        bool closed = now - start > std::chrono::seconds(2);
        hand();
        say("{\"seq\": " + std::to_string(seq) + ", \"linear_m_per_s\": [0, 0, 0], \"gripper\": \"" +
            (closed ? "closed" : "open") + "\"}");
        goals.serve(accepted.b);
        results.serve(ended.b);
        if (results.taken > 0 && asked == std::chrono::steady_clock::time_point{}) asked = now;
        if (asked != std::chrono::steady_clock::time_point{} && now - asked > std::chrono::milliseconds(3500)) break;
        sleep_ms(20);
    }
    for (int i = 0; i < 5; i++) {
        say("{\"quit\": true}");
        hand();
        sleep_ms(20);
    }
    std::string summary;
    char buf[4096];
    ssize_t n;
    while ((n = read(out, buf, sizeof buf)) > 0) summary.append(buf, static_cast<size_t>(n));
    int st = 0;
    waitpid(demo, &st, 0);
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) fail("demo failed: " + summary);
    if (summary.find("device_finished") == std::string::npos) fail("demo did not end on quit: " + summary);
    if (summary.find("gripper:") != std::string::npos)
        fail("goalfilter did not match Fast DDS's replies: " + summary);
    if (summary.find("\"command_failures\":0,") == std::string::npos)
        fail("goalfilter reported failed commands: " + summary);
    std::printf(
        "peer_fastdds: ok: goalfilter's bridge, as the client of a gripper served as rmw_fastrtps_cpp serves it, "
        "matched its replies (%d send_goal, %d get_result requests; no failed command 3.5 s after the result)\n",
        goals.taken, results.taken);
    close(sock);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 2) fail("usage: peer_fastdds GOALFILTER_BINARY");
    struct if_nameindex* ifs = if_nameindex();
    for (auto* i = ifs; i && i->if_index; i++) {
        if (std::string(i->if_name) != "lo")
            fail(std::string("run me in a network namespace holding only loopback (unshare -rn); found ") +
                 i->if_name);
    }
    if_freenameindex(ifs);
    const char* config = "/tmp/peer_fastdds.toml";
    std::ofstream(config) << "[ros2]\ntransport = \"dds\"\ndomain = " << kDomain
                          << "\n[ros2.dds]\ninterfaces = [\"127.0.0.1\"]\nservices = \"fastdds\"\n";
    g_node = fork();
    if (g_node == 0) {
        execl(argv[1], argv[1], "sim-node", "--scene", "kitchen", "--config", config, "--domain",
              std::to_string(kDomain).c_str(), "--seconds", "30", static_cast<char*>(nullptr));
        std::perror("exec");
        _exit(127);
    }

    DomainParticipantQos pq = PARTICIPANT_QOS_DEFAULT;
    pq.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    pq.transport().user_transports.push_back(udp);
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
    pq.wire_protocol().builtin.initialPeersList.push_back(peer);
    DomainParticipant* dp = DomainParticipantFactory::get_instance()->create_participant(kDomain, pq);
    if (!dp) fail("cannot create the participant");
    Endpoints e{dp, dp->create_publisher(PUBLISHER_QOS_DEFAULT), dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT)};

    DataReader* tf = e.reader("rt/tf", "tf2_msgs::msg::dds_::TFMessage_");
    auto newest_x = [&](double* x) {
        bool any = false;
        Raw in;
        SampleInfo info;
        while (tf->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data && tool_x(in.bytes, x)) any = true;
        }
        return any;
    };
    double start_x = 0.0;
    bool seen = false;
    for (int i = 0; i < 1000 && !seen; i++) {
        seen = newest_x(&start_x);
        sleep_ms(10);
    }
    if (!seen) fail("no rt/tf with world -> tool0 in 10 s");

    DataWriter* twists = e.writer("rt/servo_node/delta_twist_cmds", "geometry_msgs::msg::dds_::TwistStamped_");
    double x = start_x;
    for (int i = 0; i < 100; i++) {
        auto now = std::chrono::system_clock::now().time_since_epoch();
        auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
        CdrOut out;
        out.put<int32_t>(static_cast<int32_t>(ns / 1000000000));
        out.put<uint32_t>(static_cast<uint32_t>(ns % 1000000000));
        out.str("world");
        for (double v : {0.1, 0.0, 0.0, 0.0, 0.0, 0.0}) out.put<double>(v);
        Raw raw{out.b};
        twists->write(&raw);
        newest_x(&x);
        sleep_ms(10);
    }
    sleep_ms(200);
    newest_x(&x);
    double moved = x - start_x;
    if (!(moved > 0.05 && moved < 0.15))
        fail("the end effector moved " + std::to_string(moved) + " m along x under 1 s at 0.1 m/s");

    const std::string action = "/gripper_controller/gripper_cmd/_action";
    CdrOut goal;
    for (uint8_t i = 0; i < 16; i++) goal.put<uint8_t>(i);
    goal.put<double>(0.0);
    goal.put<double>(20.0);
    auto accepted = call(e, action + "/send_goal", "control_msgs::action::dds_::GripperCommand_SendGoal", goal.b);
    CdrIn a{accepted};
    if (!a.get<uint8_t>()) fail("the gripper refused its goal");
    sleep_ms(100);
    CdrOut which;
    for (uint8_t i = 0; i < 16; i++) which.put<uint8_t>(i);
    auto ended = call(e, action + "/get_result", "control_msgs::action::dds_::GripperCommand_GetResult", which.b);
    CdrIn r{ended};
    int status = r.get<int8_t>();
    double position = r.get<double>();
    r.get<double>();
    bool stalled = r.get<uint8_t>() != 0;
    bool reached = r.get<uint8_t>() != 0;
    if (status != 4 || stalled || !reached)
        fail("closing on nothing: status " + std::to_string(status) + ", stalled " +
             std::to_string(stalled) + ", reached " + std::to_string(reached));
    std::printf(
        "peer_fastdds: ok: rt/tf read by Fast DDS; 1 s of twists at 0.1 m/s moved the end effector %.3f m; "
        "the gripper's action closed it as rmw_fastrtps_cpp's clients call it (status %d, position %.3f m, "
        "not stalled)\n",
        moved, status, position);
    kill(g_node, SIGTERM);
    int st = 0;
    waitpid(g_node, &st, 0);
    g_node = 0;
    goalfilter_calls_fast_dds(e, argv[1], config);
    return 0;
}
