#pragma once
// `wpca perceive --json`: one JSON object per frame (JSON Lines), every
// element in the camera, robot and (with ground-truth poses) world frames.
// docs/perception-output.md documents each key and its frame.
#include <cstddef>

#include <nlohmann/json.hpp>

#include "wpca/perception/gravity.hpp"
#include "wpca/perception/labels.hpp"
#include "wpca/perception/types.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::app {

// `labels` is label_planes(set, ...) (same order as set.planes; a shorter
// vector gives null labels). Non-finite numbers are written as null.
[[nodiscard]] nlohmann::json percept_json(std::size_t index, const robot::DepthFrame& frame, const wp::WpSet& set,
                                          const std::vector<perception::PlaneLabel>& labels, const perception::Gravity& gravity);

// "ok", "empty_frame", "no_planes", "no_floor": the JSON's "status".
[[nodiscard]] const char* status_key(wp::Status s);

}  // namespace wpca::app
