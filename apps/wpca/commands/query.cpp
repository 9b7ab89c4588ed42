// `wpca query 'WP'`: a shape query to a running store: a WP pattern, a pattern with `where`, or a named query.
#include <chrono>
#include <cmath>
#include <iostream>
#include <regex>
#include <sstream>

#include <fmt/format.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "wpca/nodes/query_client.hpp"

namespace wpca::app {

namespace {

// `--nearest X,Y[,Z]` (metres) as the query's nearest_to((X, Y, Z) m), which
// the store evaluates (docs/language.md, Queries): TEXT where (REST) and
// nearest_to(...), TEXT where nearest_to(...) without a where. Error text
// when the point is not 2 or 3 finite numbers or the text is `*`.
Expected<std::string> with_nearest(const std::string& text, const std::string& point) {
  std::vector<double> xyz;
  std::stringstream in(point);
  for (std::string item; std::getline(in, item, ',');) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    while (end != nullptr && *end == ' ') ++end;
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x))
      return Error{ErrorCode::Invalid, fmt::format("--nearest {}: '{}' is not a number (give X,Y or X,Y,Z in metres)", point, item)};
    xyz.push_back(x);
  }
  if (xyz.size() != 2 && xyz.size() != 3)
    return Error{ErrorCode::Invalid, fmt::format("--nearest {}: give X,Y or X,Y,Z in metres", point)};
  if (xyz.size() == 2) xyz.push_back(0.0);
  std::string trimmed = text;
  while (!trimmed.empty() && (std::isspace(static_cast<unsigned char>(trimmed.back())) || trimmed.back() == ';')) trimmed.pop_back();
  if (trimmed.find_first_not_of(" \t") == std::string::npos || trimmed == "*" || trimmed.find_first_not_of(" \t*") == std::string::npos)
    return Error{ErrorCode::Invalid, "--nearest needs a WP pattern or a query name (e.g. walls, 'O wr R where radius < 0.5 m'), not *"};
  const auto num = [](double x) {  // fixed notation (the language has no exponents), trailing zeros dropped
    std::string t = fmt::format("{:.6f}", x);
    while (t.back() == '0') t.pop_back();
    if (t.back() == '.') t.pop_back();
    return t == "-0" ? std::string("0") : t;
  };
  const std::string nearest = fmt::format("nearest_to(({}, {}, {}) m)", num(xyz[0]), num(xyz[1]), num(xyz[2]));
  const auto strip = [](std::string t) {
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
    while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.erase(t.begin());
    return t;
  };
  std::smatch m;
  if (std::regex_search(trimmed, m, std::regex(R"(\bwhere\b)")))
    return fmt::format("{} where ({}) and {}", strip(trimmed.substr(0, static_cast<std::size_t>(m.position(0)))),
                       strip(trimmed.substr(static_cast<std::size_t>(m.position(0) + m.length(0)))), nearest);
  return fmt::format("{} where {}", trimmed, nearest);
}

class QueryCommand final : public Command {
 public:
  std::string name() const override { return "query"; }
  std::string summary() const override { return "ask a running store a shape query: a WP pattern, a pattern with `where`, or a named query"; }
  void configure(CLI::App& cmd) override {
    cmd.add_option("query", query_, "e.g. 'e wr [R x R] wr Z3' (corners), 'e wr R2 where normal perp gravity' (walls), walls")->required();
    add_client(cmd, client_);
    add_domain(cmd, domain_);
    cmd.add_option("--robot-id", robot_id_, "whose store (default: the first to answer)");
    cmd.add_option("--nearest", nearest_,
                   "X,Y[,Z] in metres: only the match nearest that point (the query's nearest_to((X, Y, Z) m)), e.g. walls --nearest 1,2");
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions&) override {
    std::string text = query_;
    if (!nearest_.empty()) {
      auto t = with_nearest(query_, nearest_);
      if (!t) return std::cerr << "wpca query: " << t.error().message << "\n", 2;
      text = std::move(*t);
    }
    auto client = nodes::QueryClient::create(domain_);
    if (!client) return std::cerr << "wpca: " << client.error().message << "\n", 2;
    auto reply = (*client)->query(text, robot_id_, std::chrono::milliseconds(static_cast<long>(client_.timeout_s * 1000)),
                                  static_cast<std::uint32_t>(client_.max_results));
    if (!reply) return std::cerr << "wpca: " << reply.error().message << "\n", 2;
    return print_reply(*reply, text, client_.json);
  }

 private:
  std::string query_;
  ClientOptions client_;
  int domain_ = default_domain();
  std::string robot_id_;
  std::string nearest_;
};

}  // namespace

std::unique_ptr<Command> make_query_command() { return std::make_unique<QueryCommand>(); }

}  // namespace wpca::app
