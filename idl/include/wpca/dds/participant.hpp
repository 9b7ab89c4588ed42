#pragma once
// A DDS participant with the WPCA QoS profiles (config/wpca_qos.xml), and the
// writers and readers of the topics in topics.hpp. Includes Fast DDS headers:
// only the thin DDS adapters (services/nodes, examples, benches) include it.

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "wpca/core/expected.hpp"
#include "wpca/dds/topics.hpp"

namespace wpca::dds {

// Fast DDS accepts domain ids 0..232 with its default port mapping.
inline constexpr int kMaxDomainId = 232;

// How participants discover each other, for the whole process (issue 10):
// DDS's own multicast discovery (the default), or Fast DDS's Discovery
// Server for networks without multicast: `Client` participants register with
// the server at `address`, a `Server` participant is one (`wpca fleet serve`).
struct Discovery {
  enum class Kind { Multicast, Client, Server };
  Kind kind = Kind::Multicast;
  std::string host = "127.0.0.1";
  int port = 11811;
  int server_id = 0;  // the server's GUID prefix is Fast DDS's default for this id (as `fastdds discovery -i ID`)
};
// "HOST:PORT" or "HOST" (port 11811); the error names what is wrong.
[[nodiscard]] Expected<Discovery> parse_discovery_server(std::string_view address, Discovery::Kind kind = Discovery::Kind::Client);
// Every participant created afterwards uses it.
void set_discovery(const Discovery& discovery);
[[nodiscard]] Discovery discovery();

// Shared memory carries local traffic by default; off, every sample goes over
// UDP (network namespaces, packet captures: issue 11). For the whole process.
void set_shared_memory(bool enabled);
[[nodiscard]] bool shared_memory();

// DDS Security (issue 11), opt-in, for the whole process: authentication
// builtin.PKI-DH, access control builtin.Access-Permissions, cryptography
// builtin.AES-GCM-GMAC. The files of one fleet member (security/fleet_pki.hpp
// makes them); `files` resolves a member's, so this library needs no OpenSSL.
struct SecurityFiles {
  std::string identity_ca, certificate, private_key, crl, permissions_ca, governance, permissions;  // absolute paths
};
struct Security {
  std::string fleet_dir;  // for messages
  // The identity of every participant: empty means the participant's robot,
  // or kClientMember for participants that belong to no robot.
  std::string member;
  std::function<Expected<SecurityFiles>(const std::string& member)> files;
};
inline constexpr const char* kClientMember = "operator";  // `wpca fleet init` adds it: the tools' identity
void set_security(std::optional<Security> security);
// What set_security set last (nullopt: DDS Security off for participants created from now on).
[[nodiscard]] std::optional<Security> current_security();
// The member a participant of `robot` ("" for none) is authenticated as.
[[nodiscard]] std::string security_member(std::string_view robot);

// A robot id is the name of its partition: letters, digits, '_', '-' and '.', 1..63.
[[nodiscard]] Expected<std::string> check_robot_id(std::string_view robot);
[[nodiscard]] std::string partition_of(std::string_view robot);  // "wpca/<robot>"

struct ParticipantOptions {
  // Non-empty: the robot this participant belongs to; its Robot-scope topics
  // are written and read in the partition `wpca/<robot>`. Empty: the default
  // partition (tools and tests that stand outside every robot).
  std::string robot;
};

// Loads the profiles once per process: $WPCA_QOS, else
// <prefix>/share/wpca/wpca_qos.xml beside the binaries. Calls load_profiles()
// first: without it Fast DDS silently ignores XML profiles. Returns the file.
[[nodiscard]] Expected<std::string> load_qos_profiles();

class Participant {
 public:
  // `name` shows in discovery tools (e.g. "wpca-beliefs"; a shared one keeps its first name).
  [[nodiscard]] static Expected<std::unique_ptr<Participant>> create(int domain_id, const std::string& name,
                                                                    const ParticipantOptions& options = {});
  // Participants of one robot (or none) and one identity share a DomainParticipant
  // in a process (one DDS participant per robot, not per service).
  ~Participant();  // deletes its writers and readers; the last one the DomainParticipant (a live one at exit crashes)
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // PubSubType: the fastddsgen type support, e.g. wpca::msg::BeliefPubSubType.
  template <class PubSubType>
  [[nodiscard]] Expected<eprosima::fastdds::dds::DataWriter*> writer(const TopicSpec& topic,
                                                                    eprosima::fastdds::dds::DataWriterListener* listener = nullptr) {
    return make_writer(topic, eprosima::fastdds::dds::TypeSupport(new PubSubType()), listener);  // TypeSupport owns it
  }
  template <class PubSubType>
  [[nodiscard]] Expected<eprosima::fastdds::dds::DataReader*> reader(const TopicSpec& topic,
                                                                    eprosima::fastdds::dds::DataReaderListener* listener = nullptr) {
    return make_reader(topic, eprosima::fastdds::dds::TypeSupport(new PubSubType()), listener);
  }

