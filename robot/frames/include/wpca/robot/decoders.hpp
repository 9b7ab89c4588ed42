#pragma once
// Depth encodings of public data sets, decoded from the bytes of one file.
// Each checks the header before decoding and names `file` in its errors.
//   NYU Depth v2 raw:  PGM "P5 640 480 65535" whose samples are LITTLE-endian
//                      Kinect disparity d: depth_m = 351.3 / (1092.5 - d), d >= 2047 invalid.
//   SUN RGB-D:         16-bit PNG, bits rotated: mm = ((v >> 3) | (v << 13)) & 0xFFFF.
//   16-bit PNG / TIFF: depth_m = value * metres_per_unit (0: no depth).
//   PCD (PCL):         an organized (or not) cloud of camera-frame points.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "wpca/core/expected.hpp"

namespace wpca::robot {

// A decoded depth image; NaN where there is no depth.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;  // row-major, width * height
};

// NYU's constants (NYU Depth v2 toolbox, Open3D's CreateRGBDImageFromNYUFormat).
inline constexpr double kNyuDisparityA = 351.3;
inline constexpr double kNyuDisparityB = 1092.5;
inline constexpr int kNyuInvalidDisparity = 2047;

[[nodiscard]] Expected<DepthImage> decode_nyu_pgm(std::string_view bytes, const std::string& file);
[[nodiscard]] Expected<DepthImage> decode_sun_png(std::string_view bytes, const std::string& file);
// A 16-bit single-channel PNG or TIFF.
[[nodiscard]] Expected<DepthImage> decode_depth_image(std::string_view bytes, double metres_per_unit, const std::string& file);
// Any 8-bit colour image OpenCV reads (PNG, JPEG, PPM, TIFF) of width x height, as RGB bytes.
[[nodiscard]] Expected<std::vector<std::uint8_t>> decode_rgb_image(std::string_view bytes, int width, int height, const std::string& file);

struct PointCloudImage {
  int width = 0;
  int height = 0;                          // 1: unorganized
  std::vector<Eigen::Vector3f> points;     // camera frame, NaN where invalid
  std::vector<std::uint8_t> rgb;           // 3 bytes per point when the PCD has rgb/rgba; else empty
};
// Reads a PCD with PCL (ASCII, binary, binary_compressed).
[[nodiscard]] Expected<PointCloudImage> read_pcd(const std::string& path);

}  // namespace wpca::robot
