// DDS Security (issue 11): only members of the fleet get in. A fleet made by
// security/fleet_pki.hpp; two members talk, and an outsider — no certificate,
// a self-signed one, an expired one, a revoked one — discovers no member and
// reads nothing; a member writing in another robot's partition is refused by
// access control. Each test has its own domain id (rule 6), 170..179.
#include <gtest/gtest.h>

#include <filesystem>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "wpca/dds/participant.hpp"
#include "wpca/msg/wpcaPubSubTypes.h"
#include "wpca/security/fleet_pki.hpp"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace fs = std::filesystem;
using wpca::dds::Participant;

// The files of `member` in `dir`, as `wpca --security DIR` resolves them.
wpca::dds::Security fleet_security(const fs::path& dir, std::string member = {}) {
  wpca::dds::Security s;
  s.fleet_dir = dir.string();
  s.member = std::move(member);
  s.files = [dir](const std::string& name) -> wpca::Expected<wpca::dds::SecurityFiles> {
    auto f = wpca::security::member_files(dir, name);
    if (!f) return f.error();
    return wpca::dds::SecurityFiles{f->identity_ca.string(), f->certificate.string(), f->private_key.string(), f->crl.string(),
                                    f->permissions_ca.string(), f->governance.string(), f->permissions.string()};
  };
  return s;
}

class DdsSecurity : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("wpca_dds_security_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    ASSERT_TRUE(wpca::security::init_fleet(dir_, {"testfleet"}));
    for (const char* name : {"alpha", "bravo"}) ASSERT_TRUE(wpca::security::add_member(dir_, name, {}));
  }
  void TearDown() override {
    wpca::dds::set_security(std::nullopt);
    fs::remove_all(dir_);
  }

  // A participant of robot `robot` authenticated as `member` of `dir` (nullopt: no security).
  static std::unique_ptr<Participant> make(int domain, const std::string& robot, std::optional<wpca::dds::Security> security) {
    wpca::dds::set_security(std::move(security));
    auto p = Participant::create(domain, "test-" + robot, {robot});
    wpca::dds::set_security(std::nullopt);
    EXPECT_TRUE(p) << (p ? "" : p.error().message);
    return p ? std::move(*p) : nullptr;
  }

  static wpca::msg::RobotStatus status(const std::string& robot, std::uint64_t heartbeat) {
    wpca::msg::RobotStatus s;
    s.robot(robot);
    s.heartbeat(heartbeat);
    s.program("examples/fleet/plans/find_and_map.wp");
    return s;
  }

  // Samples `reader` takes in `duration` while `writer` publishes once every 100 ms.
  static int exchange(fdds::DataWriter* writer, const std::string& robot, fdds::DataReader* reader, std::chrono::milliseconds duration) {
    int received = 0;
    const auto end = std::chrono::steady_clock::now() + duration;
    std::uint64_t beat = 0;
    while (std::chrono::steady_clock::now() < end) {
      auto s = status(robot, ++beat);
      EXPECT_TRUE(writer->write(&s));
      std::this_thread::sleep_for(100ms);
      wpca::msg::RobotStatus in;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&in, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data) ++received;
    }
    return received;
  }

  // alpha writes its status; `outsider` reads the fleet for 4 s and must get nothing, and alpha must not
  // discover it (a participant counts once its handshake succeeded).
  void expect_shut_out(int domain, std::unique_ptr<Participant> outsider) {
    ASSERT_TRUE(outsider);
    auto alpha = make(domain, "alpha", fleet_security(dir_));
    ASSERT_TRUE(alpha);
    auto w = alpha->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    ASSERT_TRUE(w) << w.error().message;
    auto r = outsider->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(exchange(*w, "alpha", *r, 4s), 0) << "the outsider read alpha's status";
    fdds::SubscriptionMatchedStatus matched;
    (*r)->get_subscription_matched_status(matched);
    EXPECT_EQ(matched.total_count, 0) << "the outsider's reader matched a member's writer";
    EXPECT_EQ(alpha->discovered_participants(), 0u) << "alpha took the outsider in";
  }

  fs::path dir_;
};

