#include "wpca/robot/recording.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "image_bytes.hpp"
#include "wpca/robot/reader.hpp"

namespace wpca::robot {

namespace fs = std::filesystem;
using detail::png_header;

namespace {

nlohmann::json pose_json(const Eigen::Isometry3d& pose) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(pose.matrix()(r, c));
  return m;
}

nlohmann::json camera_json(const CameraIntrinsics& c) {
  return {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy},
          {"distortion", {c.k1, c.k2, c.p1, c.p2, c.k3}}, {"min_range_m", c.min_range_m}, {"max_range_m", c.max_range_m}};
}

using nlohmann::json;

// A JSON value as an error message shows it: scalars as written, containers by kind.
std::string describe(const json& j) {
  switch (j.type()) {
    case json::value_t::string: {
      const auto& s = j.get_ref<const std::string&>();
      // Invalid UTF-8 is shown replaced, not thrown about.
      const auto quoted = [](const std::string& t) { return json(t).dump(-1, ' ', false, json::error_handler_t::replace); };
      return s.size() <= 40 ? quoted(s) : quoted(s.substr(0, 40)) + "...";
    }
    case json::value_t::number_float: return fmt::format("{}", j.get<double>());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::boolean:
    case json::value_t::null: return j.dump();
    case json::value_t::array: return fmt::format("an array of {}", j.size());
    case json::value_t::object: return "an object";
    default: return "an unsupported value";
  }
}

// Field checks of one JSON file: every error names the file and the field path.
struct JsonReader {
  std::string file;

  [[nodiscard]] Error bad(const std::string& field, const std::string& must, const json& got) const {
    return Error{ErrorCode::Invalid, fmt::format("{}: {} must be {}, got {}", file, field, must, describe(got))};
  }
  [[nodiscard]] Error missing(const std::string& field, const std::string& must) const {
    return Error{ErrorCode::Invalid, fmt::format("{}: {} is missing (it must be {})", file, field, must)};
  }
  [[nodiscard]] const json* find(const json& object, const char* key) const {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  // A finite number; NaN and inf (which JSON cannot write, but 1e999 parses to) are rejected.
  [[nodiscard]] Expected<double> number(const json& j, const std::string& field) const {
    if (!j.is_number()) return bad(field, "a number", j);
    const double x = j.get<double>();
    if (!std::isfinite(x)) return bad(field, "a finite number", j);
    return x;
  }
  [[nodiscard]] Expected<double> number(const json& object, const char* key, const std::string& where, std::optional<double> fallback) const {
    const std::string field = where + "." + key;
    const json* j = find(object, key);
    if (!j) {
      if (fallback) return *fallback;
      return missing(field, "a number");
    }
    return number(*j, field);
  }
  [[nodiscard]] Expected<int> integer(const json& object, const char* key, const std::string& where, int min, int max) const {
    const std::string field = where + "." + key;
    const std::string must = fmt::format("an integer in [{}, {}]", min, max);
    const json* j = find(object, key);
    if (!j) return missing(field, must);
    if (!j->is_number()) return bad(field, must, *j);
    const double x = j->get<double>();
    if (!std::isfinite(x) || x != std::floor(x) || x < min || x > max) return bad(field, must, *j);
    return static_cast<int>(x);
  }
  // 16 numbers, row-major, of a rigid transform (to the tolerance robot files allow, pose_value.cpp);
  // absent or null: no pose (nullopt).
  [[nodiscard]] Expected<std::optional<Eigen::Isometry3d>> pose(const json& object, const char* key, const std::string& where) const {
    const std::string field = where + "." + key;
    const json* j = find(object, key);
    if (!j || j->is_null()) return std::optional<Eigen::Isometry3d>{};
    const char* must = "an array of 16 numbers (a 4x4 row-major rigid transform) or null";
    if (!j->is_array() || j->size() != 16) return bad(field, must, *j);
    Eigen::Isometry3d pose;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) {
        const auto i = static_cast<std::size_t>(r * 4 + c);
        auto x = number((*j)[i], fmt::format("{}[{}]", field, i));
        if (!x) return x.error();
        pose.matrix()(r, c) = *x;
      }
    const Eigen::Matrix3d rotation = pose.linear();
    if (!pose.matrix().row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9) ||
        (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || rotation.determinant() < 0)
      return Error{ErrorCode::Invalid, fmt::format("{}: {} must be a rigid transform (orthonormal rotation, last row 0, 0, 0, 1)", file, field)};
    return std::optional<Eigen::Isometry3d>(pose);
  }
  [[nodiscard]] Expected<std::string> path(const json& object, const char* key, const std::string& where, bool required) const {
    const std::string field = where + "." + key;
    const json* j = find(object, key);
    if (!j || (!required && j->is_null())) {
      if (required) return missing(field, "a relative path to a PNG");
      return std::string();
    }
    if (!j->is_string() || j->get_ref<const std::string&>().empty()) return bad(field, "a relative path to a PNG", *j);
    return j->get<std::string>();
  }

