#include "wpca/dds/participant.hpp"

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/rtps/attributes/PropertyPolicy.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fmt/format.h>

#include "wpca/core/paths.hpp"

namespace wpca::dds {

namespace fdds = eprosima::fastdds::dds;

namespace {
constexpr const char* kParticipantProfile = "wpca.participant";

std::string qos_file() {
  if (const char* env = std::getenv(kQosFileEnv); env && *env) return env;
  return find_beside_binaries(kQosFileBesideBinaries);
}
}  // namespace

namespace {
std::mutex g_discovery_mutex;  // guards the process-wide settings below
Discovery g_discovery;
bool g_shared_memory = true;
std::optional<Security> g_security;
}  // namespace

void set_shared_memory(bool enabled) {
  std::scoped_lock lock(g_discovery_mutex);
  g_shared_memory = enabled;
}

bool shared_memory() {
  std::scoped_lock lock(g_discovery_mutex);
  return g_shared_memory;
}

void set_security(std::optional<Security> security) {
  std::scoped_lock lock(g_discovery_mutex);
  g_security = std::move(security);
}

std::string security_member(std::string_view robot) {
  std::scoped_lock lock(g_discovery_mutex);
  if (g_security && !g_security->member.empty()) return g_security->member;
  return robot.empty() ? std::string(kClientMember) : std::string(robot);
}

std::optional<Security> current_security() {
  std::scoped_lock lock(g_discovery_mutex);
  return g_security;
}

namespace {

// The DDS Security properties of Fast DDS 2.9 (its "Security" chapter) for one member's files.
Expected<eprosima::fastrtps::rtps::PropertyPolicy> security_properties(const Security& security, const std::string& member) {
  if (!security.files) return Error{ErrorCode::Internal, "DDS Security is on but nothing resolves a member's files"};
  auto files = security.files(member);
  if (!files) return files.error();
  eprosima::fastrtps::rtps::PropertyPolicy policy;
  auto add = [&](const char* name, const std::string& value) { policy.properties().emplace_back(name, value); };
  auto uri = [](const std::string& path) { return "file://" + path; };
  add("dds.sec.auth.plugin", "builtin.PKI-DH");
  add("dds.sec.auth.builtin.PKI-DH.identity_ca", uri(files->identity_ca));
  add("dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(files->certificate));
  add("dds.sec.auth.builtin.PKI-DH.private_key", uri(files->private_key));
  add("dds.sec.auth.builtin.PKI-DH.identity_crl", uri(files->crl));
  add("dds.sec.access.plugin", "builtin.Access-Permissions");
  add("dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(files->permissions_ca));
  add("dds.sec.access.builtin.Access-Permissions.governance", uri(files->governance));
  add("dds.sec.access.builtin.Access-Permissions.permissions", uri(files->permissions));
  add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return policy;
}
}  // namespace

Expected<Discovery> parse_discovery_server(std::string_view address, Discovery::Kind kind) {
  Discovery d;
  d.kind = kind;
  std::string text(address);
  if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    const std::string port = text.substr(colon + 1);
    text = text.substr(0, colon);
    char* end = nullptr;
    const long value = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != '\0' || value < 1 || value > 65535)
      return Error{ErrorCode::Invalid, fmt::format("discovery server '{}': the port '{}' is not a number in 1..65535", address, port)};
    d.port = static_cast<int>(value);
  }
  if (text.empty()) return Error{ErrorCode::Invalid, fmt::format("discovery server '{}': no host (HOST:PORT, e.g. 127.0.0.1:11811)", address)};
  eprosima::fastrtps::rtps::Locator_t locator;
  if (!eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, text) || !eprosima::fastrtps::rtps::IPLocator::isIPv4(text))
    return Error{ErrorCode::Invalid, fmt::format("discovery server '{}': '{}' is not an IPv4 address", address, text)};
  d.host = text;
  return d;
}

void set_discovery(const Discovery& discovery) {
  std::scoped_lock lock(g_discovery_mutex);
  g_discovery = discovery;
}

Discovery discovery() {
  std::scoped_lock lock(g_discovery_mutex);
  return g_discovery;
}

Expected<std::string> check_robot_id(std::string_view robot) {
  if (robot.empty() || robot.size() > 63)
    return Error{ErrorCode::Invalid, fmt::format("robot id '{}' must have 1 to 63 characters", robot)};
  for (const char c : robot)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      return Error{ErrorCode::Invalid, fmt::format("robot id '{}': '{}' is not allowed (letters, digits, '_', '-', '.'): the id names a DDS partition", robot, c)};
  return std::string(robot);
}

