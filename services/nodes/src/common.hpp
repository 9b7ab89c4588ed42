#pragma once
// What every node does the same way: its participant, a stop flag, the
// service announcement, and logging.

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <spdlog/spdlog.h>

#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"

namespace wpca::nodes {

// Announces a service on wpca/services (transient-local: a late joiner sees
// who is running) and marks it stopping when destroyed.
class Announcer {
 public:
  Announcer(dds::Participant& participant, std::string robot, std::string service);
  ~Announcer();
  void state(msg::ServiceState s, const std::string& detail = {});

 private:
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::string robot_, service_;
};

// Takes every valid sample of `reader`, calling `handle` for each; waits up
// to `wait` for the first. Returns false when nothing arrived.
template <class Msg, class Handle>
bool take_all(eprosima::fastdds::dds::DataReader* reader, Handle&& handle, std::chrono::milliseconds wait = std::chrono::milliseconds(100)) {
  const auto ms = wait.count();
  if (!reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1'000'000))))
    return false;
  Msg sample;
  eprosima::fastdds::dds::SampleInfo info;
  bool any = false;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;  // disposals and unregistrations
    any = true;
    handle(sample);
  }
  return any;
}

// Logs samples that arrived but could not be read (e.g. a sequence over its
// IDL bound from a foreign participant): Fast DDS drops them, we say so.
class LostSampleLogger : public eprosima::fastdds::dds::DataReaderListener {
 public:
  explicit LostSampleLogger(std::string topic) : topic_(std::move(topic)) {}
  void on_sample_lost(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleLostStatus& status) override {
    spdlog::warn("{}: rejected {} sample(s) that could not be read (malformed or over the IDL bounds)", topic_, status.total_count_change);
  }
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*, const eprosima::fastdds::dds::SampleRejectedStatus& status) override {
    spdlog::warn("{}: rejected {} sample(s) (resource limits)", topic_, status.total_count_change);
  }

 private:
  std::string topic_;
};

}  // namespace wpca::nodes
