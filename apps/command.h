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
  std::string name;
  std::string description;
  // Declares the subcommand's options on `app` and returns the action to
  // run once parsing succeeded.
  std::function<std::function<void()>(CLI::App& app)> setup;
};

std::vector<Command>& Registry();

struct Registration {
  explicit Registration(Command c) { Registry().push_back(std::move(c)); }
};

}  // namespace taskgeo::apps
