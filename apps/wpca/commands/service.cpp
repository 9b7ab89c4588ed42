// `wpca service NAME`: one service of the robot as its own process, on the
// same DDS topics as `wpca replay` and `wpca run` (registry.cpp lists them).
#include "registry.hpp"

namespace wpca::app {

namespace {

class ServiceCommand final : public Command {
 public:
  std::string name() const override { return "service"; }
  std::string summary() const override { return "run one service as its own process (the same DDS topics as `wpca replay`)"; }
  void configure(CLI::App& cmd) override {
    cmd.require_subcommand(1);
    for (const auto& service : services_) parsed_by_.emplace_back(add_command(cmd, *service), service.get());
  }
  bool handles_stop_signals() const override { return true; }
  int run(const AppOptions& app) override {
    for (const auto& [cmd, service] : parsed_by_)
      if (cmd->parsed()) return service->run(app);
    return 2;  // require_subcommand(1): not reached
  }

 private:
  Commands services_ = make_service_commands();
  std::vector<std::pair<CLI::App*, Command*>> parsed_by_;
};

}  // namespace

std::unique_ptr<Command> make_service_command() { return std::make_unique<ServiceCommand>(); }

}  // namespace wpca::app
