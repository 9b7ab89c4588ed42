// `wpca query 'WP'`: a shape query to a running store: a WP pattern, a pattern with `where`, or a named query.
#include <chrono>
#include <iostream>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/nodes/query_client.hpp"

namespace wpca::app {

namespace {

class QueryCommand final : public Command {
 public:
  std::string name() const override { return "query"; }
  std::string summary() const override { return "ask a running store a shape query: a WP pattern, a pattern with `where`, or a named query"; }
  void configure(CLI::App& cmd) override {
    cmd.add_option("query", query_, "e.g. 'e wr [R x R] wr Z3' (corners), 'e wr R2 where normal perp gravity' (walls), walls")->required();
    add_client(cmd, client_);
    add_domain(cmd, domain_);
    cmd.add_option("--robot-id", robot_id_, "whose store (default: the first to answer)");
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override {
    auto client = nodes::QueryClient::create(domain_);
    if (!client) return std::cerr << "wpca: " << client.error().message << "\n", 2;
    auto reply = (*client)->query(query_, robot_id_, std::chrono::milliseconds(static_cast<long>(client_.timeout_s * 1000)),
                                  static_cast<std::uint32_t>(client_.max_results));
    if (!reply) return std::cerr << "wpca: " << reply.error().message << "\n", 2;
    return print_reply(*reply, query_, client_.json);
  }

 private:
  std::string query_;
  ClientOptions client_;
  int domain_ = default_domain();
  std::string robot_id_;
};

}  // namespace

std::unique_ptr<Command> make_query_command() { return std::make_unique<QueryCommand>(); }

}  // namespace wpca::app
