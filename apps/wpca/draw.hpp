#pragma once
// A picture of what perception found: every plane pixel coloured over the
// frame (one palette colour per plane), cylinders amber and hatched, bounded
// lines red as their segments (unbounded ones are not drawn), and the world
// frame's axes projected into the image.
#include <string>

#include "wpca/perception/types.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::app {
bool draw_wp_set(const robot::DepthFrame& frame, const wp::WpSet& set, const std::string& png_path);
}