std::string partition_of(std::string_view robot) { return std::string(kPartitionPrefix) + std::string(robot); }

// Remote writers and the partition each writes in, from DDS discovery: the
// SampleInfo of a sample names its writer (publication_handle), and
// Fast DDS 2.9 does not implement get_matched_publication_data.
class Participant::WriterPartitions : public fdds::DomainParticipantListener {
 public:
  void on_publisher_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    const fdds::InstanceHandle_t handle(info.info.guid());
    std::scoped_lock lock(mutex_);
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
      robots_.erase(handle);
      return;
    }
    // Exactly one partition, wpca/<robot> with no wildcard: that robot's writer.
    std::string robot;
    const auto names = info.info.m_qos.m_partition.names();
    if (names.size() == 1) {
      const std::string& n = names.front();
      const std::string prefix = kPartitionPrefix;
      if (n.size() > prefix.size() && n.compare(0, prefix.size(), prefix) == 0 && check_robot_id(n.substr(prefix.size())))
        robot = n.substr(prefix.size());
    }
    robots_[handle] = {robot, info.info.topicName().to_string()};
  }
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    std::scoped_lock lock(mutex_);
    const fdds::InstanceHandle_t handle(info.info.m_guid);
    if (info.status == Status::DISCOVERED_PARTICIPANT) {
      participants_.insert(handle);
      // A participant with DDS Security announces its identity token in its
      // SPDP data (DDS Security 1.1 §7.4.1.3: PID_IDENTITY_TOKEN, class id
      // "DDS:Auth:PKI-DH:1.0" for the builtin plugin); Fast DDS 2.9 parses it
      // into ParticipantProxyData::identity_token_ whether or not this
      // participant is secured. Empty: the remote runs without security.
      announced_[handle] = {announces_security(info.info), std::chrono::steady_clock::now()};
    } else if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
      participants_.erase(handle);
      announced_.erase(handle);
      refused_.erase(handle);
      authorized_.erase(handle);
    }
  }
#if HAVE_SECURITY
  // With DDS Security a participant is announced (SPDP) before its handshake:
  // it counts once authorised.
  void onParticipantAuthentication(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHENTICATION_STATUS;
    std::scoped_lock lock(mutex_);
    const fdds::InstanceHandle_t handle(info.guid);
    if (info.status == Status::AUTHORIZED_PARTICIPANT) {
      authorized_.insert(handle);
      refused_.erase(handle);
    } else if (info.status == Status::UNAUTHORIZED_PARTICIPANT) {
      refused_.insert(handle);  // its handshake failed (or it has no identity at all): once per GUID
    }
  }
#endif
  // The remote participants discovered and not gone that this one cannot talk
  // to because of DDS Security (issue 22 §5), by cause.
  Participant::RefusedPeers refused_peers(std::chrono::steady_clock::duration handshake_grace) const {
    std::scoped_lock lock(mutex_);
    Participant::RefusedPeers out;
    const auto now = std::chrono::steady_clock::now();
    for (const auto& handle : participants_) {
      const auto a = announced_.find(handle);
      const bool remote_secured = a != announced_.end() && a->second.secured;
      if (!secure) {
        out.secured_while_we_are_not += remote_secured;
        continue;
      }
      if (authorized_.count(handle)) continue;
      if (!remote_secured) {
        ++out.unsecured_while_we_are;
        continue;
      }
      // Refused by our side, or a handshake that got no answer (the remote
      // refused our certificate: only the side that fails a check learns it).
      if (refused_.count(handle) || (a != announced_.end() && now - a->second.at >= handshake_grace)) ++out.unauthenticated;
    }
    // Refused ones whose discovery this listener missed.
    for (const auto& handle : refused_)
      if (!participants_.count(handle)) ++out.unauthenticated;
    return out;
  }
  std::size_t participants() const {
    std::scoped_lock lock(mutex_);
    if (!secure) return participants_.size();
    std::size_t n = 0;
    for (const auto& p : participants_) n += authorized_.count(p);
    return n;
  }
  bool secure = false;  // set before the participant exists
  std::optional<std::string> robot_of(const fdds::InstanceHandle_t& writer) const {
    std::scoped_lock lock(mutex_);
    auto it = robots_.find(writer);
    if (it == robots_.end()) return std::nullopt;
    return it->second.robot;
  }
  std::vector<std::string> robots_writing(const std::string& topic) const {
    std::scoped_lock lock(mutex_);
    std::set<std::string> robots;
    for (const auto& [handle, w] : robots_)
      if (w.topic == topic && !w.robot.empty()) robots.insert(w.robot);
    return {robots.begin(), robots.end()};
  }

 private:
  mutable std::mutex mutex_;
  struct Writer {
    std::string robot;  // empty: in no robot's partition
    std::string topic;
  };
  std::map<fdds::InstanceHandle_t, Writer> robots_;
  std::set<fdds::InstanceHandle_t> participants_, authorized_, refused_;
  struct Announced {
    bool secured = false;  // its SPDP data carries a DDS Security identity token
    std::chrono::steady_clock::time_point at;
  };
  std::map<fdds::InstanceHandle_t, Announced> announced_;

  static bool announces_security(const eprosima::fastrtps::rtps::ParticipantProxyData& data) {
#if HAVE_SECURITY
    return data.identity_token_.class_id().rfind("DDS:Auth:", 0) == 0;
#else
    (void)data;
    return false;
#endif
  }
};

