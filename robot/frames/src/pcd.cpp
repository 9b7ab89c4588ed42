// PCL stays in this file (STYLE §10: a value-returning façade).
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "wpca/robot/decoders.hpp"

namespace wpca::robot {

namespace {

template <typename PointT>
Expected<pcl::PointCloud<PointT>> load(const std::string& path) {
  pcl::PointCloud<PointT> cloud;
  if (pcl::io::loadPCDFile<PointT>(path, cloud) != 0)
    return Error{ErrorCode::Parse, fmt::format("{}: PCL cannot read the PCD file (corrupt, truncated or not a PCD)", path)};
  return cloud;
}

}  // namespace

Expected<PointCloudImage> read_pcd(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Error{ErrorCode::Io, fmt::format("{}: no such file", path)};
  // Errors come back as values, not as PCL's prints; the caller's verbosity is restored after.
  struct Quiet {
    pcl::console::VERBOSITY_LEVEL before = pcl::console::getVerbosityLevel();
    Quiet() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }
    ~Quiet() { pcl::console::setVerbosityLevel(before); }
    Quiet(const Quiet&) = delete;
    Quiet& operator=(const Quiet&) = delete;
  } quiet;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0, type = 0;
  unsigned int offset = 0;
  pcl::PCDReader reader;
  if (reader.readHeader(path, header, origin, orientation, version, type, offset) != 0)
    return Error{ErrorCode::Parse, fmt::format("{}: not a PCD file (PCL cannot read its header)", path)};
  bool has_x = false, has_y = false, has_z = false, has_rgb = false;
  for (const auto& f : header.fields) {
    has_x = has_x || f.name == "x", has_y = has_y || f.name == "y", has_z = has_z || f.name == "z";
    has_rgb = has_rgb || f.name == "rgb" || f.name == "rgba";
  }
  if (!has_x || !has_y || !has_z) return Error{ErrorCode::Invalid, fmt::format("{}: the PCD has no x, y and z fields", path)};
  if (header.width == 0 || header.height == 0 || static_cast<std::uint64_t>(header.width) * header.height > 8192ull * 8192ull)
    return Error{ErrorCode::Invalid, fmt::format("{}: WIDTH {} x HEIGHT {} points: must be 1 to 8192 x 8192", path, header.width, header.height)};
  PointCloudImage out;
  out.width = static_cast<int>(header.width), out.height = static_cast<int>(header.height);
  if (has_rgb) {
    auto cloud = load<pcl::PointXYZRGB>(path);
    if (!cloud) return cloud.error();
    for (const auto& p : cloud->points) {
      out.points.emplace_back(p.x, p.y, p.z);
      out.rgb.insert(out.rgb.end(), {p.r, p.g, p.b});
    }
  } else {
    auto cloud = load<pcl::PointXYZ>(path);
    if (!cloud) return cloud.error();
    for (const auto& p : cloud->points) out.points.emplace_back(p.x, p.y, p.z);
  }
  if (out.points.size() != static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height))
    return Error{ErrorCode::Invalid, fmt::format("{}: {} points for WIDTH {} x HEIGHT {}", path, out.points.size(), out.width, out.height)};
  for (auto& p : out.points)
    if (!p.allFinite()) p = Eigen::Vector3f::Constant(NAN);
  return out;
}

}  // namespace wpca::robot
