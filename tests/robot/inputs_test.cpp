// Cameras and recordings a user already has (issue 9 §1): camera files,
// decoders, registration and the streaming reader, on real data made by
// others (../shared/data, see its README.md). Expected values are computed
// here from the raw bytes and the formulas of each data set's README, not by
// the code under test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "wpca/robot/camera_file.hpp"
#include "wpca/robot/decoders.hpp"
#include "wpca/robot/reader.hpp"
#include "wpca/robot/recording.hpp"

namespace wpca::robot {
namespace {

namespace fs = std::filesystem;

// ../shared/data beside the repository, or $WPCA_SHARED_DATA; a missing folder fails the test.
std::string data(const std::string& relative) {
  const char* env = std::getenv("WPCA_SHARED_DATA");
  const std::string path = std::string(env && *env ? env : WPCA_SHARED_DATA) + "/" + relative;
  if (!fs::exists(path)) ADD_FAILURE() << "missing test data " << path << " (../shared/data)";
  return path;
}

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("wpca_inputs_" + name + "_" + std::to_string(::getpid()) + "_" +
                                           ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] const fs::path& path() const { return path_; }
  [[nodiscard]] std::string file(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name, std::ios::binary) << text;
    return (path_ / name).string();
  }

 private:
  fs::path path_;
};

std::vector<DepthFrame> drain(RecordingReader& reader) {
  std::vector<DepthFrame> out;
  while (true) {
    auto f = reader.next();
    if (!f) {
      ADD_FAILURE() << f.error().message;
      break;
    }
    if (!*f) break;
    out.push_back(std::move(**f));
  }
  return out;
}

std::size_t finite_count(const std::vector<float>& v) {
  return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [](float d) { return std::isfinite(d); }));
}

// ------------------------------------------------------------ cameras ----

TEST(CameraFile, RosCameraInfoYamlWithoutHeader) {
  TempDir dir("ros");
  const std::string path = dir.file("cam.yaml",
                                    "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
                                    "  data: [517.3, 0, 318.6, 0, 516.5, 255.3, 0, 0, 1]\ndistortion_model: plumb_bob\n"
                                    "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.2624, -0.9531, -0.0054, 0.0026, 1.1633]\n");
  auto c = load_camera_file(path);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->depth.width, 640);
  EXPECT_EQ(c->depth.height, 480);
  EXPECT_DOUBLE_EQ(c->depth.fx, 517.3);
  EXPECT_DOUBLE_EQ(c->depth.fy, 516.5);
  EXPECT_DOUBLE_EQ(c->depth.cx, 318.6);
  EXPECT_DOUBLE_EQ(c->depth.cy, 255.3);
  EXPECT_DOUBLE_EQ(c->depth.k3, 1.1633);
  EXPECT_FALSE(c->rgb);
}

TEST(CameraFile, CameraInfoDumpWithoutDistortion) {
  TempDir dir("dump");
  const std::string path = dir.file("info.yml",
                                    "header:\n  seq: 0\n  frame_id: \"camera\"\nheight: 424\nwidth: 512\n"
                                    "K: [362.3, 0.0, 260.1, 0.0, 362.5, 205.9, 0.0, 0.0, 1.0]\n---\n");
  auto c = load_camera_file(path);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->depth.width, 512);
  EXPECT_EQ(c->depth.height, 424);
  EXPECT_DOUBLE_EQ(c->depth.fy, 362.5);
  EXPECT_FALSE(c->depth.distorted());
}