  [[nodiscard]] Expected<CameraIntrinsics> camera(const json& object, const std::string& where) const {
    const std::string field = where + ".camera";
    const json* j = find(object, "camera");
    if (!j) return missing(field, "an object with width, height, fx, fy, cx, cy (and optionally distortion, min_range_m, max_range_m)");
    if (!j->is_object()) return bad(field, "an object with width, height, fx, fy, cx, cy (and optionally distortion, min_range_m, max_range_m)", *j);
    CameraIntrinsics c;
    // At most 8192 pixels a side: a frame then fits in memory several times over.
    auto width = integer(*j, "width", field, 1, 8192);
    if (!width) return width.error();
    auto height = integer(*j, "height", field, 1, 8192);
    if (!height) return height.error();
    c.width = *width, c.height = *height;
    for (auto [key, out] : {std::pair{"fx", &c.fx}, {"fy", &c.fy}, {"cx", &c.cx}, {"cy", &c.cy}}) {
      auto x = number(*j, key, field, std::nullopt);
      if (!x) return x.error();
      *out = *x;
    }
    // Negative focal lengths are cameras with flipped axes (ICL-NUIM's fy < 0); zero is no camera.
    if (c.fx == 0) return bad(field + ".fx", "a nonzero number (negative is allowed)", j->at("fx"));
    if (c.fy == 0) return bad(field + ".fy", "a nonzero number (negative is allowed)", j->at("fy"));
    const json* d = find(*j, "distortion");
    const char* must = "an array of 5 numbers (k1, k2, p1, p2, k3) or null";
    c.k1 = c.k2 = c.p1 = c.p2 = c.k3 = 0.0;  // absent or null: no distortion
    if (d && !d->is_null() && (!d->is_array() || d->size() != 5)) return bad(field + ".distortion", must, *d);
    double* coefficients[] = {&c.k1, &c.k2, &c.p1, &c.p2, &c.k3};
    for (std::size_t i = 0; d && d->is_array() && i < 5; ++i) {
      auto x = number((*d)[i], fmt::format("{}.distortion[{}]", field, i));
      if (!x) return x.error();
      *coefficients[i] = *x;
    }
    auto min_range = number(*j, "min_range_m", field, c.min_range_m);
    if (!min_range) return min_range.error();
    auto max_range = number(*j, "max_range_m", field, c.max_range_m);
    if (!max_range) return max_range.error();
    if (*min_range < 0 || *max_range <= *min_range)
      return Error{ErrorCode::Invalid, fmt::format("{}: {}.min_range_m and max_range_m must satisfy 0 <= min < max, got {} and {}", file, field, *min_range, *max_range)};
    c.min_range_m = *min_range, c.max_range_m = *max_range;
    return c;
  }
};

}  // namespace

CameraIntrinsics tum_intrinsics() {
  CameraIntrinsics c;
  c.width = 640, c.height = 480;
  c.fx = 525.0, c.fy = 525.0, c.cx = 319.5, c.cy = 239.5;
  c.k1 = c.k2 = c.p1 = c.p2 = c.k3 = 0.0;
  c.min_range_m = 0.4, c.max_range_m = 8.0;
  return c;
}

