#include "wpca/beliefs/belief.hpp"

#include <array>
#include <cmath>

namespace wpca::beliefs {

namespace {
// The order of BeliefType (and of wpca::msg::BeliefType in idl/wpca.idl).
constexpr std::array<const char*, kBeliefTypeCount> kTypeNames{
    "POSE", "VECTOR", "ACTION", "FACT", "IMAGE2", "PLANE", "LINE", "POINT", "PLANE_PAIR", "CORNER", "CUBE", "WORLD_FRAME", "CYLINDER"};
}  // namespace

const char* type_name(BeliefType type) {
  const auto i = static_cast<std::size_t>(type);
  return i < kTypeNames.size() ? kTypeNames[i] : "UNKNOWN";
}

std::optional<BeliefType> parse_type(std::string_view name) {
  for (std::size_t i = 0; i < kTypeNames.size(); ++i)
    if (name == kTypeNames[i]) return static_cast<BeliefType>(i);
  return std::nullopt;
}

const char* corner_kind_name(CornerKind kind) {
  switch (kind) {
    case CornerKind::Concave: return "concave";
    case CornerKind::Convex: return "convex";
    case CornerKind::Unknown: break;
  }
  return "unknown";
}

Eigen::Vector3d vec3(const Belief& b, std::size_t at) {
  if (b.value.size() < at + 3) return Eigen::Vector3d::Constant(std::nan(""));
  return {b.value[at], b.value[at + 1], b.value[at + 2]};
}

Eigen::Isometry3d pose(const Belief& b) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  if (b.value.size() < 16) return out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.matrix()(r, c) = b.value[static_cast<std::size_t>(r * 4 + c)];
  return out;
}

std::vector<double> pose_value(const Eigen::Isometry3d& pose) {
  std::vector<double> v(16);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v[static_cast<std::size_t>(r * 4 + c)] = pose.matrix()(r, c);
  return v;
}

}  // namespace wpca::beliefs