TEST(CameraFile, ErrorsNameTheFileAndTheField) {
  TempDir dir("errors");
  auto error = [&](const std::string& name, const std::string& text) {
    const std::string path = dir.file(name, text);
    auto c = load_camera_file(path);
    EXPECT_FALSE(c) << name;
    return c ? std::string() : c.error().message;
  };
  const std::string head = "image_width: 640\nimage_height: 480\n";
  const std::string cam = (dir.path() / "cam.yaml").string();
  EXPECT_EQ(error("cam.yaml", head + "camera_matrix: {rows: 2, cols: 2, data: [1, 2, 3, 4]}\n"),
            cam + ": camera_matrix.data must be 9 numbers (a 3x3 camera matrix), got 4");
  EXPECT_EQ(error("cam.yaml", head).rfind(cam + ": camera_matrix is missing", 0), 0u);
  EXPECT_EQ(error("cam.yaml", "image_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1, 0, 1, 0, 1, 1, 0, 0, 1]}\n"),
            cam + ": image_width is missing (it must be a positive integer)");
  EXPECT_EQ(error("cam.yaml", "image_width: -640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, data: [1, 0, 1, 0, 1, 1, 0, 0, 1]}\n"),
            cam + ": image_width must be a positive integer (at most 8192), got -640");
  EXPECT_EQ(error("cam.yaml", head + "camera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 0, 240, 0, 0, 1]}\n"),
            cam + ": camera_matrix.data[4] (fy) must be a nonzero number, got 0");
  EXPECT_EQ(error("cam.yaml", head + "camera_matrix: {rows: 3, cols: 3, data: [.nan, 0, 320, 0, 500, 240, 0, 0, 1]}\n")
                .rfind(cam + ": camera_matrix.data[0] must be a finite number, got ", 0),
            0u);
  EXPECT_EQ(error("cam.yaml", head + "camera_matrix: {rows: 3, cols: 3, data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}\ndistortion_coefficients: {data: [1, 2]}\n"),
            cam + ": distortion_coefficients.data must be 4 or 5 numbers (k1, k2, p1, p2[, k3]), got 2");
  const std::string xml = (dir.path() / "calib.xml").string();
  EXPECT_EQ(error("calib.xml", "<?xml version=\"1.0\"?>\n<opencv_storage>\n<IR_intrinsic_params type_id=\"opencv-matrix\"><rows>3</rows><cols>3</cols>"
                               "<dt>d</dt><data>575 0 315 0 576 230 0 0 1</data></IR_intrinsic_params>\n<Rotation type_id=\"opencv-matrix\"><rows>3</rows>"
                               "<cols>3</cols><dt>d</dt><data>1 0 0 0 1 0 0 0 1</data></Rotation>\n</opencv_storage>\n"),
            xml + ": Translation is missing (Rotation is given: the IR->RGB extrinsics need both)");
  EXPECT_EQ(error("cam.txt", "").rfind((dir.path() / "cam.txt").string() + ": unknown camera file type", 0), 0u);
  EXPECT_EQ(error("missing.yaml", "").empty(), false);
  // A robot file: the depth sensor's fields, with the line.
  const std::string wp = error("r.wp", "robot r {\n  sensor k : depth {\n    size: 512 x 424;\n    fx: 362;\n    fy: 0;\n    cx: 260;\n    cy: 206;\n  }\n}\n");
  EXPECT_NE(wp.find("r.wp: sensor k fy must be nonzero"), std::string::npos) << wp;
  const std::string wp2 = error("r2.wp", "robot r {\n  sensor k : depth {\n    size: 512 x 424;\n    fx: 362;\n    cx: 260;\n    cy: 206;\n  }\n}\n");
  EXPECT_NE(wp2.find("r2.wp: sensor k.fy is missing"), std::string::npos) << wp2;
}

TEST(CameraFile, CapeCalibrationGivesBothCamerasAndTheExtrinsicsInMetres) {
  auto c = load_camera_file(data("cape_tunnel_kinect1/calib_params.xml"));
  ASSERT_TRUE(c) << c.error().message;
  // README: IR K (575.927, 576.408, 315.150, 230.586), RGB K (548.867, 549.584, 316.497, 229.239), t (mm) 11.50, 35.14, 21.89.
  EXPECT_NEAR(c->depth.fx, 575.927, 1e-3);
  EXPECT_NEAR(c->depth.cy, 230.586, 1e-3);
  EXPECT_EQ(c->depth.width, 0);  // the file gives no size
  ASSERT_TRUE(c->rgb);
  EXPECT_NEAR(c->rgb->fx, 548.867, 1e-3);
  EXPECT_NEAR(c->rgb->cx, 316.497, 1e-3);
  EXPECT_TRUE(c->rgb->distorted());
  ASSERT_TRUE(c->rgb_T_depth);
  EXPECT_NEAR(c->rgb_T_depth->translation().x(), 0.011498, 1e-5);
  EXPECT_NEAR(c->rgb_T_depth->translation().y(), 0.035139, 1e-5);
  EXPECT_NEAR(c->rgb_T_depth->translation().z(), 0.021887, 1e-5);
  EXPECT_NEAR(c->rgb_T_depth->linear()(0, 1), -1.1131100247700660e-02, 1e-12);
}

TEST(CameraFile, RobotFileGivesTheSensorAndItsMount) {
  auto c = load_camera_file(std::string(WPCA_SOURCE_DIR) + "/examples/robots/symmbot.wp");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->depth.width, 512);
  EXPECT_EQ(c->depth.height, 424);
  EXPECT_DOUBLE_EQ(c->depth.fx, 362.3099);
  EXPECT_DOUBLE_EQ(c->depth.k3, 0.1059);
  EXPECT_DOUBLE_EQ(c->depth.max_range_m, 4.5);
  ASSERT_TRUE(c->robot_T_camera);
  EXPECT_TRUE(c->robot_T_camera->isApprox(kinect_mount(), 1e-9));
}

