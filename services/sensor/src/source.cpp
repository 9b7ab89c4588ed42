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

namespace {

Expected<std::string> read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot open the file", path.string())};
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error{ErrorCode::Io, fmt::format("{}: read error", path.string())};
  return text.str();
}

std::vector<std::size_t> select(std::size_t total, const FrameRange& range) {
  std::vector<std::size_t> out;
  for (std::size_t i = range.first; i < total && out.size() < range.count; i += range.stride) out.push_back(i);
  return out;
}

}  // namespace

// ---- RecordingSource ----

Expected<std::unique_ptr<RecordingSource>> RecordingSource::open(const RecordingSpec& spec) {
  if (spec.range.stride == 0) return Error{ErrorCode::Invalid, fmt::format("{}: the frame stride must be at least 1", spec.folder)};
  std::unique_ptr<RecordingSource> source(new RecordingSource());
  source->folder_ = spec.folder;
  std::error_code ec;
  const fs::path folder(spec.folder);
  if (!fs::is_directory(folder, ec)) return Error{ErrorCode::Io, fmt::format("{}: not a folder", spec.folder)};
  const fs::path index = folder / "frames.json";
  if (fs::exists(index, ec)) {
    auto text = read_file(index);
    if (!text) return text.error();
    auto entries = robot::parse_frames_json(*text, index.string());
    if (!entries) return entries.error();
    source->entries_ = std::move(*entries);
    source->total_ = source->entries_.size();
  } else {
    // TUM RGB-D (or a folder read_recording rejects, with its message).
    auto frames = robot::read_recording(spec.folder);
    if (!frames) return frames.error();
    source->total_ = frames->size();
    source->indices_ = select(source->total_, spec.range);
    for (std::size_t i : source->indices_) source->frames_.push_back(std::move((*frames)[i]));
    return source;
  }
  source->indices_ = select(source->total_, spec.range);
  return source;
}

Expected<std::optional<robot::DepthFrame>> RecordingSource::next() {
  if (position_ >= indices_.size()) return std::optional<robot::DepthFrame>{};
  if (!frames_.empty()) return std::optional<robot::DepthFrame>(std::move(frames_[position_++]));
  const std::size_t i = indices_[position_];
  const robot::RecordingEntry& e = entries_[i];
  const fs::path folder(folder_);
  const std::string index = (folder / "frames.json").string();
  robot::DepthFrame f;
  f.camera = e.camera;
  auto bytes = read_file(folder / e.depth_path);
  if (!bytes) return Error{bytes.error().code, fmt::format("{}: frames[{}].depth: {}", index, i, bytes.error().message)};
  auto depth = robot::decode_depth_png(*bytes, f.camera, 0.001, (folder / e.depth_path).string());
  if (!depth) return depth.error();
  f.depth_m = std::move(*depth);
  if (!e.rgb_path.empty()) {
    auto rgb_bytes = read_file(folder / e.rgb_path);
    if (!rgb_bytes) return Error{rgb_bytes.error().code, fmt::format("{}: frames[{}].rgb: {}", index, i, rgb_bytes.error().message)};
    auto rgb = robot::decode_rgb_png(*rgb_bytes, f.camera.width, f.camera.height, (folder / e.rgb_path).string());
    if (!rgb) return rgb.error();
    f.rgb = std::move(*rgb);
  }
  f.timestamp_s = e.timestamp_s;
  f.robot_T_camera = e.robot_T_camera;
  f.has_true_pose = e.has_true_pose;
  f.world_T_robot = e.world_T_robot;
  ++position_;
  return std::optional<robot::DepthFrame>(std::move(f));
}

std::string RecordingSource::describe() const {
  std::string which;
  if (indices_.size() == total_) which = "all frames";
  else if (indices_.empty()) which = "no frames";
  else if (indices_.size() == 1) which = fmt::format("frame {}", indices_.front());
  else which = fmt::format("frames {}..{} step {}", indices_.front(), indices_.back(), indices_[1] - indices_[0]);
  return fmt::format("recording {} ({}): {}, {} of {}", folder_, entries_.empty() && total_ > 0 ? "TUM RGB-D" : "WPCA", which,
                     indices_.size(), total_);
}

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

}  // namespace wpca::sensor
