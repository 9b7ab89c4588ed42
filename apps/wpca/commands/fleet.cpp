// `wpca fleet` (issue 10 §1): the robots of a DDS domain, live.
//   wpca fleet                 a table refreshed every second (Ctrl-C to stop)
//   wpca fleet --json          wait for discovery, print the fleet once as JSON
//   wpca fleet serve           a Fast DDS Discovery Server for networks without multicast
//   wpca fleet init DIR        a fleet for DDS Security: CA, governance, the `operator` client (issue 11)
//   wpca fleet add DIR NAME    a robot's (or --client's) certificate, key and permissions
//   wpca fleet revoke DIR NAME take a member out (the CRL)
//   wpca fleet list DIR        members, kinds, expiry, revoked (what fleet.json says)
//   wpca fleet list DIR --verify   and each member's files checked on disk with OpenSSL (issue 22 §5):
//                              certificate signed by ca.pem and in date, not in crl.pem, key matching it,
//                              permissions.p7s signed by ca.pem for its subject, governance.p7s signed by
//                              ca.pem; "verified" or "INVALID: <problems>", exit 1 if anything is INVALID
#include <cstdlib>
#include <iostream>
#include <map>
#include <thread>

#include <unistd.h>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "brain_common.hpp"
#include "registry.hpp"
#include "signals.hpp"
#include "wpca/nodes/fleet_node.hpp"
#include "wpca/robot/robot.hpp"
#include "wpca/security/fleet_pki.hpp"

