#include "draw.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace wpca::app {

namespace {
const cv::Vec3b kPalette[] = {{60, 180, 75}, {230, 25, 75}, {0, 130, 200}, {245, 130, 48}, {145, 30, 180},
                              {70, 240, 240}, {240, 50, 230}, {210, 245, 60}, {250, 190, 190}, {0, 128, 128}};

// Robot-frame points into pixels, with the camera's distortion.
std::vector<cv::Point2f> project(const robot::DepthFrame& f, const std::vector<Eigen::Vector3d>& robot_points) {
  const Eigen::Isometry3d camera_T_robot = f.robot_T_camera.inverse();
  std::vector<cv::Point3f> camera_points;
  for (const auto& p : robot_points) {
    const Eigen::Vector3d c = camera_T_robot * p;
    camera_points.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(std::max(c.z(), 1e-3)));
  }
  std::vector<cv::Point2f> pixels;
  if (camera_points.empty()) return pixels;
  const auto& k = f.camera;
  cv::projectPoints(camera_points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Matx33d(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1),
                    cv::Vec<double, 5>(k.k1, k.k2, k.p1, k.p2, k.k3), pixels);
  return pixels;
}
}  // namespace

bool draw_wp_set(const robot::DepthFrame& f, const wp::WpSet& set, const std::string& png_path) {
  const int w = f.camera.width, h = f.camera.height;
  cv::Mat image(h, w, CV_8UC3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const auto i = static_cast<std::size_t>(v * w + u);
      if (f.rgb.size() == 3 * f.pixels()) {
        image.at<cv::Vec3b>(v, u) = cv::Vec3b(f.rgb[3 * i + 2], f.rgb[3 * i + 1], f.rgb[3 * i]);
      } else {
        const float d = f.depth_m[i];
        const auto g = static_cast<std::uint8_t>(std::isfinite(d) ? std::clamp(255.0f - d * 50.0f, 0.0f, 255.0f) : 0.0f);
        image.at<cv::Vec3b>(v, u) = cv::Vec3b(g, g, g);
      }
    }
  for (std::size_t p = 0; p < set.planes.size(); ++p) {
    const cv::Vec3b colour = kPalette[p % 10];
    for (int i : set.planes[p].pixels) {
      if (i < 0 || static_cast<std::size_t>(i) >= f.pixels()) continue;
      cv::Vec3b& px = image.at<cv::Vec3b>(i / w, i % w);
      for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>((px[c] + 2 * colour[c]) / 3);
    }
  }
  // Cylinders: a colour no plane uses, hatched (every other diagonal darker) to tell them from planes.
  const cv::Vec3b kCylinderColour{0, 215, 255};  // BGR: amber
  for (const auto& cyl : set.cylinders)
    for (int i : cyl.pixels) {
      if (i < 0 || static_cast<std::size_t>(i) >= f.pixels()) continue;
      const int u = i % w, v = i / w;
      const bool stripe = ((u + v) / 4) % 2 == 0;
      cv::Vec3b& px = image.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>((px[c] + (stripe ? 3 : 1) * kCylinderColour[c]) / 4);
    }
  const Eigen::Isometry3d camera_T_robot = f.robot_T_camera.inverse();
  constexpr double kNear_m = 0.2;  // lines and axes are drawn only this far in front of the camera
  auto in_front = [&](const Eigen::Vector3d& p) { return (camera_T_robot * p).z() > kNear_m; };
  // Bounded lines as their segment, clipped to z > kNear_m in the camera; an
  // unbounded line (no inliers near it) is not drawn: across the image it
  // would only mislead.
  for (const auto& line : set.lines) {
    if (!line.bounded) continue;
    Eigen::Vector3d a = line.start(), b = line.end();
    const double za = (camera_T_robot * a).z(), zb = (camera_T_robot * b).z();
    if (za <= kNear_m && zb <= kNear_m) continue;
    if (za <= kNear_m) a = a + (b - a) * ((kNear_m + 1e-6 - za) / (zb - za));
    else if (zb <= kNear_m) b = b + (a - b) * ((kNear_m + 1e-6 - zb) / (za - zb));
    // Sampled, so that the camera's distortion bends the segment as it bends the image.
    std::vector<Eigen::Vector3d> samples;
    const int n = std::max(2, static_cast<int>((b - a).norm() / 0.05) + 1);
    for (int k = 0; k <= n; ++k) samples.push_back(a + (b - a) * (static_cast<double>(k) / n));
    const auto px = project(f, samples);
    for (std::size_t i = 1; i < px.size(); ++i) cv::line(image, px[i - 1], px[i], cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
  }
  if (set.world_frame) {
    const auto& t = set.world_frame->robot_T_world;
    const Eigen::Vector3d o = t.translation();
    const std::vector<Eigen::Vector3d> axes{o, o + 0.5 * t.linear().col(0), o + 0.5 * t.linear().col(1), o + 0.5 * t.linear().col(2)};
    if (in_front(o)) {
      const auto px = project(f, axes);
      const cv::Scalar colours[] = {cv::Scalar(0, 0, 255), cv::Scalar(0, 255, 0), cv::Scalar(255, 0, 0)};
      for (int a = 0; a < 3; ++a) cv::arrowedLine(image, px[0], px[static_cast<std::size_t>(a + 1)], colours[a], 2, cv::LINE_AA, 0, 0.15);
      cv::circle(image, px[0], 5, cv::Scalar(0, 255, 255), cv::FILLED);
    }
  }
  return cv::imwrite(png_path, image);
}

}  // namespace wpca::app