TEST_F(DdsSecurity, MembersDiscoverEachOtherAndExchangeEncrypted) {
  constexpr int kDomain = 170;
  auto alpha = make(kDomain, "alpha", fleet_security(dir_));
  auto bravo = make(kDomain, "bravo", fleet_security(dir_));
  ASSERT_TRUE(alpha && bravo);
  EXPECT_EQ(alpha->member(), "alpha");
  EXPECT_EQ(bravo->member(), "bravo");
  auto w = alpha->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
  auto r = bravo->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
  ASSERT_TRUE(w && r);
  ASSERT_TRUE(wpca::dds::wait_matched(*r, 1, 10s)) << "members did not match within 10 s";
  EXPECT_GT(exchange(*w, "alpha", *r, 1500ms), 5);
  EXPECT_EQ(bravo->discovered_participants(), 1u);
}

TEST_F(DdsSecurity, ParticipantWithoutSecurityGetsNothing) {
  expect_shut_out(171, make(171, "mallory", std::nullopt));
}

TEST_F(DdsSecurity, SelfSignedCertificateGetsNothing) {
  const fs::path outsider = dir_ / "outsider";
  ASSERT_TRUE(wpca::security::make_outsider(outsider, "mallory"));
  expect_shut_out(172, make(172, "mallory", fleet_security(outsider)));
}

TEST_F(DdsSecurity, ExpiredCertificateIsRefused) {
  wpca::security::IssueOptions old;
  old.not_before = std::chrono::system_clock::now() - std::chrono::hours(24 * 30);
  old.not_after = std::chrono::system_clock::now() - std::chrono::hours(24);
  ASSERT_TRUE(wpca::security::add_member(dir_, "retired", old));
  // Fast DDS validates its own identity first: an expired member cannot even join.
  wpca::dds::set_security(fleet_security(dir_));
  auto p = Participant::create(173, "test-retired", {"retired"});
  wpca::dds::set_security(std::nullopt);
  ASSERT_FALSE(p) << "a participant with an expired certificate was created";
  EXPECT_NE(p.error().message.find("DDS Security refused member 'retired'"), std::string::npos) << p.error().message;
}

TEST_F(DdsSecurity, RevokedMemberWithAnOldRevocationListGetsNothing) {
  // bravo keeps a copy of the fleet's files from before its revocation (a stolen robot).
  const fs::path stolen = dir_.string() + "_stolen";
  fs::copy(dir_, stolen, fs::copy_options::recursive);
  ASSERT_TRUE(wpca::security::revoke_member(dir_, "bravo"));
  // With the fleet's new list it is refused at once...
  wpca::dds::set_security(fleet_security(dir_));
  auto refused = Participant::create(174, "test-bravo", {"bravo"});
  wpca::dds::set_security(std::nullopt);
  EXPECT_FALSE(refused) << "a revoked member was created with the fleet's revocation list";
  // ...and with its old one the members, who hold the new list, do not let it in.
  expect_shut_out(175, make(175, "bravo", fleet_security(stolen)));
  fs::remove_all(stolen);
}

TEST_F(DdsSecurity, MemberWritingInAnotherRobotsPartitionIsRefused) {
  constexpr int kDomain = 176;
  // bravo's identity, alpha's partition: access control refuses the writer.
  auto impostor = make(kDomain, "alpha", fleet_security(dir_, "bravo"));
  ASSERT_TRUE(impostor);
  auto w = impostor->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet);
  ASSERT_FALSE(w) << "bravo may write in wpca/alpha";
  EXPECT_NE(w.error().message.find("access control refused member 'bravo'"), std::string::npos) << w.error().message;
  EXPECT_NE(w.error().message.find("wpca/alpha"), std::string::npos) << w.error().message;
  // In its own partition the same member may write.
  auto own = make(kDomain, "bravo", fleet_security(dir_, "bravo"));
  ASSERT_TRUE(own);
  EXPECT_TRUE(own->writer<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet));
}

