#include "wpca/robot/reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "image_bytes.hpp"
#include "wpca/robot/decoders.hpp"
#include "wpca/robot/recording.hpp"

namespace wpca::robot {

namespace fs = std::filesystem;

namespace {

constexpr double kTumAssociation_s = 0.02;  // TUM's associate.py: nearest within 20 ms

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}
std::string extension(const fs::path& p) { return lower(p.extension().string()); }
bool is_depth_extension(const std::string& e) { return e == ".png" || e == ".tif" || e == ".tiff" || e == ".pgm" || e == ".pcd"; }
bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
bool blank_or_comment(const std::string& line) {
  const auto at = line.find_first_not_of(" \t");
  return at == std::string::npos || line[at] == '#';
}

// "timestamp path" lines of a TUM list file (depth.txt, rgb.txt), comments skipped.
Expected<std::vector<std::pair<double, std::string>>> read_tum_list(const fs::path& path) {
  std::vector<std::pair<double, std::string>> out;
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read the file", path.string())};
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (blank_or_comment(line)) continue;
    std::istringstream fields(line);
    double t = 0;
    std::string rest;
    if (!(fields >> t >> rest) || !std::isfinite(t))
      return Error{ErrorCode::Parse, fmt::format("{}:{}: expected \"timestamp path\" (a finite number of seconds, then a PNG path), got \"{}\"", path.string(),
                                                 number, line.substr(0, 60))};
    out.emplace_back(t, rest);
  }
  return out;
}

// Lines of N finite numbers (comments skipped); `what` describes a line in errors.
Expected<std::vector<std::vector<double>>> read_number_lines(const fs::path& path, std::initializer_list<std::size_t> counts, const char* what) {
  std::vector<std::vector<double>> out;
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read the file", path.string())};
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (blank_or_comment(line)) continue;
    std::istringstream f(line);
    std::vector<double> v;
    std::string word;
    bool ok = true;
    while (ok && f >> word) {
      char* end = nullptr;
      const double x = std::strtod(word.c_str(), &end);
      ok = end && *end == '\0' && std::isfinite(x);
      v.push_back(x);
    }
    if (!ok || std::find(counts.begin(), counts.end(), v.size()) == counts.end())
      return Error{ErrorCode::Parse, fmt::format("{}:{}: expected {}, got \"{}\"", path.string(), number, what, line.substr(0, 60))};
    out.push_back(std::move(v));
  }
  return out;
}

Expected<Eigen::Isometry3d> pose_from(const double* v, const fs::path& path, std::size_t line_index) {
  // v: tx ty tz qx qy qz qw
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (!(q.norm() > 1e-6))
    return Error{ErrorCode::Invalid, fmt::format("{}:{}: the quaternion (qx qy qz qw) must not be zero", path.string(), line_index)};
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return pose;
}

// "t tx ty tz qx qy qz qw" lines of a TUM trajectory; a missing file is no ground truth.
Expected<std::vector<std::pair<double, Eigen::Isometry3d>>> read_tum_trajectory(const fs::path& path) {
  std::vector<std::pair<double, Eigen::Isometry3d>> truth;
  if (!is_file(path)) return truth;
  std::ifstream in(path);
  if (!in) return Error{ErrorCode::Io, fmt::format("{}: cannot read the file", path.string())};
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (blank_or_comment(line)) continue;
    std::istringstream f(line);
    double v[8];
    bool ok = true;
    for (double& x : v) ok = ok && (f >> x) && std::isfinite(x);
    if (!ok)
      return Error{ErrorCode::Parse, fmt::format("{}:{}: expected 8 finite numbers \"t tx ty tz qx qy qz qw\", got \"{}\"", path.string(), number, line.substr(0, 60))};
    auto pose = pose_from(v + 1, path, static_cast<std::size_t>(number));
    if (!pose) return pose.error();
    truth.emplace_back(v[0], *pose);
  }
  return truth;
}

