#include "wpca/robot/recording.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace wpca::robot {

namespace fs = std::filesystem;

namespace {

nlohmann::json pose_json(const Eigen::Isometry3d& pose) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(pose.matrix()(r, c));
  return m;
}

std::optional<Eigen::Isometry3d> pose_from_json(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 16) return std::nullopt;
  Eigen::Isometry3d pose;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      if (!j[static_cast<std::size_t>(r * 4 + c)].is_number()) return std::nullopt;
      pose.matrix()(r, c) = j[static_cast<std::size_t>(r * 4 + c)].get<double>();
    }
  return pose;
}

nlohmann::json camera_json(const CameraIntrinsics& c) {
  return {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy},
          {"distortion", {c.k1, c.k2, c.p1, c.p2, c.k3}}, {"min_range_m", c.min_range_m}, {"max_range_m", c.max_range_m}};
}

Expected<CameraIntrinsics> camera_from_json(const nlohmann::json& j) {
  CameraIntrinsics c;
  try {
    c.width = j.at("width").get<int>();
    c.height = j.at("height").get<int>();
    c.fx = j.at("fx").get<double>();
    c.fy = j.at("fy").get<double>();
    c.cx = j.at("cx").get<double>();
    c.cy = j.at("cy").get<double>();
    const auto& d = j.at("distortion");
    c.k1 = d.at(0).get<double>(), c.k2 = d.at(1).get<double>(), c.p1 = d.at(2).get<double>(), c.p2 = d.at(3).get<double>(),
    c.k3 = d.at(4).get<double>();
    c.min_range_m = j.value("min_range_m", c.min_range_m);
    c.max_range_m = j.value("max_range_m", c.max_range_m);
  } catch (const nlohmann::json::exception& e) {
    return Error{fmt::format("camera: {}", e.what())};
  }
  if (c.width <= 0 || c.height <= 0 || c.width > 8192 || c.height > 8192 || !(c.fx > 0) || !(c.fy > 0))
    return Error{fmt::format("camera: implausible size {}x{} or focal length", c.width, c.height)};
  return c;
}

Expected<std::vector<float>> read_depth_png(const fs::path& path, const CameraIntrinsics& camera, double metres_per_unit) {
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_ANYDEPTH);
  if (image.empty()) return Error{fmt::format("{}: cannot read the depth image", path.string())};
  if (image.type() != CV_16UC1) return Error{fmt::format("{}: depth must be a 16-bit single-channel PNG", path.string())};
  if (image.cols != camera.width || image.rows != camera.height)
    return Error{fmt::format("{}: depth is {}x{}, the camera is {}x{}", path.string(), image.cols, image.rows, camera.width, camera.height)};
  std::vector<float> depth(static_cast<std::size_t>(image.total()));
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) {
      const std::uint16_t raw = image.at<std::uint16_t>(v, u);
      depth[static_cast<std::size_t>(v * image.cols + u)] = raw == 0 ? NAN : static_cast<float>(raw * metres_per_unit);
    }
  return depth;
}

std::vector<std::uint8_t> read_rgb_png(const fs::path& path, int width, int height) {
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty() || bgr.cols != width || bgr.rows != height) return {};
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width * height * 3));
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const auto& p = bgr.at<cv::Vec3b>(v, u);
      const auto i = static_cast<std::size_t>((v * width + u) * 3);
      rgb[i] = p[2], rgb[i + 1] = p[1], rgb[i + 2] = p[0];
    }
  return rgb;
}

// "timestamp path" lines of a TUM list file, comments skipped.
std::vector<std::pair<double, std::string>> read_tum_list(const fs::path& path) {
  std::vector<std::pair<double, std::string>> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double t;
    std::string rest;
    if (fields >> t >> rest) out.emplace_back(t, rest);
  }
  return out;
}

