#pragma once
// Depth frame sources for the sensor service (DESIGN §6): one frame at a time
// from a recording folder (WPCA frames.json or TUM RGB-D) or rendered from a
// simulated world at given robot poses. Each frame carries its true pose
// (has_true_pose, world_T_robot) when the source knows it; the belief store
// uses it as odometry.
//
//   auto source = sensor::open_source(sensor::RecordingSpec{"rec", {.first = 10, .count = 5, .stride = 2}});
//   if (!source) return source.error();
//   while (true) {
//     auto frame = (*source)->next();
//     if (!frame) return frame.error();   // a bad file, named in the message
//     if (!*frame) break;                 // no more frames
//     use(**frame);
//   }

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/robot/frame.hpp"
#include "wpca/robot/reader.hpp"
#include "wpca/robot/recording.hpp"
#include "wpca/robot/sim/drive.hpp"
#include "wpca/robot/sim/kinect.hpp"
#include "wpca/robot/sim/world.hpp"

namespace wpca::sensor {

class FrameSource {
 public:
  virtual ~FrameSource();
  // The next frame; std::nullopt once all frames were given; an Error when a
  // frame cannot be read (the source stays at that frame).
  [[nodiscard]] virtual Expected<std::optional<robot::DepthFrame>> next() = 0;
  // How many frames the source gives in all, and how many it gave so far.
  [[nodiscard]] virtual std::size_t size() const = 0;
  [[nodiscard]] virtual std::size_t position() const = 0;
  // One line: what the source reads or renders ("recording rec: frames 10, 12, ... (5 of 40)").
  [[nodiscard]] virtual std::string describe() const = 0;
};

// Which frames of a recording: first, first + stride, ... (at most count).
using FrameRange = robot::FrameRange;

struct RecordingSpec {
  std::string folder;        // or one file (robot::RecordingReader reads both)
  FrameRange range;
};

struct SimSpec {
  std::string world_path;            // a .wp file
  std::string world_name;            // which world of it; empty: the first
  std::string robot_path;            // robot file whose camera_pose belief is the Kinect mount; empty: §3.4's mount
  std::vector<robot::sim::Pose2> poses;
  std::size_t random_count = 0;      // then this many random_poses(world, random_count, seed)
  std::uint64_t seed = 1;            // frame i is rendered with seed * 1000003 + i
  bool noise = true;                 // false: ideal depth (no noise, dropout or grazing loss)
  double frame_rate_hz = 30.0;       // timestamps i / rate
};

using SourceSpec = std::variant<RecordingSpec, SimSpec>;

class RecordingSource final : public FrameSource {
 public:
  // Opens the recording (robot::RecordingReader: frames are decoded one at a
  // time in next()) and checks the range.
  // `options` (camera, depth scale, mount ...): its frame range is replaced by spec.range.
  [[nodiscard]] static Expected<std::unique_ptr<RecordingSource>> open(const RecordingSpec& spec, const robot::ReadOptions& options = {});

  [[nodiscard]] Expected<std::optional<robot::DepthFrame>> next() override;
  [[nodiscard]] std::size_t size() const override { return reader_.size(); }
  [[nodiscard]] std::size_t position() const override { return reader_.position(); }
  [[nodiscard]] std::string describe() const override { return reader_.describe(); }
  [[nodiscard]] const robot::RecordingReader& reader() const { return reader_; }

 private:
  explicit RecordingSource(robot::RecordingReader reader) : reader_(std::move(reader)) {}
  robot::RecordingReader reader_;
};

class SimSource final : public FrameSource {
 public:
  // Loads the world (and the robot file's mount); errors name the file.
  [[nodiscard]] static Expected<std::unique_ptr<SimSource>> open(const SimSpec& spec);

  [[nodiscard]] Expected<std::optional<robot::DepthFrame>> next() override;
  [[nodiscard]] std::size_t size() const override { return spec_.poses.size(); }
  [[nodiscard]] std::size_t position() const override { return position_; }
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] const robot::sim::World& world() const { return *world_; }
  [[nodiscard]] const std::vector<robot::sim::Pose2>& poses() const { return spec_.poses; }  // with the random ones

 private:
  explicit SimSource(SimSpec spec) : spec_(std::move(spec)) {}
  SimSpec spec_;
  std::unique_ptr<robot::sim::World> world_;  // the simulator holds a reference: a stable address
  std::unique_ptr<robot::sim::KinectSimulator> kinect_;
  std::size_t position_ = 0;
};

[[nodiscard]] Expected<std::unique_ptr<FrameSource>> open_source(const SourceSpec& spec);

// The sensor stage of a simulated cycle, the same in process (services/embedded
// SimRig) and over DDS (the simulated sensor node): the frame the Kinect sees
// from the true pose world_T_robot in cycle `seq` of a run with `seed`
// (rendered with noise seed frame_seed(seed, seq): the same bytes on both
// paths). The frame's truth is world_T_robot; its odometry is the caller's.
[[nodiscard]] std::uint64_t frame_seed(std::uint64_t seed, std::uint64_t seq);
[[nodiscard]] robot::DepthFrame sense(const robot::sim::KinectSimulator& kinect, const Eigen::Isometry3d& world_T_robot, std::uint64_t seed,
                                      std::uint64_t seq, double stamp_s);

// "x,y,yaw_deg" (finite metres and degrees), as `wpca sim --pose` takes it.
[[nodiscard]] std::optional<robot::sim::Pose2> parse_pose(const std::string& text);
// `count` seeded poses inside the room's bounding box, 0.4 m clear of walls
// and obstacles (fewer if 100,000 tries do not find them).
[[nodiscard]] std::vector<robot::sim::Pose2> random_poses(const robot::sim::World& world, std::size_t count, std::uint64_t seed);

}  // namespace wpca::sensor