// The entry nearest to t within TUM's 20 ms; `list` is sorted by time (sort_by_time).
template <typename T>
const T* nearest(const std::vector<std::pair<double, T>>& list, double t) {
  auto after = std::lower_bound(list.begin(), list.end(), t, [](const std::pair<double, T>& e, double x) { return e.first < x; });
  const T* best = nullptr;
  double best_dt = kTumAssociation_s;
  for (auto it : {after, after == list.begin() ? list.end() : std::prev(after)})
    if (it != list.end() && std::abs(it->first - t) <= best_dt) best_dt = std::abs(it->first - t), best = &it->second;
  return best;
}
template <typename T>
void sort_by_time(std::vector<std::pair<double, T>>& list) {
  std::stable_sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
}

std::vector<std::size_t> select(std::size_t total, const FrameRange& range) {
  std::vector<std::size_t> out;
  for (std::size_t i = range.first; i < total && out.size() < range.count; i += range.stride) out.push_back(i);
  return out;
}

// Numeric names (ICL's 1.png .. 10.png) sort as numbers, others by name.
void sort_by_name(std::vector<fs::path>& files) {
  const bool numeric = std::all_of(files.begin(), files.end(), [](const fs::path& p) {
    const std::string s = p.stem().string();
    return !s.empty() && s.size() < 18 && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  });
  std::sort(files.begin(), files.end(), [numeric](const fs::path& a, const fs::path& b) {
    if (numeric) return std::stoll(a.stem().string()) < std::stoll(b.stem().string());
    return a.filename().string() < b.filename().string();
  });
}

// The colour image beside a depth image: "depth" replaced by rgb/color in the
// name (any image extension), or the same name in rgb/ or color/ beside it.
std::string colour_for(const fs::path& depth, const std::vector<fs::path>& colour_dirs) {
  static const char* kExtensions[] = {".png", ".jpg", ".jpeg", ".ppm", ".tif", ".tiff"};
  const std::string stem = depth.stem().string();
  for (const auto& dir : colour_dirs)
    for (const char* e : kExtensions)
      if (is_file(dir / (stem + e))) return (dir / (stem + e)).string();
  const std::string low = lower(stem);
  const auto at = low.find("depth");
  if (at != std::string::npos)
    for (const char* word : {"rgb", "color", "colour", "RGB", "Color"})
      for (const char* e : kExtensions) {
        const std::string name = stem.substr(0, at) + word + stem.substr(at + 5) + e;
        if (is_file(depth.parent_path() / name)) return (depth.parent_path() / name).string();
      }
  return {};
}

double median_valid(std::vector<float> depth) {
  depth.erase(std::remove_if(depth.begin(), depth.end(), [](float d) { return !std::isfinite(d) || d <= 0; }), depth.end());
  if (depth.empty()) return NAN;
  std::nth_element(depth.begin(), depth.begin() + static_cast<std::ptrdiff_t>(depth.size() / 2), depth.end());
  return depth[depth.size() / 2];
}

std::string camera_text(const CameraIntrinsics& c) {
  std::string size = c.width > 0 ? fmt::format("{}x{}", c.width, c.height) : "size from the images";
  std::string out = fmt::format("{}, fx {} fy {} cx {} cy {}", size, c.fx, c.fy, c.cx, c.cy);
  if (c.distorted()) out += fmt::format(", distortion ({}, {}, {}, {}, {})", c.k1, c.k2, c.p1, c.p2, c.k3);
  return out + fmt::format(", range {}-{} m", c.min_range_m, c.max_range_m);
}

// What a format's files say when a recording is opened: the frames, the
// camera and depth unit the format implies, and the notes on what it assumed.
struct Listing {
  std::vector<RecordingReader::Item> items;
  std::vector<std::string> notes;
  std::optional<CameraIntrinsics> camera;
  std::string camera_source;
  double scale_m_per_unit = 0.001;
  DepthEncoding encoding = DepthEncoding::Png;
  bool needs_scale = false;  // the depth unit is the user's: the first frame's median depth is checked
};

