// libFuzzer target for recordings: the fuzz input is a frames.json, a NUL
// byte, then the bytes of a PNG that every frame uses as its depth and its
// colour image. Runs the reader's in-memory pieces (parse_frames_json,
// decode_depth_png, decode_rgb_png), which read_recording is made of. Any
// input must give frames or an Error: no exception, crash or sanitizer report.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "wpca/robot/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t split = input.find('\0');
  const std::string_view json = input.substr(0, split);
  const std::string_view png = split == std::string_view::npos ? std::string_view() : input.substr(split + 1);
  auto entries = wpca::robot::parse_frames_json(json, "fuzz/frames.json");
  if (!entries) {
    if (entries.error().message.find('\n') != std::string::npos) {
      std::fprintf(stderr, "multi-line error: %s\n", entries.error().message.c_str());
      std::abort();
    }
    return 0;
  }
  for (std::size_t i = 0; i < entries->size() && i < 4; ++i) {
    const auto& e = (*entries)[i];
    auto depth = wpca::robot::decode_depth_png(png, e.camera, 0.001, "fuzz/depth.png");
    if (depth && depth->size() != static_cast<std::size_t>(e.camera.width) * static_cast<std::size_t>(e.camera.height)) std::abort();
    auto rgb = wpca::robot::decode_rgb_png(png, e.camera.width, e.camera.height, "fuzz/rgb.png");
    if (rgb && rgb->size() != static_cast<std::size_t>(e.camera.width) * static_cast<std::size_t>(e.camera.height) * 3) std::abort();
  }
  return 0;
}