// One DomainParticipant per robot, identity, transport and discovery in a
// process, shared by every Participant made for them (a `wpca run`'s seven
// services): with DDS Security each participant authenticates each other
// one, and with one per service the handshakes between two robots' services
// were lost now and then (issue 11). The last Participant deletes it.
struct Participant::Core {
  fdds::DomainParticipant* participant = nullptr;
  std::unique_ptr<WriterPartitions> writers;
  std::mutex mutex;  // topics
  std::map<std::string, fdds::Topic*, std::less<>> topics;
  ~Core() {
    if (!participant) return;
    participant->delete_contained_entities();
    participant->set_listener(nullptr);
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

namespace {
std::mutex g_cores_mutex;
std::map<std::string, std::weak_ptr<Participant::Core>> g_cores;
}  // namespace

std::size_t Participant::discovered_participants() const { return core_->writers->participants(); }

Participant::RefusedPeers Participant::refused_peers(std::chrono::milliseconds handshake_grace) const {
  return core_->writers->refused_peers(handshake_grace);
}

std::string Participant::sample_robot(const fdds::SampleInfo& info) const {
  // A writer of this participant (the robot's own): its partition is ours.
  const auto guid = eprosima::fastrtps::rtps::iHandle2GUID(info.publication_handle);
  if (guid.guidPrefix == participant_->guid().guidPrefix) return robot_;
  // Discovery of a writer precedes its samples; allow the discovery thread a moment.
  for (int attempt = 0; attempt < 50; ++attempt) {
    if (auto robot = core_->writers->robot_of(info.publication_handle)) return *robot;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return {};
}

std::vector<std::string> Participant::writer_robots(const TopicSpec& topic) const { return core_->writers->robots_writing(topic.name); }

Expected<std::string> load_qos_profiles() {
  static std::mutex mutex;
  static std::optional<Expected<std::string>> loaded;
  std::scoped_lock lock(mutex);
  if (loaded) return *loaded;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  factory->load_profiles();  // before anything reads default QoS
  const std::string path = qos_file();
  if (!std::filesystem::is_regular_file(path)) {
    loaded = Error{ErrorCode::Io, fmt::format("QoS profiles '{}' not found (set {}=FILE to use another)", path, kQosFileEnv)};
  } else if (factory->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
    loaded = Error{ErrorCode::Parse, fmt::format("{}: Fast DDS could not load these QoS profiles", path)};
  } else {
    loaded = path;
  }
  return *loaded;
}

Expected<int> parse_domain_id(long long value) {
  if (value < 0 || value > kMaxDomainId)
    return Error{ErrorCode::Invalid, fmt::format("DDS domain id {} is out of range (0..{})", value, kMaxDomainId)};
  return static_cast<int>(value);
}

namespace {
// Fast DDS logs to stdout by default; its warnings (a revoked member, a
// refused handshake) would then come ahead of a command's --json output.
// Every log goes to stderr, stdout stays the command's own (issue 22 §4).
void fast_dds_logs_to_stderr() {
  static std::once_flag once;
  std::call_once(once, [] {
    auto consumer = std::make_unique<fdds::StdoutErrConsumer>();
    consumer->stderr_threshold(fdds::Log::Kind::Info);  // everything, infos included
    fdds::Log::ClearConsumers();
    fdds::Log::RegisterConsumer(std::move(consumer));
  });
}
}  // namespace

Expected<std::unique_ptr<Participant>> Participant::create(int domain_id, const std::string& name, const ParticipantOptions& options) {
  fast_dds_logs_to_stderr();
  if (auto d = parse_domain_id(domain_id); !d) return d.error();
  if (!options.robot.empty())
    if (auto r = check_robot_id(options.robot); !r) return r.error();
  if (auto qos = load_qos_profiles(); !qos) return qos.error();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) != ReturnCode_t::RETCODE_OK)
    return Error{ErrorCode::Invalid, fmt::format("QoS profile '{}' is missing from {}", kParticipantProfile, qos_file())};
  qos.name(name);
  if (!shared_memory()) {
    // UDPv4 only: no shared-memory segment, so local traffic is on the wire too.
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  }
  const std::optional<Security> security = current_security();
  std::string member;
  if (security) {
    member = security_member(options.robot);
    auto properties = security_properties(*security, member);
    if (!properties) return properties.error();
    for (const auto& property : properties->properties()) qos.properties().properties().push_back(property);
  }
  const Discovery disc = discovery();
  if (disc.kind != Discovery::Kind::Multicast) {
    namespace rtps = eprosima::fastrtps::rtps;
    rtps::Locator_t locator;
    rtps::IPLocator::setIPv4(locator, disc.host);
    locator.port = static_cast<std::uint32_t>(disc.port);
    rtps::GuidPrefix_t server_prefix;
    rtps::get_server_client_default_guidPrefix(disc.server_id, server_prefix);
    auto& builtin = qos.wire_protocol().builtin;
    if (disc.kind == Discovery::Kind::Server) {
      builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::SERVER;
      qos.wire_protocol().prefix = server_prefix;
      builtin.metatrafficUnicastLocatorList.push_back(locator);
    } else {
      builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
      rtps::RemoteServerAttributes server;
      server.guidPrefix = server_prefix;
      server.metatrafficUnicastLocatorList.push_back(locator);
      builtin.discovery_config.m_DiscoveryServers.push_back(server);
    }
  }
  std::unique_ptr<Participant> p(new Participant());  // private constructor
  p->domain_id_ = domain_id;
  p->robot_ = options.robot;
  {
    // A Discovery Server is a participant of its own; every other one is shared.
    const std::string key = fmt::format("{}|{}|{}|{}|{}|{}:{}|{}", domain_id, options.robot, member, shared_memory(), static_cast<int>(disc.kind),
                                        disc.host, disc.port, security ? security->fleet_dir : "");
    std::scoped_lock lock(g_cores_mutex);
    if (disc.kind != Discovery::Kind::Server)
      if (auto it = g_cores.find(key); it != g_cores.end()) p->core_ = it->second.lock();
    if (!p->core_) {
      auto core = std::make_shared<Core>();
      core->writers = std::make_unique<WriterPartitions>();
      core->writers->secure = security.has_value();
      // Discovery callbacks only: no data status reaches this listener.
      core->participant = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id), qos, core->writers.get(), fdds::StatusMask::none());
      if (!core->participant) {
        if (security)
          return Error{ErrorCode::Invalid,
                       fmt::format("DDS Security refused member '{}' of fleet '{}' (a certificate expired, revoked or not signed by the fleet's "
                                   "CA, or permissions that do not name it: see `wpca fleet list {}`)",
                                   member, security->fleet_dir, security->fleet_dir)};
        return Error{ErrorCode::Io, disc.kind == Discovery::Kind::Server
                                        ? fmt::format("cannot start a discovery server on {}:{} (is the port in use?)", disc.host, disc.port)
                                        : fmt::format("cannot create a DDS participant on domain {}", domain_id)};
      }
      if (disc.kind != Discovery::Kind::Server) g_cores[key] = core;
      p->core_ = std::move(core);
    }
  }
  p->participant_ = p->core_->participant;
  fdds::PublisherQos pub_qos = fdds::PUBLISHER_QOS_DEFAULT;
  fdds::SubscriberQos sub_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!options.robot.empty()) {
    pub_qos.partition().push_back(partition_of(options.robot).c_str());
    sub_qos.partition().push_back(partition_of(options.robot).c_str());
  }
  p->member_ = member;
  if (security) p->fleet_dir_ = security->fleet_dir;
  p->publisher_ = p->participant_->create_publisher(pub_qos);
  p->subscriber_ = p->participant_->create_subscriber(sub_qos);
  if (!p->publisher_ || !p->subscriber_) return Error{ErrorCode::Io, "cannot create a DDS publisher or subscriber"};
  return p;
}