// A WPCA recording: frames.json (recording.hpp).
Expected<Listing> list_wpca(const fs::path& path, bool, const std::string&, const ReadOptions&) {
  Listing l;
  const std::string file = (path / "frames.json").string();
  auto text = detail::read_bytes(file);
  if (!text) return text.error();
  auto entries = parse_frames_json(*text, file);
  if (!entries) return entries.error();
  for (std::size_t i = 0; i < entries->size(); ++i) {
    const RecordingEntry& e = (*entries)[i];
    RecordingReader::Item item;
    item.depth_path = (path / e.depth_path).string();
    item.rgb_path = e.rgb_path.empty() ? std::string() : (path / e.rgb_path).string();
    item.timestamp_s = e.timestamp_s;
    item.camera = e.camera;
    item.robot_T_camera = e.robot_T_camera;
    if (e.has_true_pose) item.world_T_robot = e.world_T_robot;
    item.where = fmt::format("{}: frames[{}]", file, i);
    l.items.push_back(std::move(item));
  }
  if (!l.items.empty()) l.camera = l.items.front().camera;
  l.scale_m_per_unit = 0.001;  // the format: whole millimetres
  l.camera_source = file;
  return l;
}

// A TUM RGB-D folder: depth.txt, rgb.txt, groundtruth.txt, accelerometer.txt.
Expected<Listing> list_tum(const fs::path& path, bool, const std::string& path_text, const ReadOptions& options) {
  Listing l;
  auto truth = read_tum_trajectory(path / "groundtruth.txt");
  if (!truth) return truth.error();
  auto list = read_tum_list(path / "depth.txt");
  if (!list) return list.error();
  std::vector<std::pair<double, std::string>> colour;
  if (is_file(path / "rgb.txt")) {
    auto c = read_tum_list(path / "rgb.txt");
    if (!c) return c.error();
    colour = std::move(*c);
  }
  std::vector<std::pair<double, Eigen::Vector3d>> accel;
  if (is_file(path / "accelerometer.txt")) {
    auto lines = read_number_lines(path / "accelerometer.txt", {4}, "4 finite numbers \"timestamp ax ay az\"");
    if (!lines) return lines.error();
    for (const auto& v : *lines) accel.emplace_back(v[0], tum_accelerometer_to_camera(Eigen::Vector3d(v[1], v[2], v[3])));
  }
  sort_by_time(*truth), sort_by_time(colour), sort_by_time(accel);
  std::size_t colour_missing = 0, colour_unmatched = 0;
  for (const auto& [t, name] : *list) {
    RecordingReader::Item item;
    item.depth_path = (path / name).string();
    item.timestamp_s = t;
    item.where = (path / "depth.txt").string();
    if (const auto* pose = nearest(*truth, t)) item.world_T_robot = *pose;  // the camera is the robot
    // The accelerometer feels gravity plus the hand's acceleration: the mean
    // over 0.2 s about the frame keeps gravity (a shaking hand averages out).
    {
      constexpr double kHalfWindow_s = 0.1;
      auto from = std::lower_bound(accel.begin(), accel.end(), t - kHalfWindow_s, [](const auto& s, double x) { return s.first < x; });
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int count = 0;
      for (auto it = from; it != accel.end() && it->first <= t + kHalfWindow_s; ++it) sum += it->second, ++count;
      if (count > 0) item.accelerometer_camera_mps2 = sum / count;
      else if (const auto* a = nearest(accel, t)) item.accelerometer_camera_mps2 = *a;
    }
    if (!colour.empty()) {
      if (const auto* c = nearest(colour, t)) {
        if (is_file(path / *c)) item.rgb_path = (path / *c).string();
        else ++colour_missing;
      } else {
        ++colour_unmatched;
      }
    }
    l.items.push_back(std::move(item));
  }
  if (l.items.empty()) return Error{ErrorCode::Invalid, fmt::format("{}: depth.txt lists no frames", path_text)};
  if (colour_missing > 0)
    l.notes.push_back(fmt::format("colour: {} of {} frames have their rgb.txt image missing: those frames have no colour", colour_missing, l.items.size()));
  if (colour_unmatched > 0)
    l.notes.push_back(fmt::format("colour: {} of {} frames have no rgb.txt image within 20 ms: those frames have no colour", colour_unmatched, l.items.size()));
  if (truth->empty()) l.notes.push_back("poses: no groundtruth.txt: frames have no true pose");
  l.camera = tum_intrinsics();
  l.scale_m_per_unit = 1.0 / 5000.0;  // TUM: metres = value / 5000
  l.camera_source = "TUM RGB-D default";
  if (!options.camera) l.notes.push_back("camera: TUM default 525/525/319.5/239.5, no distortion, 0.4-8 m (pass --camera or --intrinsics to change)");
  return l;
}

