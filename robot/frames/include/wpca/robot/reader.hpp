#pragma once
// Streaming reader of the depth recordings a user already has (issue 9 §1):
//   a folder with frames.json      WPCA recording (docs/frames-json.md), depth in mm
//   a folder with depth.txt        TUM RGB-D: rgb.txt, groundtruth.txt and
//                                  accelerometer.txt associated by nearest timestamp (<= 20 ms)
//   a plain folder of depth images 16-bit PNG/TIFF (or PCD) sorted by name (numerically
//                                  when the names are numbers), in it or in depth/;
//                                  optional pose.txt (camera-to-world per frame) and
//                                  color/ or rgb/ with matching names; needs --depth-scale
//   one file                       .pcd (PCL), .pgm (NYU raw), .png/.tif/.tiff (16-bit depth,
//                                  or SUN RGB-D with DepthEncoding::Sun)
// Frames are decoded one at a time in next(): memory does not grow with the
// number of frames. Every default the reader assumed is in notes().
//
//   auto reader = RecordingReader::open("iclnuim", {.camera = icl, .depth_scale_m_per_unit = 1 / 5000.0});
//   if (!reader) return reader.error();
//   for (const auto& n : reader->notes()) std::cerr << n << "\n";
//   while (true) {
//     auto f = reader->next();
//     if (!f) return f.error();  // a bad file, named
//     if (!*f) break;            // done
//     use(**f);
//   }

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "wpca/core/expected.hpp"
#include "wpca/robot/camera_file.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::robot {

// Which frames of a recording: first, first + stride, ... (at most count).
struct FrameRange {
  std::size_t first = 0;
  std::size_t count = std::numeric_limits<std::size_t>::max();  // all
  std::size_t stride = 1;                                        // 0 is an error
};

// How a 16-bit depth image encodes depth. Auto: by the file (.pgm: NYU, else PNG/TIFF units).
enum class DepthEncoding { Auto, Png, Sun, Nyu };
[[nodiscard]] std::optional<DepthEncoding> parse_depth_encoding(const std::string& name);  // auto|png|sun|nyu

struct ReadOptions {
  std::optional<CameraSetup> camera;                   // replaces the format's (or the default) camera
  std::optional<double> depth_scale_m_per_unit;        // metres per depth unit (PNG/TIFF)
  std::optional<Eigen::Isometry3d> mount;              // robot_T_camera of every frame
  std::optional<std::pair<double, double>> range_m;    // the camera's rated range
  FrameRange range;
  DepthEncoding encoding = DepthEncoding::Auto;
  bool register_to_rgb = true;  // depth in a separate IR camera (CameraSetup rgb + rgb_T_depth): into the RGB camera
};

// The plausible median depth of a first frame: [kMinPlausibleDepth_m, 3 x max range].
inline constexpr double kMinPlausibleDepth_m = 0.1;

// A recording format the reader opens (the table in reader.cpp, tried in
// order: WPCA frames.json, TUM RGB-D, a folder of depth images, one file).
// Its traits are what the rest of the reader asks of it.
struct RecordingFormat {
  const char* name;                 // "wpca", "tum", "folder", "file"
  const char* kind;                 // as describe() prints it: "WPCA", "TUM RGB-D", ...
  bool self_describing;             // its files fix the depth unit; their PNG headers are checked against the camera
  bool camera_per_frame;            // every frame names its camera (and its size)
  bool poses_of_robot;              // true poses are world_T_robot; else the camera's (a mount moves them to the robot)
  bool check_first_depth;           // the first frame's median depth is checked against the fixed scale
  const char* depth_error_field;    // a frame's depth error is "<where><field>: ..."; nullptr: the file's own error
  const char* rgb_error_field;      // the same for its colour image
};
[[nodiscard]] std::vector<RecordingFormat> recording_formats();

class RecordingReader {
 public:
  [[nodiscard]] static Expected<RecordingReader> open(const std::string& path, const ReadOptions& options = {});

  // The next selected frame; std::nullopt after the last; an Error naming the
  // file when a frame cannot be read (the reader stays at that frame).
  [[nodiscard]] Expected<std::optional<DepthFrame>> next();
  [[nodiscard]] std::size_t size() const { return selected_.size(); }  // frames selected by the range
  [[nodiscard]] std::size_t total() const { return items_.size(); }    // frames in the recording
  [[nodiscard]] std::size_t position() const { return position_; }     // frames given so far
  // The recording index (0-based, before the range) of the frame next() gives next.
  [[nodiscard]] std::size_t next_index() const { return position_ < selected_.size() ? selected_[position_] : total(); }
  // One line: "recording rec (WPCA): frames 1..5 step 2, 3 of 8".
  [[nodiscard]] std::string describe() const;
  // The camera setup in use: the depth camera (size resolved from the first
  // frame), a separate RGB camera and its extrinsics, the source. When depth is
  // registered, frames carry camera().rgb (frame_camera() says which).
  [[nodiscard]] const CameraSetup& camera() const { return camera_; }
  [[nodiscard]] const CameraIntrinsics& frame_camera() const { return output_camera_.depth; }
  // Every default assumed ("camera: TUM default 525/525/319.5/239.5 (pass --camera or --intrinsics to change)").
  [[nodiscard]] std::vector<std::string> notes() const { return notes_; }

  [[nodiscard]] const RecordingFormat& format() const { return *format_; }

  // One frame of the recording, as listed at open (paths and per-frame metadata only).
  struct Item {
    std::string depth_path;
    std::string rgb_path;  // empty: no colour
    double timestamp_s = 0.0;
    std::optional<CameraIntrinsics> camera;  // WPCA: per frame
    Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
    std::optional<Eigen::Isometry3d> world_T_robot;
    std::optional<Eigen::Vector3d> accelerometer_camera_mps2;
    std::string where;  // how errors name the frame ("rec/frames.json: frames[3]")
  };

 private:
  RecordingReader() = default;
  [[nodiscard]] Expected<DepthFrame> decode(std::size_t index) const;

  std::string path_;
  const RecordingFormat* format_ = nullptr;  // an entry of the format table
  ReadOptions options_;
  CameraSetup camera_;        // as configured: depth camera (+ rgb, extrinsics)
  CameraSetup output_camera_; // what frames carry (depth: the frames' camera)
  bool registering_ = false;
  double scale_m_per_unit_ = 0.001;
  DepthEncoding encoding_ = DepthEncoding::Png;
  std::vector<Item> items_;
  std::vector<std::size_t> selected_;
  std::size_t position_ = 0;
  std::vector<std::string> notes_;
  std::optional<DepthFrame> first_;  // the first selected frame, decoded at open for the checks
};

// TUM's Kinect accelerometer (ax, ay, az) as a specific force in the camera
// frame (x right, y down, z forward): (-ax, -ay, az), a rotation by 180° about
// the optical axis (tests/robot/inputs_test.cpp establishes it on fr1_xyz).
[[nodiscard]] Eigen::Vector3d tum_accelerometer_to_camera(const Eigen::Vector3d& kinect_mps2);

}  // namespace wpca::robot
