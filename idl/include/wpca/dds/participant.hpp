#pragma once
// A DDS participant with the WPCA QoS profiles (config/wpca_qos.xml), and the
// writers and readers of the topics in topics.hpp. Includes Fast DDS headers:
// only the thin DDS adapters (services/nodes, examples, benches) include it.

#include <chrono>
#include <map>
#include <memory>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "wpca/core/expected.hpp"
#include "wpca/dds/topics.hpp"

namespace wpca::dds {

// Fast DDS accepts domain ids 0..232 with its default port mapping.
inline constexpr int kMaxDomainId = 232;

// Loads the profiles once per process: $WPCA_QOS, else
// <prefix>/share/wpca/wpca_qos.xml beside the binaries. Calls load_profiles()
// first: without it Fast DDS silently ignores XML profiles. Returns the file.
[[nodiscard]] Expected<std::string> load_qos_profiles();

class Participant {
 public:
  // `name` shows in discovery tools (e.g. "wpca-beliefs").
  [[nodiscard]] static Expected<std::unique_ptr<Participant>> create(int domain_id, const std::string& name);
  ~Participant();  // deletes every entity, then the participant (a live one at exit crashes)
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

  [[nodiscard]] int domain_id() const { return domain_id_; }
  [[nodiscard]] eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }

 private:
  Participant() = default;
  Expected<eprosima::fastdds::dds::Topic*> topic(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type);
  Expected<eprosima::fastdds::dds::DataWriter*> make_writer(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                                                            eprosima::fastdds::dds::DataWriterListener* listener);
  Expected<eprosima::fastdds::dds::DataReader*> make_reader(const TopicSpec& spec, eprosima::fastdds::dds::TypeSupport type,
                                                            eprosima::fastdds::dds::DataReaderListener* listener);

  int domain_id_ = 0;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*, std::less<>> topics_;
};

// Wait until at least `count` remote endpoints match, or the timeout passes.
[[nodiscard]] bool wait_matched(eprosima::fastdds::dds::DataWriter* writer, int count, std::chrono::milliseconds timeout);
[[nodiscard]] bool wait_matched(eprosima::fastdds::dds::DataReader* reader, int count, std::chrono::milliseconds timeout);

// Parses a --domain value (0..232); the error says the range.
[[nodiscard]] Expected<int> parse_domain_id(long long value);

}  // namespace wpca::dds