// A plain folder of depth images (with pose.txt and colour beside), or one file.
Expected<Listing> list_images(const fs::path& path, bool folder, const std::string& path_text, const ReadOptions& options) {
  Listing l;
  std::error_code ec;
  // A plain folder of depth images, or one file.
  std::vector<fs::path> files;
  std::vector<fs::path> colour_dirs;
  fs::path base = path;
  if (folder) {
    fs::path images = fs::is_directory(path / "depth", ec) ? path / "depth" : path;
    for (const auto& e : fs::directory_iterator(images, ec))
      if (e.is_regular_file() && is_depth_extension(extension(e.path()))) files.push_back(e.path());
    // Beside colour images, only the names with "depth" in them are depth.
    if (images == path && std::any_of(files.begin(), files.end(), [](const fs::path& p) { return lower(p.filename().string()).find("depth") != std::string::npos; }))
      files.erase(std::remove_if(files.begin(), files.end(), [](const fs::path& p) { return lower(p.filename().string()).find("depth") == std::string::npos; }),
                  files.end());
    if (files.empty())
      return Error{ErrorCode::Io, fmt::format("{}: no frames.json (a WPCA recording) or depth.txt (a TUM RGB-D folder), and no depth images "
                                              "(.png, .tif, .tiff, .pgm, .pcd) in it or in depth/",
                                              path_text)};
    sort_by_name(files);
    for (const char* d : {"color", "rgb", "colour"})
      if (fs::is_directory(path / d, ec)) colour_dirs.push_back(path / d);
    } else {
    files.push_back(path);
    base = path.parent_path();
    }
  for (const auto& f : files) {
    RecordingReader::Item item;
    item.depth_path = f.string();
    item.rgb_path = extension(f) == ".pcd" ? std::string() : colour_for(f, colour_dirs);
    item.where = f.string();
    l.items.push_back(std::move(item));
  }
  // Timestamps: none in the files; frame i is at i / 30 s.
  for (std::size_t i = 0; i < l.items.size(); ++i) l.items[i].timestamp_s = static_cast<double>(i) / 30.0;
  if (folder && is_file(path / "pose.txt")) {
    auto lines = read_number_lines(path / "pose.txt", {7, 8}, "7 finite numbers \"tx ty tz qx qy qz qw\" (or 8 with a timestamp first)");
    if (!lines) return lines.error();
    if (lines->size() != l.items.size())
      return Error{ErrorCode::Invalid, fmt::format("{}: {} poses for {} depth images (one camera-to-world pose per frame, in name order)",
                                                   (path / "pose.txt").string(), lines->size(), l.items.size())};
    for (std::size_t i = 0; i < lines->size(); ++i) {
      const auto& v = (*lines)[i];
      auto pose = pose_from(v.data() + (v.size() == 8 ? 1 : 0), path / "pose.txt", i + 1);
      if (!pose) return pose.error();
      l.items[i].world_T_robot = *pose;
      if (v.size() == 8) l.items[i].timestamp_s = v[0];
    }
  } else if (folder) {
    l.notes.push_back(fmt::format("poses: no {}: frames have no true pose", (path / "pose.txt").string()));
  }
  // The encoding, from the option or the first file.
  const std::string first_ext = extension(files.front());
  l.encoding = options.encoding;
  if (l.encoding == DepthEncoding::Auto) l.encoding = first_ext == ".pgm" ? DepthEncoding::Nyu : DepthEncoding::Png;
  if (first_ext == ".pcd") l.encoding = DepthEncoding::Auto;  // points, not depth: no encoding
  l.needs_scale = l.encoding == DepthEncoding::Png;
  if (l.needs_scale && !options.depth_scale_m_per_unit) {
    if (folder)
      return Error{ErrorCode::Invalid, fmt::format("{}: a plain depth folder needs --depth-scale (metres per unit, e.g. 0.0002 for value/5000, 0.001 for mm)", path_text)};
    return Error{ErrorCode::Invalid,
                 fmt::format("{}: a 16-bit depth image needs --depth-scale (metres per unit, e.g. 0.0002 for value/5000, 0.001 for mm), or --depth-format sun|nyu",
                             path_text)};
  }
  if (l.encoding == DepthEncoding::Sun) l.scale_m_per_unit = 0.001;
  if (l.encoding == DepthEncoding::Nyu) {
    // NYU Depth v2's depth (IR) camera; its colour is in another camera (no extrinsics known here).
    CameraIntrinsics nyu = plain_camera(582.6245, 582.6910, 313.0448, 238.4439);
    nyu.width = 640, nyu.height = 480;
    l.camera = nyu;
    l.camera_source = "NYU Depth v2 default";
    if (!options.camera) l.notes.push_back("camera: NYU Depth v2 IR default 582.6245/582.6910/313.0448/238.4439, no distortion (pass --camera or --intrinsics to change)");
  } else {
    CameraIntrinsics tum = tum_intrinsics();
    tum.width = tum.height = 0;  // from the images
    l.camera = tum;
    l.camera_source = "TUM RGB-D default";
    if (!options.camera)
      l.notes.push_back(fmt::format("camera: TUM default 525/525/319.5/239.5, no distortion, 0.4-8 m (pass --camera or --intrinsics to change){}",
                                     first_ext == ".pcd" ? "; the PCD's points are used as given" : ""));
  }
  if (!options.mount) l.notes.push_back("mount: identity, the camera is the robot (pass --mount or --robot to change)");
  return l;
}

