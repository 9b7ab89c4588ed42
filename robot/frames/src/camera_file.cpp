#include "wpca/robot/camera_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "wpca/robot/pose_value.hpp"
#include "wpca/wplang/compiler.hpp"
#include "wpca/wplang/frontend.hpp"
#include "wpca/wplang/printer.hpp"
#include "wpca/wplang/sema.hpp"

namespace wpca::robot {

namespace fs = std::filesystem;

namespace {

Error invalid(std::string message) { return Error{ErrorCode::Invalid, std::move(message)}; }

// Comma-separated finite numbers, strictly ("1,2,x" and "1,,2" are not numbers).
std::optional<std::vector<double>> numbers(const std::string& text) {
  std::vector<double> out;
  std::size_t at = 0;
  while (true) {
    const std::size_t comma = text.find(',', at);
    std::string item = text.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    double x = 0;
    const char* end = item.data() + item.size();
    const char* begin = item.data() + (item.rfind('+', 0) == 0 ? 1 : 0);
    const auto [ptr, ec] = std::from_chars(begin, end, x);
    if (item.empty() || ec != std::errc() || ptr != end || !std::isfinite(x)) return std::nullopt;
    out.push_back(x);
    if (comma == std::string::npos) return out;
    at = comma + 1;
  }
}

std::string shown(const std::string& text) { return text.size() <= 60 ? text : text.substr(0, 60) + "..."; }

Expected<std::string> read_text(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return Error{ErrorCode::Io, fmt::format("{}: no such file", path)};
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read the file", path)};
  return text.str();
}

// ---- OpenCV FileStorage (ROS camera_info YAML, OpenCV calibrations, CAPE XML) ----

struct StorageReader {
  std::string file;
  const cv::FileStorage& storage;

