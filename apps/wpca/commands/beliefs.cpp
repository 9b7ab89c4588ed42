// `wpca beliefs`: every belief of a running store (over DDS) or of a store file (--db, no DDS).
#include <chrono>
#include <iostream>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/nodes/query_client.hpp"

namespace wpca::app {

namespace {

class BeliefsCommand final : public Command {
 public:
  std::string name() const override { return "beliefs"; }
  std::string summary() const override { return "print the beliefs of a running store (another process, over DDS)"; }
  void configure(CLI::App& cmd) override {
    add_client(cmd, client_);
    add_domain(cmd, domain_);
    cmd.add_option("--robot-id", robot_id_, "whose store (default: the first to answer; with --db: the file's robot)");
    cmd.add_option("--source", source_peer_,
                   "only the beliefs adopted from this peer robot (fleet sharing), with their provenance: source id, revision, transform");
    cmd.add_option("--db", db_file_, "read this belief store file (SQLite) instead of asking a running store over DDS")->check(CLI::ExistingFile);
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override { return db_file_.empty() ? run_client() : run_db(); }

 private:
  int run_client();
  int run_db();

  ClientOptions client_;
  int domain_ = default_domain();
  std::string robot_id_;
  std::string source_peer_;  // only those adopted from this peer (fleet sharing, §5.5)
  std::string db_file_;      // a belief store file instead of asking over DDS
};

int BeliefsCommand::run_client() {
  auto client = nodes::QueryClient::create(domain_);
  if (!client) return std::cerr << "wpca: " << client.error().message << "\n", 2;
  auto reply = (*client)->query("*", robot_id_, std::chrono::milliseconds(static_cast<long>(client_.timeout_s * 1000)),
                                static_cast<std::uint32_t>(client_.max_results));
  if (!reply) return std::cerr << "wpca: " << reply.error().message << "\n", 2;
  if (!source_peer_.empty() && reply->error == 0) return print_adopted(reply->robot, reply->matches, source_peer_, client_.json);
  return print_reply(*reply, "*", client_.json);
}

// The store on disk, no DDS (the file's own robot unless --robot-id).
int BeliefsCommand::run_db() {
  auto db = robot_id_.empty() ? beliefs::BeliefDb::open_existing(db_file_) : beliefs::BeliefDb::open(db_file_, robot_id_);
  if (!db) return std::cerr << "wpca beliefs: " << db.error().message << "\n", 2;
  auto loaded = db->load();
  if (!loaded) return std::cerr << "wpca beliefs: " << loaded.error().message << "\n", 2;
  if (loaded->floor_map_error) std::cerr << "wpca beliefs: warning: " << loaded->floor_map_error->message << "\n";
  if (!source_peer_.empty()) return print_adopted(loaded->robot, loaded->beliefs, source_peer_, client_.json);
  nodes::QueryReply reply;
  reply.robot = loaded->robot;
  reply.error_name = "QUERY_OK";
  reply.total_matches = loaded->beliefs.size();
  reply.matches = std::move(loaded->beliefs);
  if (client_.max_results > 0 && reply.matches.size() > client_.max_results) reply.matches.resize(client_.max_results);
  return print_reply(reply, "*", client_.json);
}

}  // namespace

std::unique_ptr<Command> make_beliefs_command() { return std::make_unique<BeliefsCommand>(); }

}  // namespace wpca::app