std::string tum_pose_line(double t, const Eigen::Isometry3d& pose) {
  const Eigen::Quaterniond q(pose.linear());
  const Eigen::Vector3d p = pose.translation();
  return fmt::format("{:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} {:.6f}\n", t, p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
}

Expected<std::size_t> write_recording(const std::string& folder_name, const std::vector<DepthFrame>& frames) {
  const fs::path folder(folder_name);
  std::error_code ec;
  fs::create_directories(folder / "depth", ec);
  fs::create_directories(folder / "rgb", ec);
  if (ec) return Error{ErrorCode::Io, fmt::format("{}: cannot create the recording folder: {}", folder_name, ec.message())};
  nlohmann::json doc;
  doc["format"] = kRecordingFormat;
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const DepthFrame& f = frames[i];
    if (f.depth_m.size() != f.pixels()) return Error{ErrorCode::Invalid, fmt::format("frame {}: depth has {} values for {} pixels", i, f.depth_m.size(), f.pixels())};
    cv::Mat depth(f.camera.height, f.camera.width, CV_16UC1);
    for (int v = 0; v < f.camera.height; ++v)
      for (int u = 0; u < f.camera.width; ++u) {
        const float d = f.depth(u, v);
        const double mm = std::round(static_cast<double>(d) * 1000.0);
        depth.at<std::uint16_t>(v, u) = std::isfinite(d) && mm > 0 && mm < 65535 ? static_cast<std::uint16_t>(mm) : 0;
      }
    const std::string depth_name = fmt::format("depth/{:06d}.png", i);
    if (!cv::imwrite((folder / depth_name).string(), depth)) return Error{ErrorCode::Io, fmt::format("{}: cannot write {}", folder_name, depth_name)};
    nlohmann::json entry{{"index", i}, {"timestamp", f.timestamp_s}, {"depth", depth_name}, {"camera", camera_json(f.camera)},
                         {"robot_T_camera", pose_json(f.robot_T_camera)},
                         {"world_T_robot", f.has_true_pose ? pose_json(f.world_T_robot) : nlohmann::json(nullptr)}};
    if (f.rgb.size() == f.pixels() * 3) {
      cv::Mat bgr(f.camera.height, f.camera.width, CV_8UC3);
      for (std::size_t p = 0; p < f.pixels(); ++p)
        bgr.at<cv::Vec3b>(static_cast<int>(p) / f.camera.width, static_cast<int>(p) % f.camera.width) =
            cv::Vec3b(f.rgb[3 * p + 2], f.rgb[3 * p + 1], f.rgb[3 * p]);
      const std::string rgb_name = fmt::format("rgb/{:06d}.png", i);
      if (!cv::imwrite((folder / rgb_name).string(), bgr)) return Error{ErrorCode::Io, fmt::format("{}: cannot write {}", folder_name, rgb_name)};
      entry["rgb"] = rgb_name;
    }
    list.push_back(std::move(entry));
  }
  doc["frames"] = std::move(list);
  std::ofstream out(folder / "frames.json");
  out << doc.dump(1) << "\n";
  if (!out) return Error{ErrorCode::Io, fmt::format("{}: cannot write frames.json", folder_name)};
  return frames.size();
}

Expected<std::vector<RecordingEntry>> parse_frames_json(std::string_view text, const std::string& file) {
  const JsonReader in{file};
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    std::string why = e.what();
    if (why.rfind("[json.exception.", 0) == 0 && why.find("] ") != std::string::npos) why = why.substr(why.find("] ") + 2);  // drop nlohmann's tag
    return Error{ErrorCode::Parse, fmt::format("{}: not a WPCA recording: invalid JSON ({})", file, why)};
  }
  if (!doc.is_object()) return in.bad("the document", "an object with \"format\" and \"frames\"", doc);
  const json* format = in.find(doc, "format");
  if (!format) return in.missing("format", fmt::format("\"{}\"", kRecordingFormat));
  if (!format->is_string() || format->get_ref<const std::string&>() != kRecordingFormat)
    return in.bad("format", fmt::format("\"{}\" (the only recording format this wpca reads)", kRecordingFormat), *format);
  const json* list = in.find(doc, "frames");
  if (!list) return in.missing("frames", "an array of frames");
  if (!list->is_array()) return in.bad("frames", "an array of frames", *list);
  std::vector<RecordingEntry> entries;
  entries.reserve(list->size());
  for (std::size_t i = 0; i < list->size(); ++i) {
    const json& j = (*list)[i];
    const std::string where = fmt::format("frames[{}]", i);
    if (!j.is_object()) return in.bad(where, "an object", j);
    RecordingEntry e;
    auto camera = in.camera(j, where);
    if (!camera) return camera.error();
    e.camera = *camera;
    auto timestamp = in.number(j, "timestamp", where, 0.0);
    if (!timestamp) return timestamp.error();
    e.timestamp_s = *timestamp;
    auto depth = in.path(j, "depth", where, true);
    if (!depth) return depth.error();
    e.depth_path = *depth;
    auto rgb = in.path(j, "rgb", where, false);
    if (!rgb) return rgb.error();
    e.rgb_path = *rgb;
    auto mount = in.pose(j, "robot_T_camera", where);
    if (!mount) return mount.error();
    if (*mount) e.robot_T_camera = **mount;
    auto truth = in.pose(j, "world_T_robot", where);
    if (!truth) return truth.error();
    if (*truth) {
      e.world_T_robot = **truth;
      e.has_true_pose = true;
    }
    entries.push_back(std::move(e));
  }
  return entries;
}