TEST(CameraFlags, ParseAndExplain) {
  auto k = parse_intrinsics("481.2,-480,319.5,239.5");
  ASSERT_TRUE(k) << k.error().message;
  EXPECT_DOUBLE_EQ(k->fy, -480.0);
  EXPECT_EQ(k->width, 0);
  EXPECT_FALSE(parse_intrinsics("1,2,3"));
  EXPECT_EQ(parse_intrinsics("0,1,2,3").error().message, "intrinsics fx and fy must be nonzero (negative is allowed), got \"0,1,2,3\"");
  EXPECT_FALSE(parse_intrinsics("1,nan,2,3"));
  EXPECT_FALSE(parse_intrinsics("1,2,3,4x"));
  auto s = parse_size("640x480");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->first, 640);
  EXPECT_EQ(s->second, 480);
  EXPECT_FALSE(parse_size("640x"));
  EXPECT_FALSE(parse_size("-640x480"));
  EXPECT_EQ(parse_size("0x480").error().message, "size must be WIDTHxHEIGHT in pixels (positive integers, at most 8192), e.g. 640x480, got \"0x480\"");
  auto d = parse_distortion("0.1,-0.2,0.001,0.002,0.3");
  ASSERT_TRUE(d);
  EXPECT_DOUBLE_EQ((*d)[4], 0.3);
  EXPECT_FALSE(parse_distortion("0.1,0.2"));
  auto r = parse_range("0.4,8");
  ASSERT_TRUE(r);
  EXPECT_DOUBLE_EQ(r->second, 8.0);
  EXPECT_FALSE(parse_range("8,0.4"));
  auto m = parse_mount("rot_x(-117.864 deg) then translate(0, 0.2032 m, 0.82 m)");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_TRUE(m->isApprox(kinect_mount(), 1e-9));
  EXPECT_FALSE(parse_mount("rot_q(3)"));
  EXPECT_FALSE(parse_mount("translate(1, 2"));
}

TEST(CameraFlags, ImplausibleIntrinsicsAreRefusedNamingTheField) {
  // Issue 19: --intrinsics 1e308,1e308,1e308,1e308 was accepted.
  auto huge = parse_intrinsics("1e308,1e308,1e308,1e308");
  ASSERT_TRUE(huge);  // finite numbers: the plausibility is check_intrinsics'
  auto r = check_intrinsics(*huge, "--intrinsics", "", true);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("--intrinsics fx 1e+308 is implausible"), std::string::npos) << r.error().message;
  // With the size known: |fx| at most 100 x the width, |fy| 100 x the height.
  CameraIntrinsics c = plain_camera(481.2, -480.0, 319.5, 239.5);
  c.width = 640, c.height = 480;
  EXPECT_TRUE(check_intrinsics(c, "cam", ""));
  c.fx = 64001;
  r = check_intrinsics(c, "cam", "");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("cam fx 64001 is implausible: |fx| must be at most 100 x the width (640 px)"), std::string::npos) << r.error().message;
  c.fx = 64000;
  EXPECT_TRUE(check_intrinsics(c, "cam", ""));
  c.fy = -48001;
  r = check_intrinsics(c, "cam", "");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("cam fy -48001 is implausible"), std::string::npos) << r.error().message;
  c.fy = -480, c.cx = 1281;
  r = check_intrinsics(c, "cam", "");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("cam cx 1281 is implausible"), std::string::npos) << r.error().message;
  c.cx = 319.5, c.cy = std::numeric_limits<double>::infinity();
  r = check_intrinsics(c, "cam", "");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("cy must be a finite number"), std::string::npos) << r.error().message;
}

TEST(CameraModel, NegativeFocalLengthsBackProjectWithTheirSign) {
  CameraIntrinsics c = plain_camera(481.2, -480.0, 319.5, 239.5);
  c.width = 640, c.height = 480;
  const auto rays = c.pixel_rays();
  for (auto [u, v] : {std::pair{0, 0}, {639, 479}, {100, 400}}) {
    const auto& ray = rays[static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u)];
    EXPECT_NEAR(ray.x(), (u - 319.5) / 481.2, 1e-5);
    EXPECT_NEAR(ray.y(), (v - 239.5) / -480.0, 1e-5);  // y points up: v = 0 is y > 0
  }
  EXPECT_GT(rays[0].y(), 0.0f);
}

// ---------------------------------------------------------- decoders ----