namespace wpca::app {

namespace {

struct FleetOptions {
  int domain = default_domain();
  bool json = false;
  double wait_s = 3.0;
  double gone_after_s = 3.0;
  double duration_s = 0.0;  // 0: until Ctrl-C
  std::string listen = "127.0.0.1:11811";
  // init / add / revoke / list
  std::string dir, name, fleet_name = "wpca";
  int days = 365, ca_days = 3650;
  bool client = false;
  bool verify = false;  // list --verify
  std::string security_dir;  // --security: expiry in the table
};

// Days until `t`, negative when past.
double days_left(std::chrono::system_clock::time_point t) {
  return std::chrono::duration<double>(t - std::chrono::system_clock::now()).count() / 86400.0;
}

// The certificate expiry of each member of the --security fleet (empty without it).
std::map<std::string, security::MemberInfo> fleet_members(const FleetOptions& o) {
  std::map<std::string, security::MemberInfo> out;
  if (o.security_dir.empty()) return out;
  if (auto members = security::list_members(o.security_dir))
    for (auto& m : *members) out.emplace(m.name, m);
  return out;
}

nlohmann::json member_json(const security::MemberInfo& m) {
  return {{"name", m.name},
          {"kind", security::member_kind_name(m.kind)},
          {"serial", m.serial},
          {"subject", m.subject_rfc2253},
          {"not_before", security::iso8601(m.not_before)},
          {"not_after", security::iso8601(m.not_after)},
          {"days_left", days_left(m.not_after)},
          {"revoked", m.revoked}};
}

// One row of `fleet list`; `state` overrides the registry's (valid, expired, revoked), as --verify does.
std::string member_line(const security::MemberInfo& m, std::string state = {}) {
  const double left = days_left(m.not_after);
  if (state.empty()) state = m.revoked ? "revoked" : left < 0 ? "expired" : "valid";
  return fmt::format("{:<20} {:<7} {:<8} {:<21} {:>9.1f} {}\n", m.name, security::member_kind_name(m.kind), state, security::iso8601(m.not_after),
                     left, m.subject_rfc2253);
}

int run_init(const FleetOptions& o) {
  auto fleet = security::init_fleet(o.dir, {o.fleet_name, o.ca_days});
  if (!fleet) {
    std::cerr << "wpca fleet init: " << fleet.error().message << "\n";
    return 1;
  }
  security::IssueOptions tools;
  tools.kind = security::MemberKind::Client;
  tools.days = o.days;
  auto op = security::add_member(o.dir, robot::tools_member(), tools);
  if (!op) {
    std::cerr << "wpca fleet init: " << op.error().message << "\n";
    return 1;
  }
  std::cout << fmt::format(
      "fleet '{}' in {}: CA (ca.pem, ca.key.pem: keep it secret), signed governance (governance.p7s), empty revocation list (crl.pem);\n"
      "member '{}' (client: reads the fleet and asks queries) for the tools, valid until {}\n"
      "next: wpca fleet add {} ROBOT   then   wpca --security {} run PROGRAM --robot-id ROBOT\n",
      fleet->fleet_name, fleet->dir.string(), op->name, security::iso8601(op->not_after), o.dir, o.dir);
  return 0;
}

int run_add(const FleetOptions& o) {
  security::IssueOptions options;
  options.kind = o.client ? security::MemberKind::Client : security::MemberKind::Robot;
  options.days = o.days;
  auto m = security::add_member(o.dir, o.name, options);
  if (!m) {
    std::cerr << "wpca fleet add: " << m.error().message << "\n";
    return 1;
  }
  std::cout << fmt::format("member '{}' ({}) of {}: members/{}/ holds cert.pem, key.pem, permissions.p7s; valid until {}; {}\n", m->name,
                           security::member_kind_name(m->kind), o.dir, m->name, security::iso8601(m->not_after),
                           m->kind == security::MemberKind::Robot ? fmt::format("writes only in partition wpca/{}", m->name)
                                                                  : "reads the fleet and asks queries, writes nothing else");
  return 0;
}

int run_revoke(const FleetOptions& o) {
  auto m = security::revoke_member(o.dir, o.name);
  if (!m) {
    std::cerr << "wpca fleet revoke: " << m.error().message << "\n";
    return 1;
  }
  std::cout << fmt::format("member '{}' revoked (serial {} in crl.pem); members that start from now on refuse it: restart running members, "
                           "and copy crl.pem to every machine of the fleet\n",
                           m->name, m->serial);
  return 0;
}

// `fleet list --verify`: the registry and the files on disk; exit 1 when anything is INVALID.
int run_verify(const FleetOptions& o) {
  auto checked = security::verify_members(o.dir);
  if (!checked) {
    std::cerr << "wpca fleet list: " << checked.error().message << "\n";
    return 1;
  }
  std::vector<std::string> invalid;
  for (const auto& m : checked->members)
    if (!m.verified()) invalid.push_back(m.member.name);
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& m : checked->members) {
      nlohmann::json j = member_json(m.member);
      j["verified"] = m.verified();
      j["problems"] = m.problems;
      out.push_back(std::move(j));
    }
    std::cout << nlohmann::json{{"fleet", o.dir},
                                {"verified", checked->verified()},
                                {"fleet_problems", checked->problems},
                                {"members", out}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << fmt::format("{:<20} {:<7} {:<8} {:<21} {:>9} {}\n", "MEMBER", "KIND", "STATE", "EXPIRES (UTC)", "DAYS LEFT", "SUBJECT");
    for (const auto& m : checked->members) {
      std::cout << member_line(m.member, m.verified() ? "verified" : "INVALID");
      if (!m.verified()) std::cout << fmt::format("  INVALID: {}\n", fmt::join(m.problems, "; "));
    }
    std::cout << (checked->problems.empty() ? std::string("fleet files (ca.pem, crl.pem, governance.p7s): verified\n")
                                            : fmt::format("fleet files: INVALID: {}\n", fmt::join(checked->problems, "; ")));
  }
  if (checked->verified()) {
    std::cerr << fmt::format("wpca fleet list --verify: {} verified: the fleet's files and all {} member(s)\n", o.dir,
                             checked->members.size());
    return 0;
  }
  std::vector<std::string> summary;
  if (!invalid.empty())
    summary.push_back(fmt::format("{} of {} member(s) fail ({})", invalid.size(), checked->members.size(), fmt::join(invalid, ", ")));
  if (!checked->problems.empty())
    summary.push_back(fmt::format("{} problem(s) with the fleet's own files (ca.pem, crl.pem, governance.p7s)", checked->problems.size()));
  std::cerr << fmt::format("wpca fleet list --verify: {} is INVALID: {}\n", o.dir, fmt::join(summary, "; "));
  return 1;
}

int run_members(const FleetOptions& o) {
  if (o.verify) return run_verify(o);
  auto members = security::list_members(o.dir);
  if (!members) {
    std::cerr << "wpca fleet list: " << members.error().message << "\n";
    return 1;
  }
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& m : *members) out.push_back(member_json(m));
    std::cout << nlohmann::json{{"fleet", o.dir}, {"members", out}}.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("{:<20} {:<7} {:<8} {:<21} {:>9} {}\n", "MEMBER", "KIND", "STATE", "EXPIRES (UTC)", "DAYS LEFT", "SUBJECT");
  for (const auto& m : *members) std::cout << member_line(m);
  return 0;
}

nlohmann::json peer_json(const nodes::PeerInfo& p) {
  return {{"robot", p.robot},
          {"alive", p.alive},
          {"silent_s", p.silent_s},
          {"pid", p.pid},
          {"host", p.host},
          {"heartbeat", p.heartbeat},
          {"comebacks", p.comebacks},
          {"program", p.state.program},
          {"goal", p.state.goal},
          {"plan", p.state.plan},
          {"state", p.state.state},
          {"last_cycle", p.state.last_cycle},
          {"belief_count", p.state.belief_count},
          {"world_frame_known", p.state.world_frame_known},
          {"done", p.state.done},
          {"message", p.state.message}};
}

