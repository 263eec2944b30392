#include <cstdio>
#include <exception>

#include "command.h"
#include "taskgeo/core/error.h"

namespace taskgeo::apps {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace taskgeo::apps

int main(int argc, char** argv) {
  using namespace taskgeo::apps;
  CLI::App app{"taskgeo: Riemannian geometry of reinforcement-learning task spaces"};
  app.require_subcommand(1);
  std::vector<std::function<void()>> actions;
  std::vector<CLI::App*> subs;
  for (Command& c : Registry()) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    actions.push_back(c.setup(*sub));
    subs.push_back(sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "taskgeo: %s\n", e.what());
    return 2;
  }
  try {
    for (size_t i = 0; i < subs.size(); ++i)
      if (subs[i]->parsed()) actions[i]();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "taskgeo: %s\n", e.what());
    return 1;
  }
  return 0;
}
