#pragma once
// What every node does the same way: its participant, a stop flag, the
// service announcement, and logging.

#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <memory>
#include <string>
#include <thread>

#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <spdlog/spdlog.h>

#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"

namespace wpca::nodes {

// Announces a service on wpca/services (transient-local: a late joiner sees
// who is running), repeats the announcement every second (a heartbeat: a
// service killed with -9 falls silent, and ServiceWatch notices), and marks
// it stopping when destroyed.
class Announcer {
 public:
  Announcer(dds::Participant& participant, std::string robot, std::string service);
  ~Announcer();
  void state(msg::ServiceState s, const std::string& detail = {});

 private:
  void publish();
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  std::string robot_, service_;
  std::mutex mutex_;
  msg::ServiceState state_ = msg::SERVICE_STARTING;
  std::string detail_;
  std::atomic<bool> stop_{false};
  std::thread heartbeat_;
};

// Which services of a robot are alive: running, and heard from within
// `timeout` (three missed heartbeats).
class ServiceWatch {
 public:
  ServiceWatch(dds::Participant& participant, std::string robot, std::chrono::milliseconds timeout = std::chrono::milliseconds(3000));
  // Reads what has arrived; call it while waiting.
  void poll();
  // Empty when alive; else why not ("never announced", "stopped", "silent for 4.2 s").
  [[nodiscard]] std::string gone(const std::string& service) const;
  [[nodiscard]] bool seen(const std::string& service) const;

 private:
  struct Entry {
    msg::ServiceState state = msg::SERVICE_STARTING;
    std::chrono::steady_clock::time_point heard;
    std::string detail;
  };
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::string robot_;
  std::chrono::milliseconds timeout_;
  std::map<std::string, Entry> services_;
};

// Takes every valid sample with its SampleInfo (the writer's identity) into
// `sample` (reused: a chunk's thousand bounded Beliefs are 1.5 MB, and fresh
// memory for each costs more than the transfer).
template <class Msg, class Handle>
void take_with_info(eprosima::fastdds::dds::DataReader* reader, Msg& sample, Handle&& handle) {
  eprosima::fastdds::dds::SampleInfo info;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
    if (info.valid_data) handle(sample, info);
}
template <class Msg, class Handle>
void take_with_info(eprosima::fastdds::dds::DataReader* reader, Handle&& handle) {
  Msg sample;
  take_with_info(reader, sample, std::forward<Handle>(handle));
}

// Takes every valid sample of `reader`, calling `handle` for each; waits up
// to `wait` for the first. Returns false when nothing arrived.
template <class Msg, class Handle>
bool take_all(eprosima::fastdds::dds::DataReader* reader, Handle&& handle, std::chrono::milliseconds wait = std::chrono::milliseconds(100)) {
  const auto ms = wait.count();
  if (!reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1'000'000))))
    return false;
  bool any = false;
  take_with_info<Msg>(reader, [&](const Msg& sample, const eprosima::fastdds::dds::SampleInfo&) {
    any = true;
    handle(sample);
  });  // valid samples only: disposals and unregistrations carry no data
  return any;
}

// Waits until any of several readers has data (a DDS WaitSet on their
// data-available status), so one worker serves several topics without polling.
class DataWaiter {
 public:
  void attach(eprosima::fastdds::dds::DataReader* reader) {
    auto& condition = reader->get_statuscondition();
    condition.set_enabled_statuses(eprosima::fastdds::dds::StatusMask::data_available());
    waitset_.attach_condition(condition);
  }
  void wait(std::chrono::milliseconds timeout) {
    eprosima::fastdds::dds::ConditionSeq active;
    const auto ms = timeout.count();
    waitset_.wait(active, eprosima::fastrtps::Duration_t(static_cast<int32_t>(ms / 1000), static_cast<uint32_t>((ms % 1000) * 1'000'000)));
  }

 private:
  eprosima::fastdds::dds::WaitSet waitset_;
};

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