nlohmann::json peer_json_with_certificate(const nodes::PeerInfo& p, const std::map<std::string, security::MemberInfo>& members) {
  nlohmann::json j = peer_json(p);
  if (const auto m = members.find(p.robot); m != members.end()) j["certificate"] = member_json(m->second);
  return j;
}

std::string table(const std::vector<nodes::PeerInfo>& peers, const FleetOptions& o, const std::string& hint) {
  const auto members = fleet_members(o);
  std::string out = fmt::format("{:<16} {:<6} {:>8} {:<22} {:<24} {:>7} {:>8} {:<6}{}\n", "ROBOT", "STATE", "SILENT", "PROGRAM", "PLAN / STATE", "CYCLE",
                                "BELIEFS", "FRAME", members.empty() ? "" : " CERT EXPIRES (UTC)");
  for (const auto& p : peers) {
    std::string program = p.state.program;
    if (const auto slash = program.rfind('/'); slash != std::string::npos) program = program.substr(slash + 1);
    out += fmt::format("{:<16} {:<6} {:>7.1f}s {:<22} {:<24} {:>7} {:>8} {:<6}\n", p.robot, p.alive ? "alive" : "gone", p.silent_s, program.substr(0, 22),
                       (p.state.plan + " / " + p.state.state).substr(0, 24), p.state.last_cycle, p.state.belief_count,
                       p.state.world_frame_known ? "world" : "-");
    if (!members.empty()) {
      out.pop_back();
      const auto m = members.find(p.robot);
      out += m == members.end() ? " ?\n"
                                : fmt::format(" {}{}\n", security::iso8601(m->second.not_after), m->second.revoked ? " (revoked)" : "");
    }
  }
  if (peers.empty()) out += hint.empty() ? "(no robot heard yet)\n" : "(no robot heard yet: " + hint + ")\n";
  return out;
}

int run_list(const FleetOptions& o) {
  // The nodes log to stdout at info: --json keeps stdout for the JSON.
  if (o.json) spdlog::set_level(spdlog::level::warn);
  nodes::FleetOptions options;
  options.gone_after = std::chrono::milliseconds(static_cast<long>(o.gone_after_s * 1000));
  auto observer = nodes::FleetNode::start({o.domain, ""}, options, {}, [json = o.json](const nodes::FleetEvent& e) {
    if (!json) std::cerr << fmt::format("wpca fleet: {} {}{}\n", e.robot, nodes::fleet_event_name(e.kind), e.detail.empty() ? "" : " (" + e.detail + ")");
  });
  if (!observer) {
    std::cerr << "wpca fleet: " << observer.error().message << "\n";
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  if (o.json) {
    while (!stop_requested() && elapsed() < o.wait_s) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    nlohmann::json robots = nlohmann::json::array();
    const auto members = fleet_members(o);
    for (const auto& p : (*observer)->peers()) robots.push_back(peer_json_with_certificate(p, members));
    std::cout << nlohmann::json{{"domain", o.domain}, {"robots", robots}}.dump(2) << "\n";
    if (robots.empty())
      if (const std::string hint = (*observer)->refusal_hint(); !hint.empty()) std::cerr << "wpca fleet: no robot heard: " << hint << "\n";
    return 0;
  }
  std::cerr << fmt::format("wpca fleet: watching DDS domain {} (robots silent for {:.1f} s are gone); Ctrl-C to stop\n", o.domain,
                           o.gone_after_s);
  const bool tty = isatty(1);
  while (!stop_requested() && (o.duration_s <= 0 || elapsed() < o.duration_s)) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    if (tty) std::cout << "\x1b[H\x1b[2J";  // refresh in place on a terminal; a log gets one table a second
    std::cout << fmt::format("fleet on DDS domain {} at {:.0f} s\n", o.domain, elapsed()) << table((*observer)->peers(), o, (*observer)->refusal_hint()) << std::flush;
  }
  return 0;
}

int run_serve(const FleetOptions& o) {
  auto server = nodes::DiscoveryServer::start(o.listen);
  if (!server) {
    std::cerr << "wpca fleet serve: " << server.error().message << "\n";
    return 1;
  }
  std::cerr << fmt::format("wpca fleet serve: Discovery Server listening on {} (UDP); robots join it with --discovery-server {}; Ctrl-C to stop\n",
                           (*server)->address(), (*server)->address());
  std::size_t last = 0;
  const auto start = std::chrono::steady_clock::now();
  while (!stop_requested() &&
         (o.duration_s <= 0 || std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < o.duration_s)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (const std::size_t n = (*server)->clients(); n != last) {
      std::cerr << fmt::format("wpca fleet serve: {} participant(s) registered\n", n);
      last = n;
    }
  }
  return 0;
}

