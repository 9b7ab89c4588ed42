#include "common.hpp"

#include <chrono>

#include <fmt/format.h>

#include <unistd.h>

namespace wpca::nodes {

Announcer::Announcer(dds::Participant& participant, std::string robot, std::string service)
    : robot_(std::move(robot)), service_(std::move(service)) {
  auto w = participant.writer<msg::ServiceAnnouncementPubSubType>(dds::kServices);
  if (w) writer_ = *w;
  state(msg::SERVICE_STARTING);
  heartbeat_ = std::thread([this] {
    while (!stop_) {
      for (int i = 0; i < 10 && !stop_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (!stop_) publish();
    }
  });
}

Announcer::~Announcer() {
  stop_ = true;
  if (heartbeat_.joinable()) heartbeat_.join();
  state(msg::SERVICE_STOPPING);
}

void Announcer::state(msg::ServiceState s, const std::string& detail) {
  {
    std::scoped_lock lock(mutex_);
    state_ = s;
    detail_ = detail.substr(0, 255);
  }
  publish();
}

void Announcer::publish() {
  if (!writer_) return;
  msg::ServiceAnnouncement a;
  a.robot(robot_);
  a.service(service_);
  {
    std::scoped_lock lock(mutex_);
    a.state(state_);
    a.detail(detail_);
  }
  a.pid(static_cast<std::uint32_t>(::getpid()));
  a.stamp_s(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  writer_->write(&a);
}

ServiceWatch::ServiceWatch(dds::Participant& participant, std::string robot, std::chrono::milliseconds timeout)
    : robot_(std::move(robot)), timeout_(timeout) {
  auto r = participant.reader<msg::ServiceAnnouncementPubSubType>(dds::kServices);
  if (r) reader_ = *r;
}

void ServiceWatch::poll() {
  if (!reader_) return;
  take_all<msg::ServiceAnnouncement>(reader_, [&](const msg::ServiceAnnouncement& a) {
    if (a.robot().to_string() != robot_) return;
    Entry& e = services_[a.service().to_string()];
    e.state = a.state();
    e.heard = std::chrono::steady_clock::now();
    e.detail = a.detail().to_string();
  }, std::chrono::milliseconds(0));
}

bool ServiceWatch::seen(const std::string& service) const { return services_.count(service) > 0; }

std::string ServiceWatch::gone(const std::string& service) const {
  auto it = services_.find(service);
  if (it == services_.end()) return "it has not announced itself";
  const Entry& e = it->second;
  if (e.state == msg::SERVICE_STOPPING) return "it stopped";
  if (e.state == msg::SERVICE_FAILED) return e.detail.empty() ? std::string("it failed") : "it failed: " + e.detail;
  const auto silent = std::chrono::steady_clock::now() - e.heard;
  if (silent > timeout_) return fmt::format("silent for {:.1f} s (no heartbeat)", std::chrono::duration<double>(silent).count());
  return {};
}

}  // namespace wpca::nodes