  // A reader of a Robot-scope topic across the fleet: every robot's
  // partition (`wpca/*`). Check each sample with sample_robot().
  template <class PubSubType>
  [[nodiscard]] Expected<eprosima::fastdds::dds::DataReader*> fleet_reader(const TopicSpec& topic,
                                                                          eprosima::fastdds::dds::DataReaderListener* listener = nullptr) {
    return make_reader(topic, eprosima::fastdds::dds::TypeSupport(new PubSubType()), listener, kFleetPartition);
  }
  // A reader of a Robot-scope topic in one robot's partition `wpca/<robot>`
  // only (a query client asking that robot's store). Check each sample with
  // sample_robot() all the same: without DDS Security anyone may write there.
  template <class PubSubType>
  [[nodiscard]] Expected<eprosima::fastdds::dds::DataReader*> robot_reader(const TopicSpec& topic, const std::string& robot,
                                                                          eprosima::fastdds::dds::DataReaderListener* listener = nullptr) {
    if (auto r = check_robot_id(robot); !r) return r.error();
    return make_reader(topic, eprosima::fastdds::dds::TypeSupport(new PubSubType()), listener, partition_of(robot));
  }
  // The robot whose partition the sample's writer writes in (from DDS
  // discovery of that writer); empty when the writer is unknown or writes in
  // no robot's partition. The ownership rule of the fleet: a sample whose
  // robot field differs from this is dropped.
  [[nodiscard]] std::string sample_robot(const eprosima::fastdds::dds::SampleInfo& info) const;
  // The robots with a remote writer of `topic` in their partition, from DDS
  // discovery (sorted, once each): e.g. the belief stores a client could ask.
  [[nodiscard]] std::vector<std::string> writer_robots(const TopicSpec& topic) const;

  // Remote participants discovered and not gone (for a Discovery Server: its clients).
  // With DDS Security: only those whose handshake succeeded.
  [[nodiscard]] std::size_t discovered_participants() const;

  // Remote participants discovered and not gone that DDS Security keeps
  // apart from this one (issue 22 §5), by what is likely wrong. With DDS
  // Security here: `unauthenticated` ones announce DDS Security but their
  // handshake with this one failed (either side refused the other's
  // certificate), or has not succeeded `handshake_grace` after their
  // discovery (the side that refuses does not answer); `unsecured_while_we_are`
  // ones announce no DDS Security at all. Without it here:
  // `secured_while_we_are_not` ones announce DDS Security (an identity token
  // in their discovery data), so they will not talk to this one.
  struct RefusedPeers {
    std::size_t unauthenticated = 0;
    std::size_t unsecured_while_we_are = 0;
    std::size_t secured_while_we_are_not = 0;
    [[nodiscard]] bool any() const { return unauthenticated + unsecured_while_we_are + secured_while_we_are_not > 0; }
  };
  [[nodiscard]] RefusedPeers refused_peers(std::chrono::milliseconds handshake_grace = std::chrono::seconds(2)) const;

  [[nodiscard]] int domain_id() const { return domain_id_; }
  [[nodiscard]] const std::string& robot() const { return robot_; }
  // The fleet member it is authenticated as; empty without DDS Security.
  [[nodiscard]] const std::string& member() const { return member_; }
  // The fleet folder of its DDS Security files (Security::fleet_dir); empty without DDS Security.
  [[nodiscard]] const std::string& fleet_dir() const { return fleet_dir_; }
  [[nodiscard]] eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }

 private:
  Participant() = default;
  Expected<eprosima::fastdds::dds::Topic*> topic(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type);
  Expected<eprosima::fastdds::dds::DataWriter*> make_writer(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                                                            eprosima::fastdds::dds::DataWriterListener* listener);
  Expected<eprosima::fastdds::dds::DataReader*> make_reader(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                                                            eprosima::fastdds::dds::DataReaderListener* listener,
                                                            const std::string& partition = {});  // non-empty: a Robot-scope topic read there

  class WriterPartitions;  // DomainParticipantListener: remote writer GUID -> its robot partition

 public:
  struct Core;  // the DomainParticipant, shared by the Participants of one robot and identity in a process

 private:
  int domain_id_ = 0;
  std::string robot_;
  std::string member_;
  std::string fleet_dir_;
  std::shared_ptr<Core> core_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;  // core_'s
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;          // the robot's partition (or the default one)
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::Publisher* public_publisher_ = nullptr;   // the default partition: Public topics
  eprosima::fastdds::dds::Subscriber* public_subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Subscriber*> partition_subscribers_;  // wpca/* (fleet readers), wpca/<robot> (robot readers)
};

// Wait until at least `count` remote endpoints match, or the timeout passes.
[[nodiscard]] bool wait_matched(eprosima::fastdds::dds::DataWriter* writer, int count, std::chrono::milliseconds timeout);
[[nodiscard]] bool wait_matched(eprosima::fastdds::dds::DataReader* reader, int count, std::chrono::milliseconds timeout);

// Parses a --domain value (0..232); the error says the range.
[[nodiscard]] Expected<int> parse_domain_id(long long value);

}  // namespace wpca::dds