// The formats, tried in this order: the first whose detect() holds opens the
// recording. A new format is one entry here and its list function.
struct FormatEntry {
  RecordingFormat format;
  bool (*detect)(const fs::path& path, bool folder);
  Expected<Listing> (*list)(const fs::path& path, bool folder, const std::string& path_text, const ReadOptions& options);
};

const std::vector<FormatEntry>& format_table() {
  static const std::vector<FormatEntry> table{
      {{"wpca", "WPCA", true, true, true, false, ".depth", ".rgb"}, [](const fs::path& p, bool folder) { return folder && is_file(p / "frames.json"); }, list_wpca},
      {{"tum", "TUM RGB-D", true, false, false, true, "", nullptr}, [](const fs::path& p, bool folder) { return folder && is_file(p / "depth.txt"); }, list_tum},
      {{"folder", "depth folder", false, false, false, false, nullptr, nullptr}, [](const fs::path&, bool folder) { return folder; }, list_images},
      {{"file", "depth file", false, false, false, false, nullptr, nullptr}, [](const fs::path&, bool folder) { return !folder; }, list_images},
  };
  return table;
}

}  // namespace

std::vector<RecordingFormat> recording_formats() {
  std::vector<RecordingFormat> out;
  for (const auto& e : format_table()) out.push_back(e.format);
  return out;
}

std::optional<DepthEncoding> parse_depth_encoding(const std::string& name) {
  if (name == "auto") return DepthEncoding::Auto;
  if (name == "png") return DepthEncoding::Png;
  if (name == "sun") return DepthEncoding::Sun;
  if (name == "nyu") return DepthEncoding::Nyu;
  return std::nullopt;
}

