#include "wpca/robot/decoders.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <limits>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "image_bytes.hpp"

namespace wpca::robot {

namespace detail {

bool is_png(std::string_view bytes) {
  static constexpr unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return bytes.size() >= 8 && std::memcmp(bytes.data(), signature, 8) == 0;
}

bool is_tiff(std::string_view bytes) { return bytes.size() >= 8 && (bytes.substr(0, 4) == std::string_view("II*\0", 4) || bytes.substr(0, 4) == std::string_view("MM\0*", 4)); }

Expected<PngHeader> png_header(std::string_view bytes, const std::string& file) {
  if (bytes.size() < 33 || !is_png(bytes) || bytes.substr(12, 4) != "IHDR")
    return Error{ErrorCode::Parse, fmt::format("{}: not a PNG file (no PNG signature and IHDR header)", file)};
  auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  return PngHeader{be32(16), be32(20), static_cast<unsigned char>(bytes[24]), static_cast<unsigned char>(bytes[25])};
}

cv::Mat decode_image(std::string_view bytes, int flags) {
  if (bytes.empty()) return {};
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
    return cv::imdecode(buffer, flags);
  } catch (const cv::Exception&) {
    return {};
  }
}

Expected<std::string> read_bytes(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Error{ErrorCode::Io, fmt::format("{}: no such file", path)};
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read the file", path)};
  return bytes.str();
}

}  // namespace detail

namespace {

constexpr std::uint32_t kMaxSide = 8192;  // as frames.json: a frame fits in memory several times over
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A 16-bit single-channel image, size-checked before decoding when it is a PNG.
Expected<cv::Mat> decode_16bit(std::string_view bytes, const std::string& file, const char* what) {
  if (detail::is_png(bytes)) {
    auto header = detail::png_header(bytes, file);
    if (!header) return header.error();
    if (header->bit_depth != 16 || header->colour_type != 0)
      return Error{ErrorCode::Invalid, fmt::format("{}: {} must be a 16-bit single-channel PNG, got bit depth {} and colour type {}", file, what,
                                                   header->bit_depth, header->colour_type)};
    if (header->width == 0 || header->height == 0 || header->width > kMaxSide || header->height > kMaxSide)
      return Error{ErrorCode::Invalid, fmt::format("{}: {} is {}x{}: at most {} pixels a side", file, what, header->width, header->height, kMaxSide)};
  } else if (!detail::is_tiff(bytes)) {
    return Error{ErrorCode::Parse, fmt::format("{}: not a PNG or TIFF file (no PNG or TIFF signature)", file)};
  }
  const cv::Mat image = detail::decode_image(bytes, cv::IMREAD_ANYDEPTH);
  if (image.empty()) return Error{ErrorCode::Parse, fmt::format("{}: cannot decode the {} image (corrupt or truncated)", file, what)};
  if (image.type() != CV_16UC1)
    return Error{ErrorCode::Invalid, fmt::format("{}: {} must be 16-bit single-channel, got OpenCV type {}", file, what, image.type())};
  if (static_cast<std::uint32_t>(image.cols) > kMaxSide || static_cast<std::uint32_t>(image.rows) > kMaxSide)
    return Error{ErrorCode::Invalid, fmt::format("{}: {} is {}x{}: at most {} pixels a side", file, what, image.cols, image.rows, kMaxSide)};
  return image;
}

template <typename F>
DepthImage convert(const cv::Mat& image, F&& to_metres) {
  DepthImage out;
  out.width = image.cols, out.height = image.rows;
  out.depth_m.resize(static_cast<std::size_t>(image.total()));
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      out.depth_m[static_cast<std::size_t>(v) * static_cast<std::size_t>(image.cols) + static_cast<std::size_t>(u)] = to_metres(image.at<std::uint16_t>(v, u));
  return out;
}

}  // namespace