  // The first of `keys` present at the top level; `used` gets its name.
  [[nodiscard]] cv::FileNode find(std::initializer_list<const char*> keys, std::string* used = nullptr) const {
    for (const char* k : keys) {
      cv::FileNode n = storage[k];
      if (!n.empty() && !n.isNone()) {
        if (used) *used = k;
        return n;
      }
    }
    return {};
  }
  // A list of numbers: a sequence, or a map with `data` (ROS {rows, cols, data}, an opencv-matrix).
  [[nodiscard]] Expected<std::vector<double>> list(const cv::FileNode& node, const std::string& field) const {
    if (node.isMap()) {
      const cv::FileNode data = node["data"];
      if (data.empty() || data.isNone()) return invalid(fmt::format("{}: {}.data is missing (it must be a list of numbers)", file, field));
      return list(data, field + ".data");
    }
    if (!node.isSeq()) return invalid(fmt::format("{}: {} must be a list of numbers", file, field));
    std::vector<double> out;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const cv::FileNode item = node[static_cast<int>(i)];
      if (!item.isInt() && !item.isReal()) return invalid(fmt::format("{}: {}[{}] must be a number", file, field, i));
      const double x = static_cast<double>(item);
      if (!std::isfinite(x)) return invalid(fmt::format("{}: {}[{}] must be a finite number, got {}", file, field, i, x));
      out.push_back(x);
    }
    return out;
  }
  [[nodiscard]] std::string data_field(const cv::FileNode& node, const std::string& field) const {
    return node.isMap() ? field + ".data" : field;
  }
  // A 3x3 camera matrix into fx, fy, cx, cy.
  [[nodiscard]] Expected<CameraIntrinsics> matrix(const cv::FileNode& node, const std::string& field, CameraIntrinsics c) const {
    auto m = list(node, field);
    if (!m) return m.error();
    if (m->size() != 9) return invalid(fmt::format("{}: {} must be 9 numbers (a 3x3 camera matrix), got {}", file, data_field(node, field), m->size()));
    c.fx = (*m)[0], c.cx = (*m)[2], c.fy = (*m)[4], c.cy = (*m)[5];
    const std::string at = data_field(node, field);
    if (!std::isfinite(c.fx) || c.fx == 0) return invalid(fmt::format("{}: {}[0] (fx) must be a nonzero number, got {}", file, at, c.fx));
    if (!std::isfinite(c.fy) || c.fy == 0) return invalid(fmt::format("{}: {}[4] (fy) must be a nonzero number, got {}", file, at, c.fy));
    return c;
  }
  // k1, k2, p1, p2, k3 of OpenCV's plumb-bob model (4, 5, or more with the extra terms zero).
  [[nodiscard]] Expected<CameraIntrinsics> distortion(const cv::FileNode& node, const std::string& field, CameraIntrinsics c) const {
    auto d = list(node, field);
    if (!d) return d.error();
    const std::string at = data_field(node, field);
    if (d->empty()) return c;
    if (d->size() < 4) return invalid(fmt::format("{}: {} must be 4 or 5 numbers (k1, k2, p1, p2[, k3]), got {}", file, at, d->size()));
    for (std::size_t i = 5; i < d->size(); ++i)
      if ((*d)[i] != 0)
        return Error{ErrorCode::Unsupported,
                     fmt::format("{}: {}[{}] is {}: only the k1, k2, p1, p2, k3 distortion model is supported", file, at, i, (*d)[i])};
    c.k1 = (*d)[0], c.k2 = (*d)[1], c.p1 = (*d)[2], c.p2 = (*d)[3], c.k3 = d->size() > 4 ? (*d)[4] : 0.0;
    return c;
  }
  [[nodiscard]] Expected<int> integer(const cv::FileNode& node, const std::string& field) const {
    if (!node.isInt() && !node.isReal()) return invalid(fmt::format("{}: {} must be a positive integer", file, field));
    const double x = static_cast<double>(node);
    if (!std::isfinite(x) || x != std::floor(x) || x <= 0 || x > 8192)
      return invalid(fmt::format("{}: {} must be a positive integer (at most 8192), got {}", file, field, x));
    return static_cast<int>(x);
  }
};

// CAPE's calib_params.xml: IR (depth) and RGB cameras, IR->RGB Rotation and Translation (mm).
Expected<CameraSetup> read_cape(const StorageReader& in) {
  CameraSetup setup;
  setup.source = fmt::format("{} (OpenCV FileStorage, IR depth camera + RGB camera)", in.file);
  CameraIntrinsics ir = plain_camera(1, 1, 0, 0), rgb = ir;
  auto ir_k = in.matrix(in.find({"IR_intrinsic_params"}), "IR_intrinsic_params", ir);
  if (!ir_k) return ir_k.error();
  ir = *ir_k;
  if (cv::FileNode d = in.find({"IR_distortion_coefficients"}); !d.empty()) {
    auto c = in.distortion(d, "IR_distortion_coefficients", ir);
    if (!c) return c.error();
    ir = *c;
  }
  setup.depth = ir;
  if (cv::FileNode k = in.find({"RGB_intrinsic_params"}); !k.empty()) {
    auto c = in.matrix(k, "RGB_intrinsic_params", rgb);
    if (!c) return c.error();
    rgb = *c;
    if (cv::FileNode d = in.find({"RGB_distortion_coefficients"}); !d.empty()) {
      auto cd = in.distortion(d, "RGB_distortion_coefficients", rgb);
      if (!cd) return cd.error();
      rgb = *cd;
    }
    setup.rgb = rgb;
  }
  const cv::FileNode r = in.find({"Rotation"}), t = in.find({"Translation"});
  if (!r.empty() || !t.empty()) {
    if (r.empty()) return invalid(fmt::format("{}: Rotation is missing (Translation is given: the IR->RGB extrinsics need both)", in.file));
    if (t.empty()) return invalid(fmt::format("{}: Translation is missing (Rotation is given: the IR->RGB extrinsics need both)", in.file));
    auto rv = in.list(r, "Rotation");
    if (!rv) return rv.error();
    if (rv->size() != 9) return invalid(fmt::format("{}: {} must be 9 numbers (a 3x3 rotation), got {}", in.file, in.data_field(r, "Rotation"), rv->size()));
    auto tv = in.list(t, "Translation");
    if (!tv) return tv.error();
    if (tv->size() != 3) return invalid(fmt::format("{}: {} must be 3 numbers (millimetres), got {}", in.file, in.data_field(t, "Translation"), tv->size()));
    Eigen::Isometry3d rgb_T_depth = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 9; ++i) rgb_T_depth.matrix()(i / 3, i % 3) = (*rv)[static_cast<std::size_t>(i)];
    const Eigen::Matrix3d rotation = rgb_T_depth.linear();
    if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || rotation.determinant() < 0)
      return invalid(fmt::format("{}: Rotation must be a rotation matrix (orthonormal, determinant +1)", in.file));
    rgb_T_depth.translation() = Eigen::Vector3d((*tv)[0], (*tv)[1], (*tv)[2]) * 0.001;  // CAPE writes millimetres
    if (!setup.rgb) return invalid(fmt::format("{}: RGB_intrinsic_params is missing (the extrinsics lead to an RGB camera)", in.file));
    setup.rgb_T_depth = rgb_T_depth;
  }
  setup.notes.push_back(fmt::format("camera: {} gives no image size: taken from the depth images", in.file));
  return setup;
}