class FleetCommand final : public Command {
 public:
  std::string name() const override { return "fleet"; }
  std::string summary() const override { return "the robots on a DDS domain: alive or gone, what they run and know"; }
  void configure(CLI::App& cmd) override {
    cmd.add_option("--domain", o_.domain, "DDS domain id, 0..232 (default: $WPCA_DOMAIN, else 0)")->check(CLI::Range(0, 232))->capture_default_str();
    cmd.add_flag("--json", o_.json, "print the fleet once as JSON (after --wait seconds of discovery)");
    cmd.add_option("--wait", o_.wait_s, "seconds of discovery before --json prints")->check(CLI::PositiveNumber)->capture_default_str();
    cmd.add_option("--gone-after", o_.gone_after_s, "seconds of silence after which a robot is gone")->check(CLI::PositiveNumber)->capture_default_str();
    cmd.add_option("--duration", o_.duration_s, "stop after this many seconds (default: at Ctrl-C)")->check(CLI::NonNegativeNumber);
    cmd.footer("Without multicast: `wpca fleet serve` here, and `--discovery-server HOST:PORT` on this and every other wpca command.");
    serve_ = cmd.add_subcommand("serve", "run a Fast DDS Discovery Server (for networks without multicast)");
    serve_->add_option("--listen", o_.listen, "HOST:PORT to listen on (UDP)")->capture_default_str();
    serve_->add_option("--duration", o_.duration_s, "stop after this many seconds (default: at Ctrl-C)")->check(CLI::NonNegativeNumber);

    // DDS Security: the fleet's PKI, a folder (no DDS).
    init_ = cmd.add_subcommand("init", "create a fleet for DDS Security in DIR: a CA, signed governance, a revocation list, the `operator` client");
    init_->add_option("dir", o_.dir, "the fleet folder to create (must not hold a fleet)")->required();
    init_->add_option("--name", o_.fleet_name, "the fleet's name (in every certificate)")->capture_default_str();
    init_->add_option("--ca-days", o_.ca_days, "days the CA is valid")->check(CLI::Range(1, 36500))->capture_default_str();
    init_->add_option("--days", o_.days, "days the operator's certificate is valid")->check(CLI::Range(1, 36500))->capture_default_str();
    add_ = cmd.add_subcommand("add", "issue a member's certificate, key and permissions (a robot writes only in wpca/NAME)");
    add_->add_option("dir", o_.dir, "the fleet folder")->required()->check(CLI::ExistingDirectory);
    add_->add_option("name", o_.name, "the member: a robot id, or a client's name with --client")->required();
    add_->add_flag("--client", o_.client, "a query client: reads the fleet and asks queries, writes nothing else");
    add_->add_option("--days", o_.days, "days the certificate is valid")->check(CLI::Range(1, 36500))->capture_default_str();
    revoke_ = cmd.add_subcommand("revoke", "take a member out: its serial goes into the fleet's revocation list (crl.pem)");
    revoke_->add_option("dir", o_.dir, "the fleet folder")->required()->check(CLI::ExistingDirectory);
    revoke_->add_option("name", o_.name, "the member")->required();
    list_ = cmd.add_subcommand("list", "the members of a fleet folder: kind, certificate expiry, revoked (--verify: checked on disk)");
    list_->add_option("dir", o_.dir, "the fleet folder")->required()->check(CLI::ExistingDirectory);
    list_->add_flag("--json", o_.json, "as JSON (with --verify: \"verified\" and \"problems\" per member, \"fleet_problems\")");
    list_->add_flag("--verify", o_.verify,
                    "check each member's files on disk with OpenSSL, not only fleet.json: its certificate signed by ca.pem and in date, "
                    "not in crl.pem (itself signed by ca.pem), its key matching it, its permissions.p7s signed by ca.pem for the "
                    "certificate's subject; and governance.p7s signed by ca.pem. STATE is \"verified\" or INVALID with the problems; "
                    "exit 1 if any");
  }
  // init, add, revoke, list manage a folder: no DDS, and no --security.
  bool uses_security() const override { return !(init_->parsed() || add_->parsed() || revoke_->parsed() || list_->parsed()); }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions& app) override {
    // With --security: the fleet folder, so the table shows each robot's certificate expiry.
    if (uses_security()) o_.security_dir = app.security_dir;
    if (serve_->parsed()) return run_serve(o_);
    if (init_->parsed()) return run_init(o_);
    if (add_->parsed()) return run_add(o_);
    if (revoke_->parsed()) return run_revoke(o_);
    if (list_->parsed()) return run_members(o_);
    return run_list(o_);
  }

 private:
  FleetOptions o_;
  CLI::App *serve_ = nullptr, *init_ = nullptr, *add_ = nullptr, *revoke_ = nullptr, *list_ = nullptr;
};

}  // namespace

std::unique_ptr<Command> make_fleet_command() { return std::make_unique<FleetCommand>(); }

}  // namespace wpca::app