Expected<DepthImage> decode_nyu_pgm(std::string_view bytes, const std::string& file) {
  // Netpbm header: "P5", width, height, maxval, separated by whitespace (with # comments), then one whitespace byte.
  if (bytes.size() < 2 || bytes.substr(0, 2) != "P5") return Error{ErrorCode::Parse, fmt::format("{}: not a binary PGM file (no P5 signature)", file)};
  std::size_t at = 2;
  long fields[3] = {0, 0, 0};
  for (long& f : fields) {
    while (at < bytes.size() && (std::isspace(static_cast<unsigned char>(bytes[at])) || bytes[at] == '#')) {
      if (bytes[at] == '#')
        while (at < bytes.size() && bytes[at] != '\n') ++at;
      else
        ++at;
    }
    const std::size_t begin = at;
    while (at < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[at])) && at - begin < 9) f = f * 10 + (bytes[at++] - '0');
    if (at == begin) return Error{ErrorCode::Parse, fmt::format("{}: PGM header must be \"P5 WIDTH HEIGHT MAXVAL\"", file)};
  }
  if (at >= bytes.size() || !std::isspace(static_cast<unsigned char>(bytes[at])))
    return Error{ErrorCode::Parse, fmt::format("{}: PGM header must be \"P5 WIDTH HEIGHT MAXVAL\" and one whitespace byte", file)};
  ++at;
  const long width = fields[0], height = fields[1], maxval = fields[2];
  if (width <= 0 || height <= 0 || width > static_cast<long>(kMaxSide) || height > static_cast<long>(kMaxSide))
    return Error{ErrorCode::Invalid, fmt::format("{}: PGM is {}x{}: sides must be 1 to {}", file, width, height, kMaxSide)};
  if (maxval < 256 || maxval > 65535)
    return Error{ErrorCode::Invalid, fmt::format("{}: PGM maxval is {}: NYU raw depth has 16-bit samples (maxval 256-65535)", file, maxval)};
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  if (bytes.size() - at < 2 * n)
    return Error{ErrorCode::Parse, fmt::format("{}: PGM of {}x{} needs {} bytes of samples, has {} (truncated)", file, width, height, 2 * n, bytes.size() - at)};
  DepthImage out;
  out.width = static_cast<int>(width), out.height = static_cast<int>(height);
  out.depth_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // NYU writes the samples little-endian, against the PGM standard's big-endian.
    const int d = static_cast<unsigned char>(bytes[at + 2 * i]) | (static_cast<unsigned char>(bytes[at + 2 * i + 1]) << 8);
    const double depth = kNyuDisparityA / (kNyuDisparityB - d);
    out.depth_m[i] = d >= kNyuInvalidDisparity || !(depth > 0) ? kNaN : static_cast<float>(depth);
  }
  return out;
}

Expected<DepthImage> decode_sun_png(std::string_view bytes, const std::string& file) {
  if (!detail::is_png(bytes)) return Error{ErrorCode::Parse, fmt::format("{}: not a PNG file (SUN RGB-D depth is a 16-bit PNG)", file)};
  auto image = decode_16bit(bytes, file, "SUN RGB-D depth");
  if (!image) return image.error();
  return convert(*image, [](std::uint16_t v) {
    const auto mm = static_cast<std::uint16_t>(((v >> 3) | (v << 13)) & 0xFFFF);  // rotate right by 3 bits
    return mm == 0 ? kNaN : static_cast<float>(mm * 0.001);
  });
}

Expected<DepthImage> decode_depth_image(std::string_view bytes, double metres_per_unit, const std::string& file) {
  auto image = decode_16bit(bytes, file, "depth");
  if (!image) return image.error();
  return convert(*image, [metres_per_unit](std::uint16_t v) { return v == 0 ? kNaN : static_cast<float>(v * metres_per_unit); });
}

Expected<std::vector<std::uint8_t>> decode_rgb_image(std::string_view bytes, int width, int height, const std::string& file) {
  if (detail::is_png(bytes)) {
    auto header = detail::png_header(bytes, file);
    if (!header) return header.error();
    if (header->width != static_cast<std::uint32_t>(width) || header->height != static_cast<std::uint32_t>(height))
      return Error{ErrorCode::Invalid, fmt::format("{}: colour image is {}x{}, the camera is {}x{}", file, header->width, header->height, width, height)};
  }
  const cv::Mat bgr = detail::decode_image(bytes, cv::IMREAD_COLOR);
  if (bgr.empty() || bgr.type() != CV_8UC3) return Error{ErrorCode::Parse, fmt::format("{}: cannot decode the colour image (corrupt, truncated or not an image)", file)};
  if (bgr.cols != width || bgr.rows != height)
    return Error{ErrorCode::Invalid, fmt::format("{}: colour image is {}x{}, the camera is {}x{}", file, bgr.cols, bgr.rows, width, height)};
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const auto& p = bgr.at<cv::Vec3b>(v, u);
      const auto i = (static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u)) * 3;
      rgb[i] = p[2], rgb[i + 1] = p[1], rgb[i + 2] = p[0];
    }
  return rgb;
}

}  // namespace wpca::robot