Expected<std::vector<float>> decode_depth_png(std::string_view bytes, const CameraIntrinsics& camera, double metres_per_unit, const std::string& file) {
  auto header = png_header(bytes, file);
  if (!header) return header.error();
  if (header->bit_depth != 16 || header->colour_type != 0)
    return Error{ErrorCode::Invalid, fmt::format("{}: depth must be a 16-bit single-channel PNG, got bit depth {} and colour type {}", file, header->bit_depth,
                             header->colour_type)};
  if (header->width != static_cast<std::uint32_t>(camera.width) || header->height != static_cast<std::uint32_t>(camera.height))
    return Error{ErrorCode::Invalid, fmt::format("{}: depth is {}x{}, the camera is {}x{}", file, header->width, header->height, camera.width, camera.height)};
  const cv::Mat image = detail::decode_image(bytes, cv::IMREAD_ANYDEPTH);
  if (image.empty()) return Error{ErrorCode::Parse, fmt::format("{}: cannot decode the depth PNG (corrupt or truncated)", file)};
  if (image.type() != CV_16UC1 || image.cols != camera.width || image.rows != camera.height)
    return Error{ErrorCode::Invalid, fmt::format("{}: depth must be a 16-bit single-channel PNG of {}x{}", file, camera.width, camera.height)};
  std::vector<float> depth(static_cast<std::size_t>(image.total()));
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const std::uint16_t raw = image.at<std::uint16_t>(v, u);
      depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(image.cols) + static_cast<std::size_t>(u)] =
          raw == 0 ? NAN : static_cast<float>(raw * metres_per_unit);
    }
  return depth;
}

Expected<std::vector<std::uint8_t>> decode_rgb_png(std::string_view bytes, int width, int height, const std::string& file) {
  auto header = png_header(bytes, file);
  if (!header) return header.error();
  if (header->width != static_cast<std::uint32_t>(width) || header->height != static_cast<std::uint32_t>(height))
    return Error{ErrorCode::Invalid, fmt::format("{}: colour image is {}x{}, the camera is {}x{}", file, header->width, header->height, width, height)};
  const cv::Mat bgr = detail::decode_image(bytes, cv::IMREAD_COLOR);
  if (bgr.empty() || bgr.cols != width || bgr.rows != height || bgr.type() != CV_8UC3)
    return Error{ErrorCode::Parse, fmt::format("{}: cannot decode the colour PNG (corrupt or truncated)", file)};
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const auto& p = bgr.at<cv::Vec3b>(v, u);
      const auto i = (static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u)) * 3;
      rgb[i] = p[2], rgb[i + 1] = p[1], rgb[i + 2] = p[0];
    }
  return rgb;
}

Expected<std::vector<DepthFrame>> read_recording(const std::string& folder_name) {
  std::error_code ec;
  if (!fs::is_directory(folder_name, ec)) return Error{ErrorCode::Io, fmt::format("{}: not a folder", folder_name)};
  auto reader = RecordingReader::open(folder_name);
  if (!reader) return reader.error();
  std::vector<DepthFrame> frames;
  frames.reserve(reader->size());
  while (true) {
    auto frame = reader->next();
    if (!frame) return frame.error();
    if (!*frame) return frames;
    frames.push_back(std::move(**frame));
  }
}

}  // namespace wpca::robot