TEST(Decoders, NyuPgmIsLittleEndianDisparity) {
  const std::string path = data("open3d_rgbd_frames/other_formats/NYU_depth.pgm");
  const std::string bytes = slurp(path);
  auto image = decode_nyu_pgm(bytes, path);
  ASSERT_TRUE(image) << image.error().message;
  ASSERT_EQ(image->width, 640);
  ASSERT_EQ(image->height, 480);
  // The samples start after "P5 640 480 65535\n" (17 bytes); read them here as LE.
  const std::size_t header = std::string("P5 640 480 65535\n").size();
  ASSERT_EQ(bytes.size(), header + 2 * 640 * 480);
  std::vector<int> valid;
  for (std::size_t i = 0; i < 640 * 480; ++i) {
    const int d = static_cast<unsigned char>(bytes[header + 2 * i]) + 256 * static_cast<unsigned char>(bytes[header + 2 * i + 1]);
    const float got = image->depth_m[i];
    if (d >= 2047) {
      EXPECT_TRUE(std::isnan(got)) << i;
    } else {
      valid.push_back(d);
      if (i % 997 == 0) {
        EXPECT_NEAR(got, 351.3 / (1092.5 - d), 1e-5) << i;
      }
    }
  }
  std::nth_element(valid.begin(), valid.begin() + static_cast<std::ptrdiff_t>(valid.size() / 2), valid.end());
  EXPECT_EQ(valid[valid.size() / 2], 985);  // README: median d = 985 -> 3.27 m
  std::vector<float> depth;
  for (float d : image->depth_m)
    if (std::isfinite(d)) depth.push_back(d);
  std::nth_element(depth.begin(), depth.begin() + static_cast<std::ptrdiff_t>(depth.size() / 2), depth.end());
  EXPECT_NEAR(depth[depth.size() / 2], 3.27, 0.01);
  EXPECT_FALSE(decode_nyu_pgm(bytes.substr(0, 1000), path));
  EXPECT_FALSE(decode_nyu_pgm("P6 640 480 255\n", path));
}

TEST(Decoders, SunPngRotatesTheBits) {
  const std::string path = data("open3d_rgbd_frames/other_formats/SUN_depth.png");
  const std::string bytes = slurp(path);
  auto image = decode_sun_png(bytes, path);
  ASSERT_TRUE(image) << image.error().message;
  ASSERT_EQ(image->width, 640);
  const cv::Mat raw = cv::imread(path, cv::IMREAD_ANYDEPTH);
  ASSERT_EQ(raw.type(), CV_16UC1);
  std::size_t checked = 0;
  for (int v = 0; v < raw.rows; ++v)
    for (int u = 0; u < raw.cols; ++u) {
      const unsigned value = raw.at<std::uint16_t>(v, u);
      // By hand: rotate the 16 bits right by 3, one bit at a time.
      unsigned mm = 0;
      for (int bit = 0; bit < 16; ++bit)
        if (value & (1u << bit)) mm |= 1u << ((bit + 16 - 3) % 16);
      const float got = image->depth_m[static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u)];
      if (mm == 0) {
        EXPECT_TRUE(std::isnan(got));
      } else {
        ASSERT_NEAR(got, mm / 1000.0, 1e-6) << u << "," << v;
        ++checked;
      }
    }
  EXPECT_GT(checked, 100000u);
  // A few pixels of the corridor, rotated by hand from the printed raw value.
  const unsigned centre = raw.at<std::uint16_t>(240, 320);
  const unsigned by_hand = ((centre >> 3) | (centre << 13)) & 0xFFFF;
  if (by_hand != 0) {
    EXPECT_GT(by_hand, 300u);  // an office corridor: metres, not millimetres or kilometres
    EXPECT_LT(by_hand, 10000u);
  }
}

TEST(Decoders, DepthTiffInMillimetres) {
  const std::string path = data("pcl_grabber_kinect_frames/tiff/frame_20121214T142255.814212_depth.tiff");
  auto image = decode_depth_image(slurp(path), 0.001, path);
  ASSERT_TRUE(image) << image.error().message;
  EXPECT_EQ(image->width, 640);
  EXPECT_EQ(image->height, 480);
  EXPECT_EQ(finite_count(image->depth_m), 271575u);  // README: 271575 valid px, 0.67-1.71 m
  const auto [lo, hi] = std::minmax_element(image->depth_m.begin(), image->depth_m.end(), [](float a, float b) {
    return (std::isfinite(a) ? a : 1e9f) < (std::isfinite(b) ? b : 1e9f);
  });
  EXPECT_NEAR(*lo, 0.67, 0.01);
  float max_valid = 0;
  for (float d : image->depth_m)
    if (std::isfinite(d)) max_valid = std::max(max_valid, d);
  EXPECT_NEAR(max_valid, 1.71, 0.01);
  (void)hi;
  EXPECT_FALSE(decode_depth_image("not an image at all", 0.001, "x.tiff"));
}