Participant::~Participant() {
  if (!core_) return;
  // This Participant's writers and readers go now; the shared DomainParticipant with its topics when the last one goes.
  for (fdds::Publisher* pub : {publisher_, public_publisher_})
    if (pub) {
      pub->delete_contained_entities();
      participant_->delete_publisher(pub);
    }
  std::vector<fdds::Subscriber*> subscribers{subscriber_, public_subscriber_};
  for (const auto& [partition, sub] : partition_subscribers_) subscribers.push_back(sub);
  for (fdds::Subscriber* sub : subscribers)
    if (sub) {
      sub->delete_contained_entities();
      participant_->delete_subscriber(sub);
    }
}

Expected<fdds::Topic*> Participant::topic(const TopicSpec& spec, fdds::TypeSupport type) {
  std::scoped_lock lock(core_->mutex);
  auto& topics = core_->topics;
  if (auto it = topics.find(spec.name); it != topics.end()) return it->second;
  if (type.register_type(participant_, spec.type) != ReturnCode_t::RETCODE_OK)
    return Error{ErrorCode::Internal, fmt::format("cannot register DDS type {}", spec.type)};
  fdds::Topic* t = participant_->create_topic(spec.name, spec.type, fdds::TOPIC_QOS_DEFAULT);
  if (!t) return Error{ErrorCode::Io, fmt::format("cannot create DDS topic {}", spec.name)};
  topics.emplace(spec.name, t);
  return t;
}