Eigen::Vector3d tum_accelerometer_to_camera(const Eigen::Vector3d& a) { return {-a.x(), -a.y(), a.z()}; }

Expected<RecordingReader> RecordingReader::open(const std::string& path_text, const ReadOptions& options) {
  RecordingReader r;
  r.path_ = path_text;
  r.options_ = options;
  if (options.range.stride == 0) return Error{ErrorCode::Invalid, fmt::format("{}: the frame stride must be at least 1", path_text)};
  const fs::path path(path_text);
  std::error_code ec;
  const bool folder = fs::is_directory(path, ec);
  if (!folder && !is_file(path)) return Error{ErrorCode::Io, fmt::format("{}: no such file or folder", path_text)};
  const FormatEntry* entry = nullptr;
  for (const auto& e : format_table())
    if (e.detect(path, folder)) {
      entry = &e;
      break;
    }
  r.format_ = &entry->format;  // "file" holds for every non-folder
  auto listing = entry->list(path, folder, path_text, options);
  if (!listing) return listing.error();
  r.items_ = std::move(listing->items);
  r.notes_ = std::move(listing->notes);
  r.scale_m_per_unit_ = listing->scale_m_per_unit;
  r.encoding_ = listing->encoding;
  r.camera_.source = std::move(listing->camera_source);
  std::optional<CameraIntrinsics> format_camera = listing->camera;  // what the format says, when it says
  bool needs_scale = listing->needs_scale;

  if (options.depth_scale_m_per_unit) {
    const double s = *options.depth_scale_m_per_unit;
    if (!std::isfinite(s) || s <= 0) return Error{ErrorCode::Invalid, fmt::format("{}: the depth scale must be a positive number of metres per unit, got {}", path_text, s)};
    if (r.format_->self_describing) needs_scale = true;  // the user's word over the format's
    r.scale_m_per_unit_ = s;
    if (r.encoding_ != DepthEncoding::Png && !r.format_->self_describing)
      r.notes_.push_back("depth: --depth-scale is ignored: this encoding fixes its unit");
  }
  if (r.format_->check_first_depth) needs_scale = true;

  // The camera: the caller's, else the format's.
  if (options.camera) {
    r.camera_ = *options.camera;
    auto checked = check_intrinsics(r.camera_.depth, r.camera_.source.empty() ? "the camera" : r.camera_.source, "", true);
    if (!checked) return checked.error();
  } else if (format_camera) {
    r.camera_.depth = *format_camera;
  }
  for (const auto& n : r.camera_.notes) r.notes_.push_back(n);
  if (options.range_m) {
    r.camera_.depth.min_range_m = options.range_m->first, r.camera_.depth.max_range_m = options.range_m->second;
    if (r.camera_.rgb) r.camera_.rgb->min_range_m = options.range_m->first, r.camera_.rgb->max_range_m = options.range_m->second;
  }
  r.registering_ = options.register_to_rgb && r.camera_.rgb && r.camera_.rgb_T_depth;
  if (r.camera_.rgb && !r.registering_)
    r.notes_.push_back("colour: not attached (it is in the separate RGB camera and the depth is not registered to it)");
  if (r.registering_) r.notes_.push_back(fmt::format("depth: registered into the RGB camera of {}", r.camera_.source));

  r.selected_ = select(r.items_.size(), options.range);
  if (!r.selected_.empty()) {
    // The first frame: its size completes a camera of unknown size, and its depth is checked against the scale.
    if (r.camera_.depth.width == 0 && !r.format_->camera_per_frame) {
      // Decode once without a size check to learn it.
      const Item& item = r.items_[r.selected_.front()];
      int w = 0, h = 0;
      if (extension(item.depth_path) == ".pcd") {
        auto pcd = read_pcd(item.depth_path);
        if (!pcd) return pcd.error();
        w = pcd->width, h = pcd->height;
      } else {
        auto bytes = detail::read_bytes(item.depth_path);
        if (!bytes) return bytes.error();
        auto image = r.encoding_ == DepthEncoding::Nyu   ? decode_nyu_pgm(*bytes, item.depth_path)
                     : r.encoding_ == DepthEncoding::Sun ? decode_sun_png(*bytes, item.depth_path)
                                                         : decode_depth_image(*bytes, r.scale_m_per_unit_, item.depth_path);
        if (!image) return image.error();
        w = image->width, h = image->height;
      }
      const bool default_camera = !options.camera;
      r.camera_.depth.width = w, r.camera_.depth.height = h;
      if (extension(item.depth_path) == ".pcd" && h == 1) {
        r.notes_.push_back(fmt::format("points: the PCD is unorganized ({} points in one row): pixel-based segmentation sees no neighbours", w));
      } else if (default_camera && (w != 640 || h != 480)) {
        r.camera_.depth.cx = (w - 1) / 2.0, r.camera_.depth.cy = (h - 1) / 2.0;
        r.notes_.push_back(fmt::format("camera: the images are {}x{}: principal point ({}, {}) assumed at the centre", w, h, r.camera_.depth.cx, r.camera_.depth.cy));
      }
    }
    // A camera of unknown size (--intrinsics) is checked again now that the size is known (|fx| <= 100 x width, ...).
    if (options.camera && r.camera_.depth.width > 0)
      if (auto checked = check_intrinsics(r.camera_.depth, r.camera_.source.empty() ? "the camera" : r.camera_.source, ""); !checked) return checked.error();
    if (r.camera_.rgb && r.camera_.rgb->width == 0) {
      r.camera_.rgb->width = r.camera_.depth.width, r.camera_.rgb->height = r.camera_.depth.height;
      r.notes_.push_back(fmt::format("camera: the RGB camera is taken to be {}x{} like the depth images", r.camera_.rgb->width, r.camera_.rgb->height));
    }
    auto first = r.decode(r.selected_.front());
    if (!first) return first.error();
    if (needs_scale && r.encoding_ != DepthEncoding::Nyu && r.encoding_ != DepthEncoding::Sun) {
      const double median = median_valid(first->depth_m);
      const double max_range = r.camera_.depth.max_range_m;
      if (std::isfinite(median) && (median < kMinPlausibleDepth_m || median > 3 * max_range))
        return Error{ErrorCode::Invalid, fmt::format("{}: median depth {:.4g} m at scale {} is implausible for a camera rated {}-{} m: check --depth-scale",
                                                     r.items_[r.selected_.front()].depth_path, median, r.scale_m_per_unit_, r.camera_.depth.min_range_m, max_range)};
    }
    r.first_ = std::move(*first);
  }
  r.output_camera_ = r.camera_;
  if (r.registering_) {
    r.output_camera_.depth = *r.camera_.rgb;
    r.output_camera_.rgb.reset();
    r.output_camera_.rgb_T_depth.reset();
  }
  return r;
}

