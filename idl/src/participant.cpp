#include "wpca/dds/participant.hpp"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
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

Expected<std::unique_ptr<Participant>> Participant::create(int domain_id, const std::string& name) {
  if (auto d = parse_domain_id(domain_id); !d) return d.error();
  if (auto qos = load_qos_profiles(); !qos) return qos.error();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) != ReturnCode_t::RETCODE_OK)
    return Error{ErrorCode::Invalid, fmt::format("QoS profile '{}' is missing from {}", kParticipantProfile, qos_file())};
  qos.name(name);
  std::unique_ptr<Participant> p(new Participant());  // private constructor
  p->domain_id_ = domain_id;
  p->participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain_id), qos);
  if (!p->participant_) return Error{ErrorCode::Io, fmt::format("cannot create a DDS participant on domain {}", domain_id)};
  p->publisher_ = p->participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  p->subscriber_ = p->participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!p->publisher_ || !p->subscriber_) return Error{ErrorCode::Io, "cannot create a DDS publisher or subscriber"};
  return p;
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Expected<fdds::Topic*> Participant::topic(const TopicSpec& spec, fdds::TypeSupport type) {
  if (auto it = topics_.find(spec.name); it != topics_.end()) return it->second;
  if (type.register_type(participant_, spec.type) != ReturnCode_t::RETCODE_OK)
    return Error{ErrorCode::Internal, fmt::format("cannot register DDS type {}", spec.type)};
  fdds::Topic* t = participant_->create_topic(spec.name, spec.type, fdds::TOPIC_QOS_DEFAULT);
  if (!t) return Error{ErrorCode::Io, fmt::format("cannot create DDS topic {}", spec.name)};
  topics_.emplace(spec.name, t);
  return t;
}

Expected<fdds::DataWriter*> Participant::make_writer(const TopicSpec& spec, fdds::TypeSupport type, fdds::DataWriterListener* listener) {
  auto t = topic(spec, type);
  if (!t) return t.error();
  fdds::DataWriter* w = publisher_->create_datawriter_with_profile(*t, spec.profile, listener);
  if (!w) return Error{ErrorCode::Io, fmt::format("cannot create a writer of {} with QoS profile '{}'", spec.name, spec.profile)};
  return w;
}

Expected<fdds::DataReader*> Participant::make_reader(const TopicSpec& spec, fdds::TypeSupport type, fdds::DataReaderListener* listener) {
  auto t = topic(spec, type);
  if (!t) return t.error();
  fdds::DataReader* r = subscriber_->create_datareader_with_profile(*t, spec.profile, listener);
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