// ROS camera_info YAML, a sensor_msgs/CameraInfo dump (K, D, width, height; ROS 2: k, d) or an OpenCV calibration.
Expected<CameraSetup> read_ros(const StorageReader& in) {
  CameraSetup setup;
  CameraIntrinsics c = plain_camera(1, 1, 0, 0);
  std::string key;
  const cv::FileNode k = in.find({"camera_matrix", "K", "k"}, &key);
  if (k.empty())
    return invalid(fmt::format("{}: camera_matrix is missing (it must be a 3x3 matrix: {{rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}}, or K: [...])",
                               in.file));
  setup.source = fmt::format("{} ({})", in.file, key == "camera_matrix" ? "ROS camera_info / OpenCV calibration" : "sensor_msgs/CameraInfo");
  auto m = in.matrix(k, key, c);
  if (!m) return m.error();
  c = *m;
  std::string width_key, height_key;
  const cv::FileNode w = in.find({"image_width", "width"}, &width_key), h = in.find({"image_height", "height"}, &height_key);
  if (w.empty()) return invalid(fmt::format("{}: image_width is missing (it must be a positive integer)", in.file));
  if (h.empty()) return invalid(fmt::format("{}: image_height is missing (it must be a positive integer)", in.file));
  auto width = in.integer(w, width_key);
  if (!width) return width.error();
  auto height = in.integer(h, height_key);
  if (!height) return height.error();
  c.width = *width, c.height = *height;
  if (cv::FileNode model = in.find({"distortion_model"}); !model.empty() && model.isString()) {
    const std::string name = static_cast<std::string>(model);
    if (!name.empty() && name != "plumb_bob" && name != "rational_polynomial")
      return Error{ErrorCode::Unsupported, fmt::format("{}: distortion_model \"{}\" is not supported (plumb_bob: k1, k2, p1, p2, k3)", in.file, name)};
  }
  std::string distortion_key;
  if (cv::FileNode d = in.find({"distortion_coefficients", "D", "d"}, &distortion_key); !d.empty()) {
    auto cd = in.distortion(d, distortion_key, c);
    if (!cd) return cd.error();
    c = *cd;
  }
  auto checked = check_intrinsics(c, in.file, key);
  if (!checked) return checked.error();
  setup.depth = *checked;
  setup.notes.push_back(fmt::format("camera: {} gives no range: {}-{} m assumed (pass --range to change)", in.file, c.min_range_m, c.max_range_m));
  return setup;
}