Expected<fdds::DataWriter*> Participant::make_writer(const TopicSpec& spec, fdds::TypeSupport type, fdds::DataWriterListener* listener) {
  auto t = topic(spec, type);
  if (!t) return t.error();
  fdds::Publisher* publisher = publisher_;
  if (spec.scope == Scope::Public && !robot_.empty()) {
    if (!public_publisher_) public_publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    publisher = public_publisher_;
  }
  if (!publisher) return Error{ErrorCode::Io, "cannot create a DDS publisher"};
  fdds::DataWriter* w = publisher->create_datawriter_with_profile(*t, spec.profile, listener);
  if (!w && !member_.empty())
    return Error{ErrorCode::Invalid, fmt::format("access control refused member '{}' writing {} in partition '{}' (its permissions allow only its own)",
                                                 member_, spec.name, publisher == publisher_ && !robot_.empty() ? partition_of(robot_) : "")};
  if (!w) return Error{ErrorCode::Io, fmt::format("cannot create a writer of {} with QoS profile '{}'", spec.name, spec.profile)};
  return w;
}

Expected<fdds::DataReader*> Participant::make_reader(const TopicSpec& spec, fdds::TypeSupport type, fdds::DataReaderListener* listener,
                                                     const std::string& partition) {
  auto t = topic(spec, type);
  if (!t) return t.error();
  fdds::Subscriber* subscriber = subscriber_;
  if (!partition.empty() && spec.scope == Scope::Robot) {
    fdds::Subscriber*& sub = partition_subscribers_[partition];
    if (!sub) {
      fdds::SubscriberQos q = fdds::SUBSCRIBER_QOS_DEFAULT;
      q.partition().push_back(partition.c_str());
      sub = participant_->create_subscriber(q);
    }
    subscriber = sub;
  } else if (spec.scope == Scope::Public && !robot_.empty()) {
    if (!public_subscriber_) public_subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    subscriber = public_subscriber_;
  }
  if (!subscriber) return Error{ErrorCode::Io, "cannot create a DDS subscriber"};
  fdds::DataReader* r = subscriber->create_datareader_with_profile(*t, spec.profile, listener);
  if (!r && !member_.empty())
    return Error{ErrorCode::Invalid, fmt::format("access control refused member '{}' reading {}{}", member_, spec.name,
                                                 partition.empty() ? std::string() : " in partition '" + partition + "'")};
  if (!r) return Error{ErrorCode::Io, fmt::format("cannot create a reader of {} with QoS profile '{}'", spec.name, spec.profile)};
  return r;
}

namespace {
template <class Poll>
bool wait_until(Poll poll, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!poll()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}
}  // namespace

bool wait_matched(fdds::DataWriter* writer, int count, std::chrono::milliseconds timeout) {
  return wait_until([&] {
    fdds::PublicationMatchedStatus s;
    writer->get_publication_matched_status(s);
    return s.current_count >= count;
  }, timeout);
}

bool wait_matched(fdds::DataReader* reader, int count, std::chrono::milliseconds timeout) {
  return wait_until([&] {
    fdds::SubscriptionMatchedStatus s;
    reader->get_subscription_matched_status(s);
    return s.current_count >= count;
  }, timeout);
}

}  // namespace wpca::dds
