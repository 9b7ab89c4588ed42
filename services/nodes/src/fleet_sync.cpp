// FleetSync (fleet.hpp): a robot's store kept in step with its peers across
// outages (issue 11 §3). No DDS here: FleetNode fetches, BeliefsNode adopts.
#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "wpca/nodes/beliefs_node.hpp"
#include "wpca/nodes/fleet_node.hpp"

namespace wpca::nodes {

namespace {
using Clock = std::chrono::steady_clock;
}  // namespace

const char* sync_event_name(SyncEvent::Kind kind) {
  switch (kind) {
    case SyncEvent::Kind::Fetching: return "fetching";
    case SyncEvent::Kind::Synced: return "synchronised";
    case SyncEvent::Kind::Failed: return "sync failed";
    case SyncEvent::Kind::Outage: return "outage";
    case SyncEvent::Kind::Recovered: return "recovered";
  }
  return "?";
}

struct FleetSync::Impl {
  FleetNode& fleet;
  BeliefsNode& beliefs;
  SyncOptions options;
  std::function<void(const SyncEvent&)> on_event;

  struct Peer {
    PeerSyncStatus status;
    bool alive = false;
    bool seen = false;
    int seen_comebacks = 0;                // PeerInfo::comebacks when last looked at
    bool due = true;                       // fetch at the next chance
    std::size_t synced_count = 0;          // the peer's belief count when last synced
    int synced_comebacks = 0;
    Clock::time_point last_try{};
    std::map<beliefs::BeliefId, KnownImage> images;  // its pixels as last fetched: not sent again at that revision
  };
  mutable std::mutex mutex;
  std::map<std::string, Peer> peers;
  std::atomic<bool> stop{false};
  std::condition_variable_any wake;
  std::thread worker;

  Impl(FleetNode& f, BeliefsNode& b, SyncOptions o, std::function<void(const SyncEvent&)> e)
      : fleet(f), beliefs(b), options(std::move(o)), on_event(std::move(e)) {}

  void emit(SyncEvent e) {
    if (on_event) on_event(e);
  }

  // One peer: fetch its set and adopt it in one transaction (all or nothing).
  void sync(const std::string& name) {
    emit({SyncEvent::Kind::Fetching, name, "", 0, 0, 0, 0});
    FetchOptions fetch = options.fetch;
    if (fetch.with_images) {
      std::scoped_lock lock(mutex);
      fetch.images_known = peers[name].images;
    }
    auto set = fleet.fetch(name, fetch);
    std::scoped_lock lock(mutex);
    Peer& p = peers[name];
    p.last_try = Clock::now();
    if (!set) {
      ++p.status.failures;
      p.status.in_sync = false;
      p.due = true;  // retried after options.retry
      emit({SyncEvent::Kind::Failed, name, set.error().message + fmt::format(" (retrying in {:.0f} s)", options.retry.count() / 1000.0), 0, 0, 0, 0});
      return;
    }
    // Fetched without images (SyncOptions::fetch.with_images false): the
    // IMAGE2 beliefs withheld are counted as skipped (issue 22 §1). With
    // images (the default), the pixels are kept for the next fetch.
    const std::size_t withheld = set->images_withheld;
    for (const auto& b : set->beliefs)
      if (b.type == beliefs::BeliefType::Image2 && !b.image.empty())
        if (auto& known = p.images[b.id]; known.revision != b.revision || !known.rgb || *known.rgb != b.image)
          known = {b.revision, std::make_shared<const std::vector<std::uint8_t>>(b.image)};
    beliefs::Adoption how;
    how.source_robot = name;
    how.transform_sigma_m = options.sigma_m;
    how.transform_sigma_rad = options.sigma_rad;
    auto report = beliefs.adopt(set->beliefs, how);
    if (!report) {
      ++p.status.failures;
      p.status.in_sync = false;
      p.due = true;
      emit({SyncEvent::Kind::Failed, name, "adoption: " + report.error().message, 0, 0, 0, 0});
      return;
    }
    ++p.status.syncs;
    p.status.added += report->added;
    p.status.merged += report->merged;
    p.status.images_received += set->images_received;
    p.status.images_reused += set->images_reused;
    p.status.in_sync = true;
    p.due = false;
    std::string images;
    if (withheld) images += fmt::format(", {} image(s) not fetched", withheld);
    if (set->images_received) images += fmt::format(", {} image(s) fetched", set->images_received);
    if (set->images_reused) images += fmt::format(", {} image(s) held from before", set->images_reused);
    SyncEvent done{SyncEvent::Kind::Synced, name,
                   fmt::format("{} belief(s) in {} chunk(s), {:.2f} s, {} byte(s){}", set->beliefs.size() + withheld, set->chunks, set->seconds,
                               set->bytes, images),
                   report->received + withheld, report->added, report->merged, report->skipped.size() + withheld};
    done.images_received = set->images_received;
    done.images_reused = set->images_reused;
    done.bytes = set->bytes;
    emit(done);
  }

