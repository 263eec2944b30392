#pragma once
// Each subcommand of `taskgeo` lives in its own apps/cmd_*.cpp and registers
// itself here, so adding one touches no other file. Subcommands parse,
// call the library and print or write; no mathematics lives in apps/.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace taskgeo::apps {

struct Command {
  Command(std::string name_, std::string description_, std::function<std::function<void()>(CLI::App& app)> setup_,
          std::string executable_ = "")
      : name(std::move(name_)),
        description(std::move(description_)),
        setup(std::move(setup_)),
        executable(std::move(executable_)) {}
  std::string name;
  std::string description;
  // Declares the subcommand's options on `app` and returns the action to
  // run once parsing succeeded.
  std::function<std::function<void()>(CLI::App& app)> setup;
  // Non-empty: the subcommand lives in this executable, installed beside
  // the running one, which is exec'd with the same arguments (setup unused).
  std::string executable;
};

std::vector<Command>& Registry();

struct Registration {
  explicit Registration(Command c) { Registry().push_back(std::move(c)); }
};

}  // namespace taskgeo::apps