Expected<CameraSetup> read_storage(const std::string& path, bool yaml) {
  auto text = read_text(path);
  if (!text) return text.error();
  std::string body = *text;
  if (yaml) {
    // OpenCV reads YAML 1.0 with its "%YAML:1.0" header; ROS writes none, PyYAML "%YAML 1.1".
    std::istringstream lines(body);
    std::string line, cleaned = "%YAML:1.0\n";
    bool first = true;
    while (std::getline(lines, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (first && line.rfind("%YAML", 0) == 0) continue;
      first = false;
      if (line == "---" || line == "...") continue;  // document markers (rostopic echo)
      cleaned += line + "\n";
    }
    body = cleaned;
  }
  cv::FileStorage storage;
  try {
    storage.open(body, cv::FileStorage::READ | cv::FileStorage::MEMORY | (yaml ? cv::FileStorage::FORMAT_YAML : cv::FileStorage::FORMAT_XML));
  } catch (const cv::Exception& e) {
    std::string why = e.err;
    why = why.substr(0, why.find('\n'));
    return Error{ErrorCode::Parse, fmt::format("{}: not a camera file OpenCV can read ({})", path, why)};
  }
  if (!storage.isOpened()) return Error{ErrorCode::Parse, fmt::format("{}: not a camera file OpenCV can read", path)};
  const StorageReader in{path, storage};
  if (!in.find({"IR_intrinsic_params", "RGB_intrinsic_params"}).empty()) return read_cape(in);
  return read_ros(in);
}

// ---- robot .wp files ----

Expected<CameraSetup> read_robot(const std::string& path) {
  auto program = lang::load_program(path);
  if (!program) return program.error();
  for (const auto& d : program->decls) {
    const auto* robot = std::get_if<lang::RobotDecl>(&d.body);
    if (!robot) continue;
    for (const auto& component : robot->components) {
      if (component.kind != "sensor" || component.type != "depth") continue;
      const std::string name = fmt::format("sensor {}", component.name);
      auto at = [&](const lang::Property& p) {
        return p.range.begin.line > 0 ? fmt::format("{}:{}:{}", path, p.range.begin.line, p.range.begin.column) : path;
      };
      auto number = [&](const char* key, bool required, double fallback) -> Expected<double> {
        const lang::Property* p = component.find(key);
        if (!p) {
          if (required) return invalid(fmt::format("{}: {}.{} is missing (it must be a number)", path, name, key));
          return fallback;
        }
        auto x = lang::number_si(p->value);
        if (!x || !std::isfinite(*x)) return invalid(fmt::format("{}: {}.{} must be a finite number, got {}", at(*p), name, key, lang::print(p->value)));
        return *x;
      };
      CameraSetup setup;
      setup.source = fmt::format("{} ({} of robot {})", path, name, d.name);
      CameraIntrinsics c = plain_camera(1, 1, 0, 0);
      const lang::Property* size = component.find("size");
      if (!size) return invalid(fmt::format("{}: {}.size is missing (it must be W x H, e.g. 512 x 424)", path, name));
      if (size->value.kind != lang::Value::Kind::Size || size->value.items.size() != 2)
        return invalid(fmt::format("{}: {}.size must be W x H, got {}", at(*size), name, lang::print(size->value)));
      for (std::size_t i = 0; i < 2; ++i) {
        auto x = lang::number_si(size->value.items[i]);
        if (!x || *x != std::floor(*x) || *x <= 0 || *x > 8192)
          return invalid(fmt::format("{}: {}.size must be two positive integers W x H (at most 8192), got {}", at(*size), name, lang::print(size->value)));
        (i == 0 ? c.width : c.height) = static_cast<int>(*x);
      }
      for (auto [key, out] : {std::pair{"fx", &c.fx}, {"fy", &c.fy}, {"cx", &c.cx}, {"cy", &c.cy}}) {
        auto x = number(key, true, 0);
        if (!x) return x.error();
        *out = *x;
      }
      if (const lang::Property* p = component.find("distortion")) {
        const auto& v = p->value;
        std::vector<double> k;
        bool ok = v.kind == lang::Value::Kind::Tuple || v.kind == lang::Value::Kind::List;
        for (const auto& item : v.items) {
          auto x = lang::number_si(item);
          ok = ok && x && std::isfinite(*x);
          if (x) k.push_back(*x);
        }
        if (!ok || (k.size() != 4 && k.size() != 5))
          return invalid(fmt::format("{}: {}.distortion must be (k1, k2, p1, p2, k3): 4 or 5 finite numbers, got {}", at(*p), name, lang::print(v)));
        c.k1 = k[0], c.k2 = k[1], c.p1 = k[2], c.p2 = k[3], c.k3 = k.size() > 4 ? k[4] : 0.0;
      }
      if (const lang::Property* p = component.find("range")) {
        const auto& v = p->value;
        const lang::Unit unit = lang::collective_unit(v);
        std::optional<double> lo, hi;
        if ((v.kind == lang::Value::Kind::List || v.kind == lang::Value::Kind::Tuple) && v.items.size() == 2)
          lo = lang::number_si(v.items[0], unit), hi = lang::number_si(v.items[1], unit);
        if (!lo || !hi || !std::isfinite(*lo) || !std::isfinite(*hi) || *lo < 0 || *hi <= *lo)
          return invalid(fmt::format("{}: {}.range must be [min, max] metres with 0 <= min < max, got {}", at(*p), name, lang::print(v)));
        c.min_range_m = *lo, c.max_range_m = *hi;
      } else {
        setup.notes.push_back(fmt::format("camera: {} of {} gives no range: {}-{} m assumed (pass --range to change)", name, path, c.min_range_m, c.max_range_m));
      }
      auto checked = check_intrinsics(c, path, name);
      if (!checked) return checked.error();
      setup.depth = *checked;
      if (const lang::Property* p = component.find("mount")) {
        auto mount = evaluate_pose(p->value, *program);
        if (!mount) {
          const auto& where = mount.error().where;
          const std::string place = where && where->line > 0 ? fmt::format("{}:{}:{}", path, where->line, where->column) : path;
          return Error{mount.error().code, fmt::format("{}: {}.mount: {}", place, name, mount.error().message)};
        }
        setup.robot_T_camera = *mount;
      }
      return setup;
    }
  }
  return Error{ErrorCode::NotFound, fmt::format("{}: no depth sensor (a robot with `sensor NAME : depth {{ size, fx, fy, cx, cy ... }}`)", path)};
}

}  // namespace

