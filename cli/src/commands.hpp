// Subcommands of `galvaplan`. Each Add* registers its flags on `parent` and returns the function
// that runs it after parsing; the function returns an ExitStatus and throws UsageError on bad
// input.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace galvaplan::cli {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command AddProfileCommand(CLI::App& parent);
Command AddUTurnCommand(CLI::App& parent);
Command AddReproduceCommand(CLI::App& parent);
Command AddSimulateCommand(CLI::App& parent);
Command AddVerifyCommand(CLI::App& parent);
Command AddPlanCommand(CLI::App& parent);
Command AddTrackCommand(CLI::App& parent);
Command AddCalibrateCommand(CLI::App& parent);

}  // namespace galvaplan::cli
