// The table of plane segmenters (perception.hpp, SegmenterEntry).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "wpca/perception/perception.hpp"

namespace wpca::perception {

namespace {

Segmentation organized(const Cloud& cloud, const PerceptionConfig& config) {
  auto found = organized_segment(cloud, config.organized);
  return {std::move(found.planes), std::move(found.cylinders)};
}

Segmentation ransac(const Cloud& cloud, const PerceptionConfig& config) { return {ransac_planes(cloud, config.ransac), {}}; }

}  // namespace

const std::vector<SegmenterEntry>& segmenters() {
  static const std::vector<SegmenterEntry> table{
      {"organized", "pixel-based regions of an organized cloud: planes and cylinders (fast, default)", organized,
       // a quarter of a region's support: the cleaning takes at most the floor's share of a wall
       [](const PerceptionConfig& c) { return c.organized.min_support / 4; }},
      {"ransac", "PCL RANSAC on the subsampled cloud, planes only (Algorithm 3, §3.7.1)", ransac,
       [](const PerceptionConfig&) { return std::size_t{50}; }},
  };
  return table;
}

const SegmenterEntry* find_segmenter(std::string_view name) {
  for (const auto& s : segmenters())
    if (s.name == name) return &s;
  return nullptr;
}

std::string segmenter_names() {
  std::vector<std::string_view> names;
  for (const auto& s : segmenters()) names.push_back(s.name);
  return fmt::format("{}", fmt::join(names, ", "));
}

}  // namespace wpca::perception
