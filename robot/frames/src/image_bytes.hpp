#pragma once
// Internal to wpca_robot_frames: image headers read before decoding, so that a
// lying header cannot make a decoder allocate an arbitrary image.

#include <cstdint>
#include <string>
#include <string_view>

#include <opencv2/core/mat.hpp>

#include "wpca/core/expected.hpp"

namespace wpca::robot::detail {

// The size and pixel format from a PNG's IHDR chunk.
struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0, colour_type = 0;
};
[[nodiscard]] Expected<PngHeader> png_header(std::string_view bytes, const std::string& file);
[[nodiscard]] bool is_png(std::string_view bytes);
[[nodiscard]] bool is_tiff(std::string_view bytes);
// cv::imdecode that returns an empty Mat instead of throwing.
[[nodiscard]] cv::Mat decode_image(std::string_view bytes, int flags);

}  // namespace wpca::robot::detail

namespace wpca::robot::detail {
// The whole file; "PATH: no such file" / "PATH: cannot read the file".
[[nodiscard]] Expected<std::string> read_bytes(const std::string& path);
}  // namespace wpca::robot::detail
