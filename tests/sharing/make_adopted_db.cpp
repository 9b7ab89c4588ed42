// Writes alice's belief store file after adopting bob's set (fleet.hpp's
// room), for the `wpca beliefs --db FILE --source bob` test
// (beliefs_source_test.sh). Usage: sharing_make_adopted_db FILE
#include <iostream>

#include "fleet.hpp"
#include "wpca/beliefs/persistence.hpp"

int main(int argc, char** argv) {
  using namespace wpca::sharing::test;
  namespace b = wpca::beliefs;
  if (argc != 2) return std::cerr << "usage: sharing_make_adopted_db FILE\n", 2;
  BeliefStore alice = alice_store();
  auto db = b::BeliefDb::open(argv[1], "alice");
  if (!db) return std::cerr << db.error().message << "\n", 1;
  if (auto ok = db->commit(alice.all(), {}, alice.state(), {}); !ok) return std::cerr << ok.error().message << "\n", 1;
  b::Adoption how;
  how.source_robot = "bob";
  how.own_world_T_source_world = alice_T_bob();
  how.transform_sigma_m = 0.05;
  how.transform_sigma_rad = 0.01;
  auto report = alice.adopt(bob_store().snapshot(), how);
  if (!report) return std::cerr << report.error().message << "\n", 1;
  std::vector<Belief> upserts;
  std::vector<BeliefId> removed;
  for (const auto& c : report->changes.changes) {
    if (c.kind == b::Change::Kind::Removed) removed.push_back(c.id);
    else upserts.push_back(*alice.find(c.id));
  }
  b::FrameRecord record;
  record.seq = report->changes.seq;
  record.added = static_cast<std::uint32_t>(report->changes.added);
  record.merged = static_cast<std::uint32_t>(report->changes.merged);
  record.belief_count = static_cast<std::uint32_t>(alice.size());
  if (auto ok = db->commit_adoption(upserts, removed, alice.state(), report->adopted, record); !ok)
    return std::cerr << ok.error().message << "\n", 1;
  std::cout << report->added << " added, " << report->merged << " merged\n";
  return 0;
}