Expected<DepthFrame> RecordingReader::decode(std::size_t index) const {
  const Item& item = items_[index];
  DepthFrame f;
  const bool pcd = extension(item.depth_path) == ".pcd";
  CameraIntrinsics camera = camera_.depth;
  if (format_->camera_per_frame && !options_.camera && item.camera) camera = *item.camera;
  if (options_.range_m) camera.min_range_m = options_.range_m->first, camera.max_range_m = options_.range_m->second;
  auto frame_error = [&](const Error& e) {
    if (format_->depth_error_field == nullptr) return e;
    return Error{e.code, fmt::format("{}{}: {}", item.where, format_->depth_error_field, e.message)};
  };
  std::vector<std::uint8_t> pcd_rgb;
  if (pcd) {
    auto cloud = read_pcd(item.depth_path);
    if (!cloud) return cloud.error();
    camera.width = cloud->width, camera.height = cloud->height;
    f.points_camera = std::move(cloud->points);
    f.depth_m.reserve(f.points_camera.size());
    for (const auto& p : f.points_camera) f.depth_m.push_back(std::isfinite(p.z()) && p.z() > 0 ? p.z() : NAN);
    pcd_rgb = std::move(cloud->rgb);
  } else {
    auto bytes = detail::read_bytes(item.depth_path);
    if (!bytes) return frame_error(bytes.error());
    if (format_->self_describing) {
      // The formats' PNGs: header checked against the camera before decoding.
      auto depth = decode_depth_png(*bytes, camera, scale_m_per_unit_, item.depth_path);
      if (!depth) return depth.error();
      f.depth_m = std::move(*depth);
    } else {
      auto image = encoding_ == DepthEncoding::Nyu   ? decode_nyu_pgm(*bytes, item.depth_path)
                   : encoding_ == DepthEncoding::Sun ? decode_sun_png(*bytes, item.depth_path)
                                                     : decode_depth_image(*bytes, scale_m_per_unit_, item.depth_path);
      if (!image) return image.error();
      if (image->width != camera.width || image->height != camera.height)
        return Error{ErrorCode::Invalid, fmt::format("{}: depth is {}x{}, the camera is {}x{}", item.depth_path, image->width, image->height, camera.width, camera.height)};
      f.depth_m = std::move(image->depth_m);
    }
  }
  f.camera = camera;
  if (registering_ && !pcd) {
    f.depth_m = register_depth(f.depth_m, camera, *camera_.rgb, *camera_.rgb_T_depth);
    f.camera = *camera_.rgb;
  }
  const bool colour_in_frame_camera = !camera_.rgb || registering_;
  if (!pcd_rgb.empty()) {
    f.rgb = std::move(pcd_rgb);
  } else if (!item.rgb_path.empty() && colour_in_frame_camera) {
    auto bytes = detail::read_bytes(item.rgb_path);
    if (!bytes)
      return format_->rgb_error_field != nullptr ? Error{bytes.error().code, fmt::format("{}{}: {}", item.where, format_->rgb_error_field, bytes.error().message)}
                                                 : bytes.error();
    auto rgb = decode_rgb_image(*bytes, f.camera.width, f.camera.height, item.rgb_path);
    if (!rgb) return rgb.error();
    f.rgb = std::move(*rgb);
  }
  f.timestamp_s = item.timestamp_s;
  f.accelerometer_camera_mps2 = item.accelerometer_camera_mps2;
  // The mount: the caller's, a robot file's, else the format's.
  const std::optional<Eigen::Isometry3d> mount = options_.mount ? options_.mount : camera_.robot_T_camera;
  f.robot_T_camera = mount ? *mount : item.robot_T_camera;
  if (item.world_T_robot) {
    f.has_true_pose = true;
    // TUM and pose.txt give the camera's pose: with a mount, the robot is where the camera pose puts it.
    f.world_T_robot = format_->poses_of_robot || !mount ? *item.world_T_robot : Eigen::Isometry3d(*item.world_T_robot * mount->inverse());
  }
  return f;
}

Expected<std::optional<DepthFrame>> RecordingReader::next() {
  if (position_ >= selected_.size()) return std::optional<DepthFrame>{};
  if (position_ == 0 && first_) {
    ++position_;
    std::optional<DepthFrame> out = std::move(first_);
    first_.reset();
    return out;
  }
  auto f = decode(selected_[position_]);
  if (!f) return f.error();
  ++position_;
  return std::optional<DepthFrame>(std::move(*f));
}

std::string RecordingReader::describe() const {
  std::string which;
  if (selected_.size() == items_.size()) which = "all frames";
  else if (selected_.empty()) which = "no frames";
  else if (selected_.size() == 1) which = fmt::format("frame {}", selected_.front());
  else which = fmt::format("frames {}..{} step {}", selected_.front(), selected_.back(), selected_[1] - selected_[0]);
  return fmt::format("recording {} ({}): {}, {} of {}; camera {} ({})", path_, format_->kind, which, selected_.size(), items_.size(), camera_text(output_camera_.depth),
                     camera_.source);
}

}  // namespace wpca::robot
