#pragma once
// Recordings (schema: docs/frames-json.md): a folder of 16-bit depth PNGs in millimetres, RGB PNGs and a
// frames.json with intrinsics, mount, timestamps and true poses. TUM RGB-D
// folders (depth.txt, depth/*.png in value/5000 m, groundtruth.txt) are read
// through the same call, so perception runs the same on public data sets.
//
// Every reader validates what it reads: a bad file gives an Error naming the
// file and the field (`rec/frames.json: frames[3].timestamp must be a number,
// got "x"`), never an exception or a crash.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "wpca/robot/frame.hpp"
#include "wpca/core/expected.hpp"

namespace wpca::robot {

// The `format` written into frames.json; read_recording accepts only this one.
inline constexpr const char* kRecordingFormat = "wpca-recording-1";

// Writes `frames` into `folder` (created if missing). Depth is stored in
// whole millimetres, as the Kinect v2 reports it.
[[nodiscard]] Expected<std::size_t> write_recording(const std::string& folder, const std::vector<DepthFrame>& frames);

// Reads a whole WPCA recording, TUM RGB-D folder or plain depth folder with the
// default options (RecordingReader in reader.hpp streams, with options).
[[nodiscard]] Expected<std::vector<DepthFrame>> read_recording(const std::string& folder);

// The pieces read_recording is made of, in memory (tests and fuzz targets).
// One validated frames.json entry; the image paths are relative to the folder.
struct RecordingEntry {
  CameraIntrinsics camera;
  double timestamp_s = 0.0;
  std::string depth_path, rgb_path;  // rgb_path empty: no colour
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  bool has_true_pose = false;
  Eigen::Isometry3d world_T_robot = Eigen::Isometry3d::Identity();
};
// `text` is the content of frames.json; `file` names it in errors.
[[nodiscard]] Expected<std::vector<RecordingEntry>> parse_frames_json(std::string_view text, const std::string& file);
// A 16-bit single-channel PNG of camera.width x camera.height, raw * metres_per_unit
// metres (0: no depth, NaN). The header is checked before anything is decoded.
[[nodiscard]] Expected<std::vector<float>> decode_depth_png(std::string_view bytes, const CameraIntrinsics& camera, double metres_per_unit,
                                                            const std::string& file);
// Any 8-bit PNG of width x height, as RGB bytes.
[[nodiscard]] Expected<std::vector<std::uint8_t>> decode_rgb_png(std::string_view bytes, int width, int height, const std::string& file);

// TUM RGB-D defaults for back-projecting depth (fx = fy = 525, cx = 319.5, cy = 239.5).
[[nodiscard]] CameraIntrinsics tum_intrinsics();

// TUM trajectory text: "t x y z qx qy qz qw" per line.
[[nodiscard]] std::string tum_pose_line(double t, const Eigen::Isometry3d& pose);

}  // namespace wpca::robot
