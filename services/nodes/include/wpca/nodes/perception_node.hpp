#pragma once
// Perception as a DDS service (DESIGN.md §3): depth frames in, the WP set
// perception::perceive finds in each out on wpca/wp_sets. No DDS type (and
// no PCL type) appears here.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "wpca/core/expected.hpp"
#include "wpca/nodes/node_options.hpp"
#include "wpca/perception/perception.hpp"

namespace wpca::nodes {

struct PerceptionProgress {
  std::uint64_t seq = 0;
  std::size_t planes = 0, lines = 0, points = 0;
  bool world_frame = false;
  std::string rejected;  // non-empty: the frame was refused, and why
};

class PerceptionNode {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<PerceptionNode>> start(const NodeOptions& options, const perception::PerceptionConfig& config = {},
                                                                       std::function<void(const PerceptionProgress&)> on_frame = {});
  ~PerceptionNode();
  PerceptionNode(const PerceptionNode&) = delete;
  PerceptionNode& operator=(const PerceptionNode&) = delete;

  struct Impl;

 private:
  explicit PerceptionNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace wpca::nodes
