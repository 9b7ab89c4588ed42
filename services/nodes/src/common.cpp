#include "common.hpp"

#include <chrono>

#include <unistd.h>

namespace wpca::nodes {

Announcer::Announcer(dds::Participant& participant, std::string robot, std::string service)
    : robot_(std::move(robot)), service_(std::move(service)) {
  auto w = participant.writer<msg::ServiceAnnouncementPubSubType>(dds::kServices);
  if (w) writer_ = *w;
  state(msg::SERVICE_STARTING);
}

Announcer::~Announcer() { state(msg::SERVICE_STOPPING); }

void Announcer::state(msg::ServiceState s, const std::string& detail) {
  if (!writer_) return;
  msg::ServiceAnnouncement a;
  a.robot(robot_);
  a.service(service_);
  a.state(s);
  a.pid(static_cast<std::uint32_t>(::getpid()));
  a.stamp_s(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  a.detail(detail.substr(0, 255));
  writer_->write(&a);
}

}  // namespace wpca::nodes