  void run() {
    auto last_periodic = Clock::now();
    while (!stop) {
      std::vector<std::string> todo;
      const bool periodic = Clock::now() - last_periodic >= options.period;
      if (periodic) last_periodic = Clock::now();
      {
        std::scoped_lock lock(mutex);
        for (const PeerInfo& info : fleet.peers()) {
          Peer& p = peers[info.robot];
          p.status.peer = info.robot;
          if (!p.seen) p.seen = true, p.seen_comebacks = info.comebacks;
          // Gone, or gone and back while this loop was blocked in a fetch
          // (it counts a comeback): the fleet layer's figures, so both logs agree.
          const bool missed = info.alive && info.comebacks != p.seen_comebacks;
          if (p.alive && (!info.alive || missed)) {
            p.alive = false;
            ++p.status.outages;
            p.status.in_sync = false;
            emit({SyncEvent::Kind::Outage, info.robot, fmt::format("silent for {:.1f} s", info.gone_silent_s), 0, 0, 0, 0});
          }
          if (!p.alive && info.alive) {
            if (p.status.outages > 0)
              emit({SyncEvent::Kind::Recovered, info.robot, fmt::format("back after {:.1f} s; resynchronising", info.last_outage_s), 0, 0, 0, 0});
            p.alive = true;
            p.due = true;
          }
          p.seen_comebacks = info.comebacks;
          if (!p.alive || !info.state.world_frame_known) continue;
          // A comeback (a restart, whose store may number its revisions anew): its images are fetched again.
          if (info.comebacks != p.synced_comebacks) p.images.clear();
          // A comeback or a change in what it knows: fetch again.
          if (info.comebacks != p.synced_comebacks || info.state.belief_count != p.synced_count || periodic) p.due = true;
          if (p.due && (p.status.failures == 0 || Clock::now() - p.last_try >= options.retry)) {
            p.synced_comebacks = info.comebacks;
            p.synced_count = info.state.belief_count;
            todo.push_back(info.robot);
          }
        }
      }
      for (const auto& name : todo) {
        if (stop) break;
        sync(name);
      }
      std::mutex m;
      std::unique_lock lock(m);
      wake.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop.load(); });
    }
  }
};

Expected<std::unique_ptr<FleetSync>> FleetSync::start(FleetNode& fleet, BeliefsNode& beliefs, const SyncOptions& options,
                                                      std::function<void(const SyncEvent&)> on_event) {
  auto impl = std::make_unique<Impl>(fleet, beliefs, options, std::move(on_event));
  Impl* raw = impl.get();
  raw->worker = std::thread([raw] { raw->run(); });
  return std::unique_ptr<FleetSync>(new FleetSync(std::move(impl)));  // private constructor
}

FleetSync::FleetSync(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

FleetSync::~FleetSync() {
  impl_->stop = true;
  impl_->wake.notify_all();
  if (impl_->worker.joinable()) impl_->worker.join();
}

std::vector<PeerSyncStatus> FleetSync::status() const {
  std::scoped_lock lock(impl_->mutex);
  std::vector<PeerSyncStatus> out;
  for (const auto& [name, p] : impl_->peers) out.push_back(p.status);
  return out;
}

}  // namespace wpca::nodes
