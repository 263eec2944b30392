#include <unistd.h>

#include <climits>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>

#include "command.h"
#include "taskgeo/core/error.h"

namespace taskgeo::apps {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}

namespace {

// The directory of the running executable (build tree or install prefix alike).
std::string ExecutableDirectory() {
  char path[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof(path) - 1);
  if (n <= 0) return ".";
  const std::string self(path, static_cast<size_t>(n));
  return self.substr(0, self.find_last_of('/'));
}

// Replaces this process by `executable` beside it, with the same arguments
// (so signals and exit codes are the subcommand's own). Returns only on failure.
int HandOver(const Command& c, char** argv) {
  const std::string target = ExecutableDirectory() + "/" + c.executable;
  argv[0] = const_cast<char*>("taskgeo");
  ::execv(target.c_str(), argv);
  std::fprintf(stderr,
               "taskgeo: '%s' is provided by %s, not found beside taskgeo (%s: %s); "
               "it is built with -DTASKGEO_BUILD_RL=ON\n",
               c.name.c_str(), c.executable.c_str(), target.c_str(), std::strerror(errno));
  return 2;
}

// Refuses an empty value ("--alpha ''") for every option of a subcommand
// that takes one, naming the option: CLI11 would read it as 0 or "".
void RejectEmptyValues(CLI::App& app) {
  const CLI::Validator non_empty(
      [](std::string& value) { return value.empty() ? std::string("an empty value is not accepted") : std::string(); },
      "", "NON-EMPTY");
  for (CLI::Option* option : app.get_options())
    if (option->get_type_size() != 0) option->check(non_empty);
}

std::string Names() {
  std::string names;
  for (const Command& c : Registry()) names += (names.empty() ? "" : ", ") + c.name;
  return names;
}

}  // namespace
}  // namespace taskgeo::apps

int main(int argc, char** argv) {
  using namespace taskgeo::apps;
  if (argc > 1 && argv[1][0] != '-') {
    const Command* found = nullptr;
    for (const Command& c : Registry())
      if (c.name == argv[1]) found = &c;
    if (!found) {
      std::fprintf(stderr, "taskgeo: unknown subcommand '%s' (expected one of: %s)\n", argv[1], Names().c_str());
      return 2;
    }
    if (!found->executable.empty()) return HandOver(*found, argv);
  }
  CLI::App app{"taskgeo: Riemannian geometry of reinforcement-learning task spaces", "taskgeo"};
  app.require_subcommand(1);
  std::vector<std::function<void()>> actions;
  std::vector<CLI::App*> subs;
  for (Command& c : Registry()) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    actions.push_back(c.executable.empty() ? c.setup(*sub) : std::function<void()>());
    RejectEmptyValues(*sub);
    subs.push_back(sub);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ConversionError& e) {
    // "Could not convert: --T = 2147483648": say why.
    std::fprintf(stderr, "taskgeo: %s (not a number of the option's type, or outside its range)\n", e.what());
    return 2;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "taskgeo: %s\n", e.what());
    return 2;
  }
  try {
    for (size_t i = 0; i < subs.size(); ++i)
      if (subs[i]->parsed()) actions[i]();
  } catch (const std::bad_alloc&) {
    // Every size is estimated before allocation; this is the last line, should one be missed.
    std::fprintf(stderr,
                 "taskgeo: out of memory: a size given on the command line asks for more than this machine has\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "taskgeo: %s\n", e.what());
    return 1;
  }
  return 0;
}