TEST_F(DdsSecurity, ClientMayAskAndReadButNotWrite) {
  constexpr int kDomain = 177;
  wpca::security::IssueOptions client;
  client.kind = wpca::security::MemberKind::Client;
  ASSERT_TRUE(wpca::security::add_member(dir_, "viewer", client));
  auto viewer = make(kDomain, "", fleet_security(dir_, "viewer"));
  ASSERT_TRUE(viewer);
  EXPECT_TRUE(viewer->writer<wpca::msg::ShapeQueryRequestPubSubType>(wpca::dds::kQueryRequests)) << "a client may ask";
  EXPECT_FALSE(viewer->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefProposals)) << "a client may not propose beliefs";
  EXPECT_FALSE(viewer->writer<wpca::msg::BeliefPubSubType>(wpca::dds::kBeliefs)) << "a client may not write beliefs";
  EXPECT_TRUE(viewer->fleet_reader<wpca::msg::RobotStatusPubSubType>(wpca::dds::kFleet)) << "a client may read the fleet";
  EXPECT_TRUE(viewer->reader<wpca::msg::ShapeQueryReplyPubSubType>(wpca::dds::kQueryReplies)) << "a client may read replies";
}

TEST_F(DdsSecurity, DepthFramesOfEverySizeArriveWholeEncrypted) {
  // A frame is fragmented; encryption adds bytes to every fragment, so a
  // fragment near the 64 kB datagram limit must still fit (Fast DDS 2.9
  // otherwise fails to cipher it and the sample never arrives).
  constexpr int kDomain = 179;
  auto alpha = make(kDomain, "alpha", fleet_security(dir_));
  auto bravo = make(kDomain, "alpha", fleet_security(dir_, "alpha"));  // two services of one robot
  ASSERT_TRUE(alpha && bravo);
  auto w = alpha->writer<wpca::msg::DepthFramePubSubType>(wpca::dds::kDepthFrames);
  auto r = bravo->reader<wpca::msg::DepthFramePubSubType>(wpca::dds::kDepthFrames);
  ASSERT_TRUE(w && r);
  ASSERT_TRUE(wpca::dds::wait_matched(*w, 1, 10s));
  // Sizes that put the last fragment anywhere in a 64 kB window.
  for (std::uint32_t k = 0; k < 12; ++k) {
    wpca::msg::DepthFrame f;
    f.robot("alpha");
    f.seq(k);
    f.camera().width(512);
    f.camera().height(424);
    f.depth_m(std::vector<float>(512 * 424 - k * 1391, 1.5f));
    f.rgb(std::vector<uint8_t>(512 * 424 * 3 - k * 5557, 9));
    ASSERT_TRUE((*w)->write(&f));
    wpca::msg::DepthFrame got;
    fdds::SampleInfo info;
    bool arrived = false;
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (!arrived && std::chrono::steady_clock::now() < deadline) {
      if (!(*r)->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100'000'000))) continue;
      while ((*r)->take_next_sample(&got, &info) == ReturnCode_t::RETCODE_OK)
        if (info.valid_data && got.seq() == k) arrived = got.depth_m().size() == f.depth_m().size() && got.rgb().size() == f.rgb().size();
    }
    EXPECT_TRUE(arrived) << "frame " << k << " (" << f.depth_m().size() * 4 + f.rgb().size() << " bytes) did not arrive whole";
  }
}

TEST_F(DdsSecurity, UnknownMemberIsAnErrorNamingIt) {
  wpca::dds::set_security(fleet_security(dir_));
  auto p = Participant::create(178, "test-nobody", {"nobody"});
  wpca::dds::set_security(std::nullopt);
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("nobody"), std::string::npos) << p.error().message;
}

}  // namespace
