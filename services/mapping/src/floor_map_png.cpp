// write_png: OpenCV stays in here (floor_map.hpp includes none of it).
#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "wpca/mapping/floor_map.hpp"

namespace wpca::mapping {

Expected<std::monostate> FloorMap::write_png(const std::string& path, const PngOverlay& overlay) const {
  const Eigen::AlignedBox2d box = bounds();
  if (box.isEmpty()) return Error(ErrorCode::Invalid, "the floor map is empty: there is no picture to write to " + path);
  const int scale = std::clamp(overlay.px_per_cell, 1, 64);
  const int x0 = static_cast<int>(std::lround(box.min().x() / cell_m_)), y0 = static_cast<int>(std::lround(box.min().y() / cell_m_));
  const int w = static_cast<int>(std::lround(box.sizes().x() / cell_m_)), h = static_cast<int>(std::lround(box.sizes().y() / cell_m_));
  cv::Mat image(h * scale, w * scale, CV_8UC3);
  for (int row = 0; row < h; ++row)  // north (the largest y) up
    for (int col = 0; col < w; ++col) {
      const Occupancy o = classify(value(x0 + col, y0 + h - 1 - row));
      const auto grey = static_cast<unsigned char>(o == Occupancy::Occupied ? 0 : o == Occupancy::Free ? 255 : 160);
      image(cv::Rect(col * scale, row * scale, scale, scale)).setTo(cv::Scalar(grey, grey, grey));
    }
  const auto pixel = [&](const Eigen::Vector2d& xy) {
    return cv::Point(static_cast<int>(std::lround((xy.x() / cell_m_ - x0) * scale)),
                     static_cast<int>(std::lround((y0 + h - xy.y() / cell_m_) * scale)));
  };
  for (std::size_t i = 1; i < overlay.path_xy.size(); ++i)
    if (overlay.path_xy[i - 1].allFinite() && overlay.path_xy[i].allFinite())
      cv::line(image, pixel(overlay.path_xy[i - 1]), pixel(overlay.path_xy[i]), cv::Scalar(200, 80, 0), std::max(1, scale / 2), cv::LINE_AA);
  for (const auto& m : overlay.marks_xy)
    if (m.allFinite()) cv::circle(image, pixel(m), std::max(2, scale), cv::Scalar(0, 0, 230), cv::FILLED, cv::LINE_AA);
  try {
    if (!cv::imwrite(path, image)) return Error(ErrorCode::Io, "cannot write the floor map picture " + path);
  } catch (const cv::Exception& e) {  // an unknown extension, a bad path
    return Error(ErrorCode::Io, "cannot write the floor map picture " + path + ": " + e.what());
  }
  return std::monostate{};
}

}  // namespace wpca::mapping