TEST(Decoders, OrganizedPcdReadsAsPointsPerPixel) {
  auto reader = RecordingReader::open(data("pcl_test_clouds/office1.pcd"));
  ASSERT_TRUE(reader) << reader.error().message;
  auto frames = drain(*reader);
  ASSERT_EQ(frames.size(), 1u);
  const DepthFrame& f = frames.front();
  EXPECT_EQ(f.camera.width, 640);
  EXPECT_EQ(f.camera.height, 480);
  ASSERT_EQ(f.points_camera.size(), 640u * 480u);
  EXPECT_EQ(f.valid_pixels(), 254456u);  // README: 254456 valid points, z 1.83-5.36 m
  for (std::size_t i = 0; i < f.pixels(); i += 101)
    if (std::isfinite(f.depth_m[i])) {
      EXPECT_FLOAT_EQ(f.depth_m[i], f.points_camera[i].z());
    }
  EXPECT_EQ(f.rgb.size(), f.pixels() * 3);
  auto table = read_pcd(data("pcl_test_clouds/table_scene_mug_stereo_textured.pcd"));
  ASSERT_TRUE(table) << table.error().message;
  EXPECT_EQ(table->width, 640);
  std::size_t valid = 0;
  for (const auto& p : table->points) valid += p.allFinite() ? 1 : 0;
  EXPECT_EQ(valid, 209280u);
  EXPECT_FALSE(read_pcd("/nonexistent.pcd"));
}

// ------------------------------------------------------ registration ----

TEST(Registration, IdentityExtrinsicsAndTheSameCameraIsTheIdentity) {
  CameraIntrinsics c = plain_camera(300, 300, 40, 30);
  c.width = 80, c.height = 60;
  std::vector<float> depth(80 * 60);
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = 1.0f + 0.001f * static_cast<float>(i % 97);
  depth[5] = NAN;
  const auto out = register_depth(depth, c, c, Eigen::Isometry3d::Identity());
  ASSERT_EQ(out.size(), depth.size());
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (std::isnan(depth[i])) {
      EXPECT_TRUE(std::isnan(out[i]));
    } else {
      EXPECT_NEAR(out[i], depth[i], 1e-6) << i;
    }
  }
  // With distortion: undistorting then distorting lands on the same pixel.
  const CameraIntrinsics k = CameraIntrinsics::kinect_v2();
  std::vector<float> ramp(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height));
  for (std::size_t i = 0; i < ramp.size(); ++i) ramp[i] = 1.0f + 0.0001f * static_cast<float>(i);  // each pixel its own depth
  const auto back = register_depth(ramp, k, k, Eigen::Isometry3d::Identity());
  std::size_t same = 0;
  for (std::size_t i = 0; i < ramp.size(); ++i) same += back[i] == ramp[i] ? 1 : 0;
  EXPECT_GT(same, ramp.size() * 99 / 100);
}

TEST(Registration, CapeIrFrameIntoTheRgbCamera) {
  auto setup = load_camera_file(data("cape_tunnel_kinect1/calib_params.xml"));
  ASSERT_TRUE(setup) << setup.error().message;
  ReadOptions options;
  options.camera = *setup;
  options.depth_scale_m_per_unit = 0.001;
  auto reader = RecordingReader::open(data("cape_tunnel_kinect1/depth_0.png"), options);
  ASSERT_TRUE(reader) << reader.error().message;
  auto frames = drain(*reader);
  ASSERT_EQ(frames.size(), 1u);
  const DepthFrame& f = frames.front();
  EXPECT_NEAR(f.camera.fx, 548.867, 1e-3);  // the RGB camera now
  EXPECT_EQ(f.camera.width, 640);
  EXPECT_EQ(f.rgb.size(), f.pixels() * 3);
  // README: 261944 valid IR pixels. Forward splatting moves them by the 1-3.5 cm
  // baseline; some fall outside or behind nearer ones, and small holes open.
  const std::size_t valid = f.valid_pixels();
  EXPECT_GT(valid, 261944u * 8 / 10);
  EXPECT_LT(valid, 261944u);
  // Depth is unchanged to within the baseline's z component (2.2 cm) and the small rotation.
  auto raw = decode_depth_image(slurp(data("cape_tunnel_kinect1/depth_0.png")), 0.001, "depth_0.png");
  ASSERT_TRUE(raw);
  std::vector<float> a, b;
  for (float d : raw->depth_m)
    if (std::isfinite(d)) a.push_back(d);
  for (float d : f.depth_m)
    if (std::isfinite(d)) b.push_back(d);
  std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(a.size() / 2), a.end());
  std::nth_element(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(b.size() / 2), b.end());
  EXPECT_NEAR(b[b.size() / 2], a[a.size() / 2], 0.05);
  EXPECT_NEAR(a[a.size() / 2], 1.83, 0.01);  // README: median 1.83 m
}

// ------------------------------------------------------------ reader ----