CameraIntrinsics plain_camera(double fx, double fy, double cx, double cy) {
  CameraIntrinsics c;
  c.width = 0, c.height = 0;
  c.fx = fx, c.fy = fy, c.cx = cx, c.cy = cy;
  c.k1 = c.k2 = c.p1 = c.p2 = c.k3 = 0.0;
  c.min_range_m = 0.4, c.max_range_m = 8.0;
  return c;
}

Expected<CameraIntrinsics> check_intrinsics(const CameraIntrinsics& c, const std::string& file, const std::string& field, bool allow_unknown_size) {
  const std::string at = field.empty() ? file : fmt::format("{}: {}", file, field);
  const bool unknown = allow_unknown_size && c.width == 0 && c.height == 0;
  if (!unknown && (c.width <= 0 || c.width > 8192)) return invalid(fmt::format("{} width must be a positive integer (at most 8192), got {}", at, c.width));
  if (!unknown && (c.height <= 0 || c.height > 8192)) return invalid(fmt::format("{} height must be a positive integer (at most 8192), got {}", at, c.height));
  for (auto [name, x] : {std::pair{"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}, {"k1", c.k1}, {"k2", c.k2}, {"p1", c.p1}, {"p2", c.p2}, {"k3", c.k3}})
    if (!std::isfinite(x)) return invalid(fmt::format("{} {} must be a finite number, got {}", at, name, x));
  if (c.fx == 0) return invalid(fmt::format("{} fx must be nonzero (negative is allowed), got 0", at));
  if (c.fy == 0) return invalid(fmt::format("{} fy must be nonzero (negative is allowed), got 0", at));
  // Plausible for a pinhole camera: a focal length of at most 100 image
  // sides (a field of view above ~0.6 deg) and the principal point within an
  // image side of the image. The size unknown: the largest image (8192).
  const double w = unknown ? 8192.0 : c.width, h = unknown ? 8192.0 : c.height;
  const std::string of = unknown ? "the largest image side (8192 px; the size is not known yet)" : "";
  if (std::abs(c.fx) > 100 * w)
    return invalid(fmt::format("{} fx {:g} is implausible: |fx| must be at most 100 x {} ({:g} px)", at, c.fx,
                               unknown ? of : fmt::format("the width ({} px)", c.width), 100 * w));
  if (std::abs(c.fy) > 100 * h)
    return invalid(fmt::format("{} fy {:g} is implausible: |fy| must be at most 100 x {} ({:g} px)", at, c.fy,
                               unknown ? of : fmt::format("the height ({} px)", c.height), 100 * h));
  if (c.cx < -w || c.cx > 2 * w)
    return invalid(fmt::format("{} cx {:g} is implausible: the principal point must lie within {:g}..{:g} px{}", at, c.cx, -w, 2 * w, unknown ? " (the size is not known yet)" : ""));
  if (c.cy < -h || c.cy > 2 * h)
    return invalid(fmt::format("{} cy {:g} is implausible: the principal point must lie within {:g}..{:g} px{}", at, c.cy, -h, 2 * h, unknown ? " (the size is not known yet)" : ""));
  if (!std::isfinite(c.min_range_m) || !std::isfinite(c.max_range_m) || c.min_range_m < 0 || c.max_range_m <= c.min_range_m)
    return invalid(fmt::format("{} range must satisfy 0 <= min < max metres, got {} and {}", at, c.min_range_m, c.max_range_m));
  return c;
}

Expected<CameraSetup> load_camera_file(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext == ".yaml" || ext == ".yml") return read_storage(path, true);
  if (ext == ".xml") return read_storage(path, false);
  if (ext == ".wp") return read_robot(path);
  return Error{ErrorCode::Unsupported, fmt::format("{}: unknown camera file type (use .yaml/.yml: ROS camera_info, .xml: OpenCV FileStorage, .wp: a robot file)", path)};
}

Expected<CameraIntrinsics> parse_intrinsics(const std::string& text) {
  auto v = numbers(text);
  if (!v || v->size() != 4) return invalid(fmt::format("intrinsics must be fx,fy,cx,cy (4 finite numbers, pixels), got \"{}\"", shown(text)));
  const auto& x = *v;
  if (x[0] == 0 || x[1] == 0) return invalid(fmt::format("intrinsics fx and fy must be nonzero (negative is allowed), got \"{}\"", shown(text)));
  return plain_camera(x[0], x[1], x[2], x[3]);
}

Expected<std::pair<int, int>> parse_size(const std::string& text) {
  const auto x = text.find_first_of("xX");
  int w = 0, h = 0;
  bool ok = x != std::string::npos;
  if (ok) {
    const char* b = text.data();
    const auto r1 = std::from_chars(b, b + x, w);
    const auto r2 = std::from_chars(b + x + 1, b + text.size(), h);
    ok = r1.ec == std::errc() && r1.ptr == b + x && r2.ec == std::errc() && r2.ptr == b + text.size() && x > 0 && x + 1 < text.size();
  }
  if (!ok || w <= 0 || h <= 0 || w > 8192 || h > 8192)
    return invalid(fmt::format("size must be WIDTHxHEIGHT in pixels (positive integers, at most 8192), e.g. 640x480, got \"{}\"", shown(text)));
  return std::pair{w, h};
}

Expected<std::array<double, 5>> parse_distortion(const std::string& text) {
  auto v = numbers(text);
  if (!v || (v->size() != 4 && v->size() != 5))
    return invalid(fmt::format("distortion must be k1,k2,p1,p2,k3 (4 or 5 finite numbers, OpenCV's model), got \"{}\"", shown(text)));
  return std::array<double, 5>{(*v)[0], (*v)[1], (*v)[2], (*v)[3], v->size() > 4 ? (*v)[4] : 0.0};
}

Expected<std::pair<double, double>> parse_range(const std::string& text) {
  auto v = numbers(text);
  if (!v || v->size() != 2 || (*v)[0] < 0 || (*v)[1] <= (*v)[0])
    return invalid(fmt::format("range must be MIN,MAX metres with 0 <= MIN < MAX, e.g. 0.4,8, got \"{}\"", shown(text)));
  return std::pair{(*v)[0], (*v)[1]};
}

Expected<Eigen::Isometry3d> parse_mount(const std::string& text) {
  // The text is a robot file's mount property; parse it as one.
  const std::string prefix = "robot mount_flag {\n  sensor camera : depth { mount: ";
  const lang::SourceFile file{"mount", prefix + text + ";\n  }\n}\n"};
  lang::DiagnosticSink sink;
  auto program = lang::parse_program(file, sink);
  const auto syntax = [&] { return invalid(fmt::format("mount \"{}\" is not a pose: write e.g. rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m)", shown(text))); };
  if (!program || sink.has_errors() || text.find_first_of(";{}") != std::string::npos) return syntax();
  for (const auto& d : program->decls)
    if (const auto* r = std::get_if<lang::RobotDecl>(&d.body))
      for (const auto& c : r->components)
        if (const lang::Property* p = c.find("mount")) {
          auto pose = evaluate_pose(p->value, *program);
          if (!pose) return invalid(fmt::format("mount \"{}\": {}", shown(text), pose.error().message));
          return pose;
        }
  return syntax();
}

std::vector<float> register_depth(const std::vector<float>& depth_m, const CameraIntrinsics& depth_camera, const CameraIntrinsics& rgb_camera,
                                  const Eigen::Isometry3d& rgb_T_depth) {
  const int w = rgb_camera.width, h = rgb_camera.height;
  std::vector<float> out(static_cast<std::size_t>(std::max(w, 0)) * static_cast<std::size_t>(std::max(h, 0)), std::numeric_limits<float>::quiet_NaN());
  const std::size_t n = static_cast<std::size_t>(depth_camera.width) * static_cast<std::size_t>(depth_camera.height);
  if (depth_m.size() != n || w <= 0 || h <= 0) return out;
  const std::vector<Eigen::Vector2f> rays = depth_camera.pixel_rays();
  const Eigen::Matrix3d r = rgb_T_depth.linear();
  const Eigen::Vector3d t = rgb_T_depth.translation();
  const auto& c = rgb_camera;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = depth_m[i];
    if (!std::isfinite(z) || z <= 0) continue;
    const Eigen::Vector3d q = r * Eigen::Vector3d(rays[i].x() * z, rays[i].y() * z, z) + t;
    if (!(q.z() > 0)) continue;
    // OpenCV's projection (cv::projectPoints): radial k1, k2, k3 and tangential p1, p2.
    const double x = q.x() / q.z(), y = q.y() / q.z();
    const double r2 = x * x + y * y, radial = 1 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
    const double xd = x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x);
    const double yd = y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y;
    const double u = std::round(c.fx * xd + c.cx), v = std::round(c.fy * yd + c.cy);
    if (!(u >= 0 && u < w && v >= 0 && v < h)) continue;
    float& cell = out[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
    const auto zq = static_cast<float>(q.z());
    if (!(cell <= zq)) cell = zq;  // NaN or farther: this one is nearer
  }
  return out;
}

}  // namespace wpca::robot
