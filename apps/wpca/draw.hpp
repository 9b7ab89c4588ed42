#pragma once
// A picture of what perception found: planes coloured over the frame, lines
// and the world frame's axes projected into the image.
#include <string>

#include "wpca/perception/types.hpp"
#include "wpca/robot/frame.hpp"

namespace wpca::app {
bool draw_wp_set(const robot::DepthFrame& frame, const perception::WpSet& set, const std::string& png_path);
}