TEST(Reader, IclPlainFolderWithPosesAndNegativeFy) {
  ReadOptions options;
  CameraSetup icl;
  auto k = parse_intrinsics("481.2,-480,319.5,239.5");
  ASSERT_TRUE(k);
  icl.depth = *k;
  icl.source = "ICL-NUIM (README)";
  options.camera = icl;
  options.depth_scale_m_per_unit = 1.0 / 5000.0;
  const std::string folder = data("iclnuim_livingroom_5");
  auto reader = RecordingReader::open(folder, options);
  ASSERT_TRUE(reader) << reader.error().message;
  EXPECT_STREQ(reader->format().name, "folder");
  EXPECT_FALSE(reader->format().poses_of_robot);  // pose.txt gives the camera's pose
  EXPECT_EQ(reader->size(), 5u);
  auto frames = drain(*reader);
  ASSERT_EQ(frames.size(), 5u);
  // pose.txt line 2, by hand: -0.101611 0.08215 -2.33163 -0.0231916 -0.376659 -0.17448 0.909476.
  const DepthFrame& f = frames[1];
  EXPECT_TRUE(f.has_true_pose);
  EXPECT_NEAR(f.world_T_robot.translation().z(), -2.33163, 1e-9);
  const Eigen::Quaterniond q(0.909476, -0.0231916, -0.376659, -0.17448);
  EXPECT_TRUE(f.world_T_robot.linear().isApprox(q.normalized().toRotationMatrix(), 1e-9));
  EXPECT_TRUE(f.robot_T_camera.isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_DOUBLE_EQ(f.camera.fy, -480.0);
  EXPECT_EQ(f.camera.width, 640);
  EXPECT_EQ(f.valid_pixels(), f.pixels());  // rendered: 100 % valid
  EXPECT_EQ(f.rgb.size(), f.pixels() * 3);  // color/2.png
  // Frame 1 (1.png): 1.64-3.43 m per the README.
  float lo = 1e9f, hi = 0;
  for (float d : frames[0].depth_m) lo = std::min(lo, d), hi = std::max(hi, d);
  EXPECT_NEAR(lo, 1.64, 0.01);
  EXPECT_NEAR(hi, 3.43, 0.01);
  // Without a depth scale, the error says what to pass.
  ReadOptions no_scale = options;
  no_scale.depth_scale_m_per_unit.reset();
  auto refused = RecordingReader::open(folder, no_scale);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().message,
            folder + ": a plain depth folder needs --depth-scale (metres per unit, e.g. 0.0002 for value/5000, 0.001 for mm)");
}

TEST(Reader, ImplausibleDepthScaleIsAnErrorNamingFileAndScale) {
  ReadOptions options;
  options.depth_scale_m_per_unit = 0.01;  // ICL is value/5000: 50x too far
  const std::string folder = data("iclnuim_livingroom_5");
  auto r = RecordingReader::open(folder, options);
  ASSERT_FALSE(r);
  const std::string& m = r.error().message;
  EXPECT_EQ(m.rfind((fs::path(folder) / "depth" / "1.png").string() + ": median depth ", 0), 0u) << m;
  EXPECT_NE(m.find("at scale 0.01 is implausible for a camera rated 0.4-8 m: check --depth-scale"), std::string::npos) << m;
  options.depth_scale_m_per_unit = 0.000001;
  auto near = RecordingReader::open(folder, options);
  ASSERT_FALSE(near);
  EXPECT_NE(near.error().message.find("is implausible"), std::string::npos);
}

TEST(Reader, StreamsTumFramesInOrderWithRangeAndStride) {
  const std::string folder = data("tum_fr1_xyz_first37");
  ReadOptions options;
  options.range = {.first = 3, .count = 5, .stride = 4};
  auto reader = RecordingReader::open(folder, options);
  ASSERT_TRUE(reader) << reader.error().message;
  EXPECT_EQ(reader->total(), 37u);
  EXPECT_EQ(reader->size(), 5u);
  EXPECT_NE(reader->describe().find("frames 3..19 step 4, 5 of 37"), std::string::npos) << reader->describe();
  EXPECT_STREQ(reader->format().name, "tum");
  EXPECT_NE(reader->describe().find("(TUM RGB-D)"), std::string::npos) << reader->describe();
  // depth.txt's timestamps, read here.
  std::vector<double> stamps;
  std::ifstream in(folder + "/depth.txt");
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') stamps.push_back(std::stod(line));
  ASSERT_EQ(stamps.size(), 37u);
  std::size_t k = 0;
  while (true) {
    EXPECT_EQ(reader->position(), k);
    const std::size_t index = reader->next_index();
    auto f = reader->next();  // one frame at a time: each is decoded here and handed over
    ASSERT_TRUE(f) << f.error().message;
    if (!*f) break;
    EXPECT_EQ(index, 3 + 4 * k);
    EXPECT_DOUBLE_EQ((*f)->timestamp_s, stamps[3 + 4 * k]);
    EXPECT_TRUE((*f)->has_true_pose);
    EXPECT_TRUE((*f)->accelerometer_camera_mps2);
    ++k;
  }
  EXPECT_EQ(k, 5u);
  auto after = reader->next();
  ASSERT_TRUE(after);
  EXPECT_FALSE(*after);
  // Notes: the default camera is said once.
  const auto notes = reader->notes();
  EXPECT_TRUE(std::any_of(notes.begin(), notes.end(), [](const std::string& n) { return n.rfind("camera: TUM default 525/525/319.5/239.5", 0) == 0; }));
  // Frame 0 has its rgb (1305031102.175304, present); colour comes with it.
  auto all = RecordingReader::open(folder);
  ASSERT_TRUE(all);
  auto f0 = all->next();
  ASSERT_TRUE(f0 && *f0);
  EXPECT_EQ((*f0)->rgb.size(), (*f0)->pixels() * 3);
}

