#pragma once
// `wpca perceive PATH`: the WPs found in each frame of a recording or a depth
// file a user already has (issue 9 §1): WPCA, TUM RGB-D, a plain depth folder
// (+ pose.txt), PCD, NYU PGM, SUN PNG, with the camera from a file or flags.
//   wpca perceive tum_fr1_xyz --first 0 --count 3 --stride 2
//   wpca perceive iclnuim --intrinsics 481.2,-480,319.5,239.5 --depth-scale 0.0002
//   wpca perceive cape/depth_0.png --camera cape/calib_params.xml --depth-scale 0.001
// Exit status: 0 ok, 1 bad camera or recording (one line naming file and field), 2 usage.

#include <cstddef>
#include <limits>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace wpca::app {

// Every value `wpca perceive` takes on its command line.
struct PerceiveOptions {
  std::string path;                   // folder or file
  std::string segmenter = "organized";  // organized | ransac
  std::string subsample = "grid";       // grid | thesis | full
  std::string png_dir;                // empty: no pictures
  std::string camera_file;            // --camera .yaml/.yml/.xml/.wp
  std::string robot_file;             // --robot .wp: the depth sensor's mount
  std::string intrinsics;             // --intrinsics fx,fy,cx,cy
  std::string size;                   // --size WxH
  std::string distortion;             // --distortion k1,k2,p1,p2,k3
  std::optional<double> depth_scale_m_per_unit;  // --depth-scale
  std::string range;                  // --range MIN,MAX (metres)
  std::string mount;                  // --mount "WP pose text"
  std::string depth_format = "auto";  // auto | png | sun | nyu
  bool no_register = false;           // --no-register: keep a raw IR frame in the IR camera
  std::size_t first = 0;
  std::size_t count = std::numeric_limits<std::size_t>::max();
  std::size_t stride = 1;
  bool json = false;                  // --json: one JSON object per frame (JSON Lines) instead of text
  std::string gravity = "auto";       // auto | poses | accelerometer | mount | largest-plane
};

// Adds the `perceive` subcommand, filling `options` when parsed.
CLI::App* add_perceive_command(CLI::App& app, PerceiveOptions& options);
[[nodiscard]] int run_perceive(const PerceiveOptions& options);

}  // namespace wpca::app