Expected<std::vector<DepthFrame>> read_tum(const fs::path& folder) {
  const CameraIntrinsics camera = tum_intrinsics();
  std::vector<std::pair<double, Eigen::Isometry3d>> truth;
  {
    std::ifstream in(folder / "groundtruth.txt");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream f(line);
      double t, x, y, z, qx, qy, qz, qw;
      if (!(f >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) continue;
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      pose.translation() = Eigen::Vector3d(x, y, z);
      truth.emplace_back(t, pose);
    }
  }
  std::vector<DepthFrame> frames;
  for (const auto& [t, name] : read_tum_list(folder / "depth.txt")) {
    auto depth = read_depth_png(folder / name, camera, 1.0 / 5000.0);  // TUM: metres = value / 5000
    if (!depth) return depth.error();
    DepthFrame frame;
    frame.camera = camera;
    frame.depth_m = std::move(*depth);
    frame.timestamp_s = t;
    // Ground truth is the camera's pose: the "robot" here is the camera itself.
    frame.robot_T_camera = Eigen::Isometry3d::Identity();
    double best = 0.02;  // TUM's association rule: nearest pose within 20 ms
    for (const auto& [tp, pose] : truth)
      if (std::abs(tp - t) <= best) {
        best = std::abs(tp - t);
        frame.world_T_robot = pose;
        frame.has_true_pose = true;
      }
    frames.push_back(std::move(frame));
  }
  if (frames.empty()) return Error{fmt::format("{}: depth.txt lists no frames", folder.string())};
  return frames;
}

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
  if (ec) return Error{fmt::format("{}: cannot create the recording folder: {}", folder_name, ec.message())};
  nlohmann::json doc;
  doc["format"] = "wpca-recording-1";
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const DepthFrame& f = frames[i];
    if (f.depth_m.size() != f.pixels()) return Error{fmt::format("frame {}: depth has {} values for {} pixels", i, f.depth_m.size(), f.pixels())};
    cv::Mat depth(f.camera.height, f.camera.width, CV_16UC1);
    for (int v = 0; v < f.camera.height; ++v)
      for (int u = 0; u < f.camera.width; ++u) {
        const float d = f.depth(u, v);
        const double mm = std::round(static_cast<double>(d) * 1000.0);
        depth.at<std::uint16_t>(v, u) = std::isfinite(d) && mm > 0 && mm < 65535 ? static_cast<std::uint16_t>(mm) : 0;
      }
    const std::string depth_name = fmt::format("depth/{:06d}.png", i);
    if (!cv::imwrite((folder / depth_name).string(), depth)) return Error{fmt::format("{}: cannot write {}", folder_name, depth_name)};
    nlohmann::json entry{{"index", i}, {"timestamp", f.timestamp_s}, {"depth", depth_name}, {"camera", camera_json(f.camera)},
                         {"robot_T_camera", pose_json(f.robot_T_camera)},
                         {"world_T_robot", f.has_true_pose ? pose_json(f.world_T_robot) : nlohmann::json(nullptr)}};
    if (f.rgb.size() == f.pixels() * 3) {
      cv::Mat bgr(f.camera.height, f.camera.width, CV_8UC3);
      for (std::size_t p = 0; p < f.pixels(); ++p)
        bgr.at<cv::Vec3b>(static_cast<int>(p) / f.camera.width, static_cast<int>(p) % f.camera.width) =
            cv::Vec3b(f.rgb[3 * p + 2], f.rgb[3 * p + 1], f.rgb[3 * p]);
      const std::string rgb_name = fmt::format("rgb/{:06d}.png", i);
      if (!cv::imwrite((folder / rgb_name).string(), bgr)) return Error{fmt::format("{}: cannot write {}", folder_name, rgb_name)};
      entry["rgb"] = rgb_name;
    }
    list.push_back(std::move(entry));
  }
  doc["frames"] = std::move(list);
  std::ofstream out(folder / "frames.json");
  out << doc.dump(1) << "\n";
  if (!out) return Error{fmt::format("{}: cannot write frames.json", folder_name)};
  return frames.size();
}

Expected<std::vector<DepthFrame>> read_recording(const std::string& folder_name) {
  const fs::path folder(folder_name);
  if (!fs::is_directory(folder)) return Error{fmt::format("{}: not a folder", folder_name)};
  if (!fs::exists(folder / "frames.json") && fs::exists(folder / "depth.txt")) return read_tum(folder);
  std::ifstream in(folder / "frames.json");
  if (!in) return Error{fmt::format("{}: no frames.json (a WPCA recording) or depth.txt (a TUM RGB-D folder)", folder_name)};
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json doc = nlohmann::json::parse(text.str(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("frames") || !doc["frames"].is_array())
    return Error{fmt::format("{}/frames.json: not a WPCA recording (needs a \"frames\" array)", folder_name)};
  std::vector<DepthFrame> frames;
  for (const auto& entry : doc["frames"]) {
    const std::string where = fmt::format("{}/frames.json frame {}", folder_name, frames.size());
    if (!entry.is_object() || !entry.contains("depth") || !entry["depth"].is_string() || !entry.contains("camera"))
      return Error{where + ": needs \"depth\" and \"camera\""};
    auto camera = camera_from_json(entry["camera"]);
    if (!camera) return Error{where + ": " + camera.error().message};
    DepthFrame f;
    f.camera = *camera;
    auto depth = read_depth_png(folder / entry["depth"].get<std::string>(), f.camera, 0.001);
    if (!depth) return depth.error();
    f.depth_m = std::move(*depth);
    if (entry.contains("rgb") && entry["rgb"].is_string())
      f.rgb = read_rgb_png(folder / entry["rgb"].get<std::string>(), f.camera.width, f.camera.height);
    f.timestamp_s = entry.value("timestamp", 0.0);
    if (auto mount = pose_from_json(entry.value("robot_T_camera", nlohmann::json()))) f.robot_T_camera = *mount;
    if (auto truth = pose_from_json(entry.value("world_T_robot", nlohmann::json()))) {
      f.world_T_robot = *truth;
      f.has_true_pose = true;
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

}  // namespace wpca::robot