// The Kinect's accelerometer against gravity from the motion-capture poses:
// up_camera = R_world_camera^T (0, 0, 1). Of the 24 proper axis mappings
// (signed permutations with determinant +1), (-ax, -ay, az) agrees best.
TEST(Reader, TumAccelerometerAxesAgreeWithGroundTruthUp) {
  auto reader = RecordingReader::open(data("tum_fr1_xyz_first37"));
  ASSERT_TRUE(reader) << reader.error().message;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> pairs;  // (mapped accelerometer, up from the pose)
  for (const auto& f : drain(*reader)) {
    ASSERT_TRUE(f.has_true_pose && f.accelerometer_camera_mps2);
    const Eigen::Vector3d up = f.world_T_robot.linear().transpose() * Eigen::Vector3d::UnitZ();
    pairs.emplace_back(*f.accelerometer_camera_mps2, up);
  }
  ASSERT_EQ(pairs.size(), 37u);
  auto angle_deg = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  };
  // The implemented mapping: the mean directions agree within 6 degrees, the median frame within 6.
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_up = Eigen::Vector3d::Zero();
  std::vector<double> errors;
  for (const auto& [a, up] : pairs) {
    mean_a += a.normalized(), mean_up += up;
    errors.push_back(angle_deg(a, up));
    EXPECT_NEAR(a.norm(), 9.81, 3.0);  // about 1 g (the camera is hand-held and moving)
  }
  EXPECT_LT(angle_deg(mean_a, mean_up), 6.0);
  std::nth_element(errors.begin(), errors.begin() + 18, errors.end());
  EXPECT_LT(errors[18], 6.0);
  // Undo the mapping to the raw (ax, ay, az) and try every proper signed permutation of it.
  double best = 1e9, implemented = 0;
  int perm[3] = {0, 1, 2};
  do {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      for (int i = 0; i < 3; ++i) m(i, perm[i]) = (signs >> i) & 1 ? -1.0 : 1.0;
      if (m.determinant() < 0) continue;
      double sum = 0;
      for (const auto& [a, up] : pairs) {
        const Eigen::Vector3d raw(-a.x(), -a.y(), a.z());  // tum_accelerometer_to_camera is its own inverse
        sum += angle_deg(m * raw, up);
      }
      const double mean = sum / static_cast<double>(pairs.size());
      const Eigen::Vector3d probe = m * Eigen::Vector3d(1, 2, 3);
      if (probe.isApprox(tum_accelerometer_to_camera(Eigen::Vector3d(1, 2, 3)))) implemented = mean;
      best = std::min(best, mean);
    }
  } while (std::next_permutation(perm, perm + 3));
  EXPECT_GT(implemented, 0.0);
  EXPECT_DOUBLE_EQ(implemented, best);
  EXPECT_LT(implemented, 6.0);
}

// The formats are one table, tried in order: the self-describing ones first,
// a plain folder before a single file.
TEST(Reader, FormatTableInDetectionOrder) {
  std::vector<std::string> names;
  for (const auto& f : recording_formats()) names.push_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"wpca", "tum", "folder", "file"}));
  auto file = RecordingReader::open(data("pcl_test_clouds/office1.pcd"));
  ASSERT_TRUE(file) << file.error().message;
  EXPECT_STREQ(file->format().name, "file");
}

