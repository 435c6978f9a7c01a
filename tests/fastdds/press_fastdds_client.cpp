// A Fast DDS 2.9 client of the press, built by the tests from idl/press.idl with fastddsgen and
// written from idl/README.md alone (topic names, QoS, request/reply, matching): it proves that
// the contract is enough for another vendor. It loads config/fastdds-loopback.xml, reads the
// ContractInfo, sends a command and waits for its CommandResult, reads PressState, sends a
// command of an unknown kind (answered, refused), uploads a valid and an invalid profile and
// gets their ProfileStatus, and finds the accepted one on ProfileList.
//
//   press_fastdds_client --xml FILE --domain N --profile FILE.json [--press ID] [--timeout S]
//   press_fastdds_client --xml FILE --check   (only loads the XML profiles: exit 0 when valid)
//
// Exit 0 when every step worked, 1 when one failed (the step is named), 2 on bad options.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <getopt.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>

#include "press.h"
#include "pressPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace
{

struct Opts {
    std::string xml, profile, press = "press-1";
    int domain = -1;
    double timeout_s = 20.0;
    bool check = false;
};

const struct option long_opts[] = {
    {"xml", required_argument, nullptr, 'x'},     {"domain", required_argument, nullptr, 'd'},
    {"profile", required_argument, nullptr, 'p'}, {"press", required_argument, nullptr, 'i'},
    {"timeout", required_argument, nullptr, 't'}, {"check", no_argument, nullptr, 'c'},
    {"help", no_argument, nullptr, 'h'},          {nullptr, 0, nullptr, 0},
};

void usage(FILE *f)
{
    std::fprintf(f, "usage: press_fastdds_client");
    for (const option *o = long_opts; o->name != nullptr; o++)
        std::fprintf(f, " [--%s%s]", o->name, o->has_arg ? " X" : "");
    std::fprintf(f, "\n");
}

int fail(const char *step, const std::string &why)
{
    std::fprintf(stderr, "FAIL [fastdds]: %s: %s\n", step, why.c_str());
    return 1;
}

bool wait_for(double timeout_s, const std::function<bool()> &done)
{
    auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (Clock::now() < end) {
        if (done())
            return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return done();
}

// QoS of idl/README.md's table.
DataReaderQos reader_qos(bool reliable, bool transient_local, int depth)
{
    DataReaderQos q = DATAREADER_QOS_DEFAULT;
    q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind =
        transient_local ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    // Fast DDS keeps 10 instances by default; the contract bounds the live ProfileStatus
    // instances of a press to PROFILE_LIST_MAX + 32 rejected ones.
    q.resource_limits().max_instances = 256;
    q.resource_limits().max_samples_per_instance = depth;
    q.resource_limits().max_samples = 256 * depth;
    q.endpoint().history_memory_policy =
        eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE; // unbounded strings
    return q;
}

DataWriterQos writer_qos(int depth)
{
    DataWriterQos q = DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = RELIABLE_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    return q;
}

struct Client {
    DomainParticipant *pp = nullptr;
    Publisher *pub = nullptr;
    Subscriber *sub = nullptr;
    Opts o;
    std::string client_id;
    uint32_t seq = 1000;

    Topic *topic(const char *name, TopicDataType *t)
    {
        TypeSupport ts(t);
        ts.register_type(pp);
        return pp->create_topic(name, ts.get_type_name(), TOPIC_QOS_DEFAULT);
    }
};

template <class T> bool take_one(DataReader *r, T &s)
{
    SampleInfo si;
    while (r->take_next_sample(&s, &si) == ReturnCode_t::RETCODE_OK)
        if (si.valid_data)
            return true;
    return false;
}

// Request/reply (idl/README.md): wait until our writer matched the runtime's reader and our
// reader matched the runtime's writer, then write; the answer carries our client_id and seq.
bool matched(DataWriter *w, DataReader *r)
{
    PublicationMatchedStatus ps;
    SubscriptionMatchedStatus ss;
    w->get_publication_matched_status(ps);
    r->get_subscription_matched_status(ss);
    return ps.current_count > 0 && ss.current_count > 0;
}

bool command(Client &c, DataWriter *w, DataReader *r, uint32_t kind, const std::string &name,
             press::CommandResult &out)
{
    press::PressCommand cmd;
    cmd.press_id(c.o.press);
    cmd.client_id(c.client_id);
    cmd.seq(++c.seq);
    cmd.kind(kind);
    cmd.name(name);
    if (!w->write(&cmd))
        return false;
    return wait_for(c.o.timeout_s, [&] {
        press::CommandResult res;
        while (take_one(r, res))
            if (res.seq() == cmd.seq() && res.client_id().to_string() == c.client_id &&
                res.press_id().to_string() == c.o.press) {
                out = res;
                return true;
            }
        return false;
    });
}

bool upload(Client &c, DataWriter *w, DataReader *r, const std::string &name,
            const std::string &text, press::ProfileStatus &out)
{
    press::ProfileUpload u;
    u.press_id(c.o.press);
    u.name(name);
    u.client_id(c.client_id);
    u.seq(++c.seq);
    u.activate(false);
    u.text(text);
    if (!w->write(&u))
        return false;
    bool got = wait_for(c.o.timeout_s, [&] {
        press::ProfileStatus st;
        while (take_one(r, st))
            if (st.seq() == u.seq() && st.client_id().to_string() == c.client_id &&
                st.name().to_string() == name) {
                out = st;
                return true;
            }
        return false;
    });
    // Done with this name: the runtime's reader may let go of the instance (idl/README.md).
    w->unregister_instance(&u, eprosima::fastrtps::rtps::c_InstanceHandle_Unknown);
    return got;
}

int run(Client &c)
{
    c.pub = c.pp->create_publisher(PUBLISHER_QOS_DEFAULT);
    c.sub = c.pp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    Topic *t_contract = c.topic("press_Contract", new press::ContractInfoPubSubType());
    Topic *t_state = c.topic("press_PressState_v2", new press::PressStatePubSubType());
    Topic *t_cmd = c.topic("press_PressCommand_v2", new press::PressCommandPubSubType());
    Topic *t_res = c.topic("press_CommandResult_v2", new press::CommandResultPubSubType());
    Topic *t_up = c.topic("press_ProfileUpload", new press::ProfileUploadPubSubType());
    Topic *t_ps = c.topic("press_ProfileStatus", new press::ProfileStatusPubSubType());
    Topic *t_pl = c.topic("press_ProfileList", new press::ProfileListPubSubType());
    if (!t_contract || !t_state || !t_cmd || !t_res || !t_up || !t_ps || !t_pl)
        return fail("topics", "create_topic failed");
    DataReader *r_contract = c.sub->create_datareader(t_contract, reader_qos(true, true, 1));
    DataReader *r_state = c.sub->create_datareader(t_state, reader_qos(false, false, 1));
    DataReader *r_res = c.sub->create_datareader(t_res, reader_qos(true, false, 16));
    DataReader *r_ps = c.sub->create_datareader(t_ps, reader_qos(true, true, 8));
    DataReader *r_pl = c.sub->create_datareader(t_pl, reader_qos(true, true, 1));
    DataWriter *w_cmd = c.pub->create_datawriter(t_cmd, writer_qos(16));
    DataWriter *w_up = c.pub->create_datawriter(t_up, writer_qos(1));
    if (!r_contract || !r_state || !r_res || !r_ps || !r_pl || !w_cmd || !w_up)
        return fail("readers and writers", "create_datareader/create_datawriter failed");

    auto t0 = Clock::now();
    press::ContractInfo ci;
    bool have_ci = wait_for(c.o.timeout_s, [&] {
        while (take_one(r_contract, ci))
            if (ci.press_id().to_string() == c.o.press)
                return true;
        return false;
    });
    if (!have_ci)
        return fail("ContractInfo", "no press_Contract sample of press '" + c.o.press +
                                        "' (discovery: see config/fastdds-loopback.xml)");
    double t_disc = std::chrono::duration<double>(Clock::now() - t0).count();
    std::printf("measured: fastdds: ContractInfo version %u after %.2f s: %s\n", ci.version(),
                t_disc, ci.topics().to_string().c_str());
    if (ci.version() != press::CONTRACT_VERSION)
        return fail("ContractInfo", "runtime speaks version " + std::to_string(ci.version()) +
                                        ", this client " + std::to_string(press::CONTRACT_VERSION));

    if (!wait_for(c.o.timeout_s, [&] { return matched(w_cmd, r_res); }))
        return fail("command matching", "PressCommand writer or CommandResult reader unmatched");
    press::CommandResult res;
    auto tc = Clock::now();
    if (!command(c, w_cmd, r_res, press::CMD_POWER_ON, "", res))
        return fail("power-on", "no CommandResult");
    double t_cmd_s = std::chrono::duration<double>(Clock::now() - tc).count();
    std::printf("measured: fastdds: power-on -> %s in %.1f ms: %s\n",
                res.accepted() ? "accepted" : "refused", 1e3 * t_cmd_s,
                res.reason().to_string().c_str());
    if (!res.accepted())
        return fail("power-on", res.reason().to_string());

    // Powering on runs a few cycles (in lockstep no cycle runs while the axis rests); homing
    // then moves the ram, so PressState flows (best effort, latest value).
    int n_state = 0;
    press::PressState st;
    auto collect = [&](int want, int axis) {
        return wait_for(c.o.timeout_s, [&] {
            press::PressState s;
            while (take_one(r_state, s))
                if (s.press_id().to_string() == c.o.press) {
                    st = s;
                    n_state++;
                }
            return n_state >= want && (axis < 0 || (int)st.axis_state() == axis);
        });
    };
    if (!collect(1, press::AXIS_STANDSTILL))
        return fail("PressState", "no sample in Standstill after power-on (" +
                                      std::to_string(n_state) + " samples)");
    if (!command(c, w_cmd, r_res, press::CMD_HOME, "", res) || !res.accepted())
        return fail("home", "no CommandResult or refused: " + res.reason().to_string());
    // Lockstep homes in a fraction of a second of wall-clock time and this reader keeps the
    // latest sample only: a few samples, cycles apart, are what a latest-value reader sees.
    int n_before = n_state;
    unsigned long long c_before = st.cycle();
    wait_for(c.o.timeout_s, [&] {
        collect(n_before + 1, -1);
        return n_state >= n_before + 3 && st.cycle() > c_before + 100;
    });
    if (n_state < n_before + 3 || st.cycle() <= c_before + 100)
        return fail("PressState",
                    std::to_string(n_state - n_before) + " samples while homing, last cycle " +
                        std::to_string(st.cycle()) + " (from " + std::to_string(c_before) + ")");
    std::printf("measured: fastdds: %d PressState samples; last: cycle %llu, ram_height_act_m "
                "%.6f, ram_speed_cmd_m_s %.6f, statusword 0x%04x, axis_state %d\n",
                n_state, (unsigned long long)st.cycle(), st.ram_height_act_m(),
                st.ram_speed_cmd_m_s(), st.statusword(), (int)st.axis_state());

    if (!command(c, w_cmd, r_res, 99u, "", res))
        return fail("unknown kind", "no CommandResult for kind 99");
    std::printf("measured: fastdds: kind 99 -> %s: %s\n", res.accepted() ? "accepted" : "refused",
                res.reason().to_string().c_str());
    if (res.accepted() ||
        res.reason().to_string().find("unknown command kind") == std::string::npos)
        return fail("unknown kind", "expected a refusal naming the unknown kind");

    std::ifstream in(c.o.profile);
    std::stringstream text;
    text << in.rdbuf();
    if (!in || text.str().empty())
        return fail("profile", "cannot read " + c.o.profile);
    if (!wait_for(c.o.timeout_s, [&] { return matched(w_up, r_ps); }))
        return fail("upload matching", "ProfileUpload writer or ProfileStatus reader unmatched");
    press::ProfileStatus ps;
    if (!upload(c, w_up, r_ps, "fastdds-soft", text.str(), ps))
        return fail("upload", "no ProfileStatus for 'fastdds-soft'");
    std::printf("measured: fastdds: upload 'fastdds-soft' -> %s (expected figures: %.1f spm, "
                "motor torque peak %.1f Nm)\n",
                ps.accepted() ? "accepted" : "rejected", ps.figures().spm(),
                ps.figures().motor_torque_peak_Nm());
    if (!ps.accepted())
        return fail("upload", ps.reasons());
    if (!upload(c, w_up, r_ps, "fastdds-bad", "{\"format_version\": 1}", ps))
        return fail("bad upload", "no ProfileStatus for 'fastdds-bad'");
    std::printf("measured: fastdds: upload 'fastdds-bad' -> %s: %s\n",
                ps.accepted() ? "accepted" : "rejected", ps.reasons().c_str());
    if (ps.accepted() || ps.reasons().empty())
        return fail("bad upload", "accepted, or rejected without a reason");

    bool listed = wait_for(c.o.timeout_s, [&] {
        press::ProfileList l;
        while (take_one(r_pl, l))
            if (l.press_id().to_string() == c.o.press)
                for (const auto &e : l.profiles())
                    if (e.name().to_string() == "fastdds-soft")
                        return true;
        return false;
    });
    if (!listed)
        return fail("ProfileList", "'fastdds-soft' not listed");
    std::printf("measured: fastdds: 'fastdds-soft' on ProfileList\n");
    return 0;
}

} // namespace

int main(int argc, char **argv)
{
    Opts o;
    int ch;
    while ((ch = getopt_long(argc, argv, "", long_opts, nullptr)) != -1) {
        switch (ch) {
        case 'x':
            o.xml = optarg;
            break;
        case 'd':
            o.domain = std::atoi(optarg);
            break;
        case 'p':
            o.profile = optarg;
            break;
        case 'i':
            o.press = optarg;
            break;
        case 't':
            o.timeout_s = std::atof(optarg);
            break;
        case 'c':
            o.check = true;
            break;
        case 'h':
            usage(stdout);
            return 0;
        default:
            usage(stderr);
            return 2;
        }
    }
    if (o.xml.empty() || (!o.check && (o.domain < 0 || o.domain > 230 || o.profile.empty()))) {
        usage(stderr);
        return 2;
    }
    DomainParticipantFactory *f = DomainParticipantFactory::get_instance();
    if (f->load_XML_profiles_file(o.xml) != ReturnCode_t::RETCODE_OK)
        return fail("XML", "Fast DDS refused " + o.xml);
    if (o.check) {
        std::printf("fastdds: %s loaded\n", o.xml.c_str());
        return 0;
    }
    Client c;
    c.o = o;
    c.client_id = "fastdds-" + std::to_string(getpid());
    c.pp = f->create_participant_with_profile(o.domain, "press_participant");
    if (c.pp == nullptr)
        return fail("participant", "create_participant_with_profile failed");
    int rc = run(c);
    c.pp->delete_contained_entities();
    f->delete_participant(c.pp);
    if (rc == 0)
        std::printf("PASS [fastdds]\n");
    return rc;
}
