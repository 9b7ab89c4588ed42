#pragma once
// The sensor as a DDS service (DESIGN.md §3): frames from a FrameSource (a
// recording, scripted simulated poses) out on wpca/depth_frames, in lockstep
// with the belief store's acknowledgements. No DDS type appears here.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>

#include "wpca/core/expected.hpp"
#include "wpca/nodes/node_options.hpp"

namespace wpca::sensor {
class FrameSource;
}

namespace wpca::nodes {

struct SensorOptions {
  // Lockstep (DESIGN.md §3): publish frame k, wait until the belief store
  // acknowledges seq k, then publish k+1. Without an ack in `ack_timeout`
  // the frame is sent again (a restarted store or perception picks it up).
  std::chrono::milliseconds ack_timeout{5000};
  int max_resends = 60;  // then the sensor gives up with an error
  bool lockstep = true;  // false: publish every `period` without waiting
  std::chrono::milliseconds period{100};
};

struct SensorProgress {
  std::uint64_t seq = 0;
  std::size_t index = 0, total = 0;
  int resends = 0;
};

class SensorNode {
 public:
  // Frames get seq 1, 2, ... in the source's order. Frames the store has
  // already acknowledged (its last BeliefUpdate, transient-local) are skipped.
  [[nodiscard]] static Expected<std::unique_ptr<SensorNode>> start(const NodeOptions& options, std::unique_ptr<sensor::FrameSource> source,
                                                                   const SensorOptions& sensor = {},
                                                                   std::function<void(const SensorProgress&)> on_frame = {});
  ~SensorNode();
  SensorNode(const SensorNode&) = delete;
  SensorNode& operator=(const SensorNode&) = delete;
  // Blocks until every frame is acknowledged (or sent, without lockstep), the
  // source fails, or `stop` turns true. The Error says why it stopped early.
  [[nodiscard]] Expected<std::size_t> wait_done(const std::function<bool()>& stop = {});

  struct Impl;

 private:
  explicit SensorNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