TEST(Reader, SingleFilesOfEachEncoding) {
  ReadOptions sun;
  sun.encoding = DepthEncoding::Sun;
  auto s = RecordingReader::open(data("open3d_rgbd_frames/other_formats/SUN_depth.png"), sun);
  ASSERT_TRUE(s) << s.error().message;
  auto sf = drain(*s);
  ASSERT_EQ(sf.size(), 1u);
  EXPECT_EQ(sf[0].rgb.size(), sf[0].pixels() * 3);  // SUN_color.jpg beside it
  auto n = RecordingReader::open(data("open3d_rgbd_frames/other_formats/NYU_depth.pgm"));
  ASSERT_TRUE(n) << n.error().message;
  auto nf = drain(*n);
  ASSERT_EQ(nf.size(), 1u);
  EXPECT_NEAR(nf[0].camera.fx, 582.6245, 1e-9);
  auto tum_png = RecordingReader::open(data("open3d_rgbd_frames/other_formats/TUM_depth.png"));
  ASSERT_FALSE(tum_png);
  EXPECT_NE(tum_png.error().message.find("needs --depth-scale"), std::string::npos);
  ReadOptions scaled;
  scaled.depth_scale_m_per_unit = 0.0002;
  auto t = RecordingReader::open(data("open3d_rgbd_frames/other_formats/TUM_depth.png"), scaled);
  ASSERT_TRUE(t) << t.error().message;
  auto tf = drain(*t);
  ASSERT_EQ(tf.size(), 1u);
  EXPECT_EQ(tf[0].valid_pixels(), 248250u);  // README: valid 248250 px
}

TEST(Reader, MountAndWrongCameraSize) {
  TempDir dir("mount");
  fs::create_directories(dir.path() / "depth");
  cv::imwrite((dir.path() / "depth/000.png").string(), cv::Mat(6, 8, CV_16UC1, cv::Scalar(1500)));
  std::ofstream(dir.path() / "pose.txt") << "1 2 3 0 0 0 1\n";
  ReadOptions options;
  options.depth_scale_m_per_unit = 0.001;
  options.mount = kinect_mount();
  auto r = RecordingReader::open(dir.path().string(), options);
  ASSERT_TRUE(r) << r.error().message;
  auto frames = drain(*r);
  ASSERT_EQ(frames.size(), 1u);
  // pose.txt is the camera's pose: world_T_robot * robot_T_camera gives it back.
  const Eigen::Isometry3d world_T_camera = frames[0].world_T_robot * frames[0].robot_T_camera;
  EXPECT_TRUE(world_T_camera.translation().isApprox(Eigen::Vector3d(1, 2, 3), 1e-9));
  EXPECT_EQ(frames[0].camera.width, 8);
  EXPECT_NEAR(frames[0].camera.cx, 3.5, 1e-12);  // the default camera centred on an 8x6 image
  CameraSetup wrong;
  wrong.depth = plain_camera(500, 500, 320, 240);
  wrong.depth.width = 640, wrong.depth.height = 480;
  wrong.source = "cam.yaml";
  options.camera = wrong;
  auto w = RecordingReader::open(dir.path().string(), options);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().message, (dir.path() / "depth/000.png").string() + ": depth is 8x6, the camera is 640x480");
  std::ofstream(dir.path() / "pose.txt") << "1 2 3 0 0 0 1\n4 5 6 0 0 0 1\n";
  options.camera.reset();
  auto p = RecordingReader::open(dir.path().string(), options);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().message, (dir.path() / "pose.txt").string() + ": 2 poses for 1 depth images (one camera-to-world pose per frame, in name order)");
}

TEST(Reader, NumericNamesSortAsNumbersWithMatchingColour) {
  TempDir dir("numeric");
  fs::create_directories(dir.path() / "depth");
  fs::create_directories(dir.path() / "color");
  for (int name : {10, 2, 1}) {
    cv::imwrite((dir.path() / "depth" / (std::to_string(name) + ".png")).string(), cv::Mat(6, 8, CV_16UC1, cv::Scalar(1000 + name)));
    cv::imwrite((dir.path() / "color" / (std::to_string(name) + ".png")).string(), cv::Mat(6, 8, CV_8UC3, cv::Scalar(name, 0, 0)));  // BGR: blue = name
  }
  ReadOptions options;
  options.depth_scale_m_per_unit = 0.001;
  auto r = RecordingReader::open(dir.path().string(), options);
  ASSERT_TRUE(r) << r.error().message;
  auto frames = drain(*r);
  ASSERT_EQ(frames.size(), 3u);
  const int expected[] = {1, 2, 10};  // not "1, 10, 2"
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(frames[k].depth_m[0], (1000 + expected[k]) * 0.001, 1e-6) << k;
    ASSERT_EQ(frames[k].rgb.size(), 8u * 6u * 3u);
    EXPECT_EQ(frames[k].rgb[2], expected[k]) << k;  // RGB order: blue is the third byte
    EXPECT_FALSE(frames[k].has_true_pose);
  }
}

}  // namespace
}  // namespace wpca::robot
