#include "wpca/sensor/source.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <fmt/format.h>

#include "wpca/robot/pose_value.hpp"

namespace wpca::sensor {

namespace fs = std::filesystem;

FrameSource::~FrameSource() = default;

// ---- RecordingSource ----

Expected<std::unique_ptr<RecordingSource>> RecordingSource::open(const RecordingSpec& spec, const robot::ReadOptions& options) {
  robot::ReadOptions with_range = options;
  with_range.range = spec.range;
  auto reader = robot::RecordingReader::open(spec.folder, with_range);
  if (!reader) return reader.error();
  return std::unique_ptr<RecordingSource>(new RecordingSource(std::move(*reader)));
}

Expected<std::optional<robot::DepthFrame>> RecordingSource::next() { return reader_.next(); }

// ---- SimSource ----

Expected<std::unique_ptr<SimSource>> SimSource::open(const SimSpec& spec) {
  // The camera→robot transform is belief 6 (camera_pose) of the robot file.
  Eigen::Isometry3d mount = robot::kinect_mount();
  if (!spec.robot_path.empty()) {
    auto pose = robot::load_camera_pose(spec.robot_path);
    if (!pose) return pose.error();
    mount = *pose;
  }
  if (!(spec.frame_rate_hz > 0) || !std::isfinite(spec.frame_rate_hz))
    return Error{ErrorCode::Invalid, fmt::format("{}: the frame rate must be a positive number of Hz", spec.world_path)};
  auto world = robot::sim::World::load(spec.world_path, spec.world_name);
  if (!world) return world.error();
  std::unique_ptr<SimSource> source(new SimSource(spec));
  source->world_ = std::make_unique<robot::sim::World>(std::move(*world));
  if (spec.random_count > 0) {
    const auto more = random_poses(*source->world_, spec.random_count, spec.seed);
    source->spec_.poses.insert(source->spec_.poses.end(), more.begin(), more.end());
  }
  robot::sim::KinectNoise noise;
  noise.enabled = spec.noise;
  source->kinect_ = std::make_unique<robot::sim::KinectSimulator>(*source->world_, robot::CameraIntrinsics::kinect_v2(), mount, noise);
  return source;
}

Expected<std::optional<robot::DepthFrame>> SimSource::next() {
  if (position_ >= spec_.poses.size()) return std::optional<robot::DepthFrame>{};
  const std::size_t i = position_++;
  const double t = static_cast<double>(i) / spec_.frame_rate_hz;
  // The renderer sets has_true_pose and world_T_robot.
  return std::optional<robot::DepthFrame>(kinect_->render(spec_.poses[i].isometry(), spec_.seed * 1000003 + i, t));
}

std::string SimSource::describe() const {
  return fmt::format("world '{}' of {}: {} poses, seed {}{}", world_->name(), spec_.world_path, spec_.poses.size(), spec_.seed,
                     spec_.noise ? "" : ", no noise");
}

// ---- factory and helpers ----

Expected<std::unique_ptr<FrameSource>> open_source(const SourceSpec& spec) {
  if (const auto* r = std::get_if<RecordingSpec>(&spec)) {
    auto s = RecordingSource::open(*r);
    if (!s) return s.error();
    return std::unique_ptr<FrameSource>(std::move(*s));
  }
  auto s = SimSource::open(std::get<SimSpec>(spec));
  if (!s) return s.error();
  return std::unique_ptr<FrameSource>(std::move(*s));
}

std::optional<robot::sim::Pose2> parse_pose(const std::string& text) {
  std::stringstream in(text);
  robot::sim::Pose2 p;
  char c1 = 0, c2 = 0;
  double yaw_deg = 0;
  if (!(in >> p.x_m >> c1 >> p.y_m >> c2 >> yaw_deg) || c1 != ',' || c2 != ',') return std::nullopt;
  if (!(in >> std::ws).eof()) return std::nullopt;
  if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(yaw_deg)) return std::nullopt;
  p.yaw_rad = yaw_deg * M_PI / 180.0;
  return p;
}

std::vector<robot::sim::Pose2> random_poses(const robot::sim::World& world, std::size_t count, std::uint64_t seed) {
  Eigen::AlignedBox2d box;
  for (const auto& p : world.outline()) box.extend(p);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(box.min().x(), box.max().x()), y(box.min().y(), box.max().y()), yaw(-M_PI, M_PI);
  std::vector<robot::sim::Pose2> out;
  for (int tries = 0; out.size() < count && tries < 100000; ++tries) {
    robot::sim::Pose2 p{x(rng), y(rng), yaw(rng)};
    if (!world.collides({p.x_m, p.y_m}, 0.4)) out.push_back(p);
  }
  return out;
}

std::uint64_t frame_seed(std::uint64_t seed, std::uint64_t seq) { return seed * 1000003 + seq; }

robot::DepthFrame sense(const robot::sim::KinectSimulator& kinect, const Eigen::Isometry3d& world_T_robot, std::uint64_t seed, std::uint64_t seq,
                        double stamp_s) {
  return kinect.render(world_T_robot, frame_seed(seed, seq), stamp_s);  // the renderer sets has_true_pose and world_T_robot
}

}  // namespace wpca::sensor
