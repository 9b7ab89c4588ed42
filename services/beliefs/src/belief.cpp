#include "wpca/beliefs/belief.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace wpca::beliefs {

namespace {
// The order of BeliefType (and of wpca::msg::BeliefType in idl/wpca.idl).
constexpr std::array<const char*, kBeliefTypeCount> kTypeNames{
    "POSE", "VECTOR", "ACTION", "FACT", "IMAGE2", "PLANE", "LINE", "POINT", "PLANE_PAIR", "CORNER", "CUBE", "WORLD_FRAME", "CYLINDER"};
constexpr std::array<const char*, kBeliefTypeCount> kIdlTypeNames{
    "BELIEF_POSE",   "BELIEF_VECTOR",     "BELIEF_ACTION", "BELIEF_FACT", "BELIEF_IMAGE2",      "BELIEF_PLANE",   "BELIEF_LINE",
    "BELIEF_POINT",  "BELIEF_PLANE_PAIR", "BELIEF_CORNER", "BELIEF_CUBE", "BELIEF_WORLD_FRAME", "BELIEF_CYLINDER"};
}  // namespace

const char* type_name(BeliefType type) {
  const auto i = static_cast<std::size_t>(type);
  return i < kTypeNames.size() ? kTypeNames[i] : "UNKNOWN";
}

const char* idl_type_name(BeliefType type) {
  const auto i = static_cast<std::size_t>(type);
  return i < kIdlTypeNames.size() ? kIdlTypeNames[i] : "BELIEF_UNKNOWN";
}

const char* idl_frame_name(Frame frame) { return frame == Frame::World ? "FRAME_WORLD" : "FRAME_ROBOT"; }

std::optional<BeliefType> parse_type(std::string_view name) {
  for (std::size_t i = 0; i < kTypeNames.size(); ++i)
    if (name == kTypeNames[i] || name == kIdlTypeNames[i]) return static_cast<BeliefType>(i);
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

void Belief::check_type(BeliefType want) const {
  if (type != want)
    throw std::logic_error("belief " + std::to_string(id) + " is a " + type_name(type) + ", read as a " + type_name(want));
}

std::string origin_token(const Belief& b) {
  return b.source_robot + "#" + std::to_string(b.provenance.adopted() ? b.provenance.source_id : b.id);
}

std::vector<std::string> evidence_tokens(const Belief& b) {
  std::vector<std::string> out = b.contributors;
  out.push_back(origin_token(b));
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

double Belief::largest_sigma() const { return beliefs::largest_sigma(uncertainty_); }

Eigen::Isometry3d pose(const Belief& b) {
  if (b.type == BeliefType::Pose) return b.as<PoseValue>().pose;
  if (b.type == BeliefType::WorldFrame) return b.as<WorldFrameValue>().robot_T_world;
  return Eigen::Isometry3d::Identity();
}

}  // namespace wpca::beliefs
