// The DDS plumbing: QoS profiles load, keyed transient-local topics hand a
// late joiner every instance, large frames arrive whole. Each test uses its
// own domain id (rule 6) so parallel tests never see each other.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;

TEST(DdsParticipant, ProfilesLoadFromBesideTheBinaries) {
  auto path = wpca::dds::load_qos_profiles();
  ASSERT_TRUE(path) << path.error().message;
  EXPECT_NE(path->find("share/wpca/wpca_qos.xml"), std::string::npos) << *path;
}

TEST(DdsParticipant, RejectsDomainIdsOutOfRange) {
  auto p = wpca::dds::Participant::create(400, "bad");
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("0..232"), std::string::npos) << p.error().message;
}

// A command's stdout is its output (`wpca fleet --json`): Fast DDS's own
// warnings (a revoked member, a refused handshake) go to stderr once a
// participant exists (issue 22 §4).
TEST(DdsParticipant, FastDdsLogsGoToStderrNotStdout) {
  auto p = wpca::dds::Participant::create(102, "test-logs");
  ASSERT_TRUE(p) << p.error().message;
  fdds::Log::SetVerbosity(fdds::Log::Kind::Warning);
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EPROSIMA_LOG_WARNING(WPCA_TEST, "a warning that must not reach stdout");
  fdds::Log::Flush();
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  fdds::Log::SetVerbosity(fdds::Log::Kind::Error);
  EXPECT_EQ(out.find("must not reach stdout"), std::string::npos) << out;
  EXPECT_NE(err.find("must not reach stdout"), std::string::npos) << err;
}

TEST(DdsParticipant, LateJoinerGetsEveryBeliefInstance) {
  constexpr int kDomain = 101;
  auto writer_side = wpca::dds::Participant::create(kDomain, "test-writer");
  ASSERT_TRUE(writer_side) << writer_side.error().message;
  auto w = (*writer_side)->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  ASSERT_TRUE(w) << w.error().message;
  // More instances than Fast DDS's default max_instances (10): the profile lifts it.
  constexpr int kBeliefs = 300;
  for (int i = 1; i <= kBeliefs; ++i) {
    wpca::msg::Belief b;
    b.robot("symmbot");
    b.id(static_cast<uint32_t>(i));
    b.name("plane_" + std::to_string(i));
    b.revision(1);
    ASSERT_TRUE((*w)->write(&b)) << i;
  }
  // Two revisions of one instance: keep-last 1 keeps only the second.
  wpca::msg::Belief again;
  again.robot("symmbot");
  again.id(7);
  again.revision(2);
  ASSERT_TRUE((*w)->write(&again));

  auto reader_side = wpca::dds::Participant::create(kDomain, "test-late-reader");
  ASSERT_TRUE(reader_side);
  auto r = (*reader_side)->reader<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs);
  ASSERT_TRUE(r);
  std::set<uint32_t> ids;
  uint32_t revision_of_7 = 0;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (ids.size() < kBeliefs && std::chrono::steady_clock::now() < deadline) {
    if (!(*r)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100'000'000))) continue;
    wpca::msg::Belief b;
    fdds::SampleInfo info;
    while ((*r)->take_next_sample(&b, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ids.insert(b.id());
      if (b.id() == 7) revision_of_7 = b.revision();
    }
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kBeliefs));
  EXPECT_EQ(revision_of_7, 2u);
}

TEST(DdsParticipant, FullDepthFrameArrivesWhole) {
  constexpr int kDomain = 102;
  auto a = wpca::dds::Participant::create(kDomain, "test-frames-w");
  auto b = wpca::dds::Participant::create(kDomain, "test-frames-r");
  ASSERT_TRUE(a && b);
  auto w = (*a)->writer<wpca::msg::DepthFramePubSubType>(wpca::dds::kDepthFrames);
  auto r = (*b)->reader<wpca::msg::DepthFramePubSubType>(wpca::dds::kDepthFrames);
  ASSERT_TRUE(w && r);
  ASSERT_TRUE(wpca::dds::wait_matched(*w, 1, 5s));
  wpca::msg::DepthFrame f;
  f.robot("symmbot");
  f.seq(42);
  f.camera().width(512);
  f.camera().height(424);
  std::vector<float> depth(512 * 424);
  for (std::size_t i = 0; i < depth.size(); ++i) depth[i] = (i % 97 == 0) ? NAN : 0.5f + static_cast<float>(i % 1000) * 1e-3f;
  f.depth_m(depth);
  f.rgb(std::vector<uint8_t>(512 * 424 * 3, 7));
  ASSERT_TRUE((*w)->write(&f));
  ASSERT_TRUE((*r)->wait_for_unread_message(eprosima::fastrtps::Duration_t(10, 0)));
  wpca::msg::DepthFrame got;
  fdds::SampleInfo info;
  ASSERT_EQ((*r)->take_next_sample(&got, &info), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(got.seq(), 42u);
  ASSERT_EQ(got.depth_m().size(), depth.size());
  EXPECT_TRUE(std::isnan(got.depth_m()[0]));
  EXPECT_FLOAT_EQ(got.depth_m()[1234], depth[1234]);
  EXPECT_EQ(got.rgb().size(), 512u * 424u * 3u);
}

}  // namespace
