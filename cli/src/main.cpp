// galvaplan SUBCOMMAND [options] — see `galvaplan --help` and docs/architecture.md, the command
// line. Exit status: 0 success, 1 the job ran but failed, 2 bad input or usage.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cleanup.hpp"
#include "cli_common.hpp"
#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace galvaplan::cli;
  // MUMPS (Ipopt's linear solver) allocates and frees its workspaces at every factorization;
  // with glibc's default, adaptive thresholds they go back to the kernel each time and come back
  // as page faults — a quarter to a third of a collocation solve (docs/performance.md). The
  // command-line tool owns its process, so it keeps freed memory (library users can do the same
  // with mallopt or GLIBC_TUNABLES).
  InstallCleanupHandlers();  // an interrupted command leaves no temporary behind
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{
      "galvaplan: electric-field schedules that steer a Paramecium cell (model of "
      "Ogawa et al. 2006)"};
  app.require_subcommand(1);
  std::vector<Command> commands = {AddProfileCommand(app),   AddUTurnCommand(app),
                                   AddReproduceCommand(app), AddSimulateCommand(app),
                                   AddVerifyCommand(app),    AddPlanCommand(app),
                                   AddTrackCommand(app),     AddCalibrateCommand(app)};

  if (argc > 1 && argv[1][0] != '-') {
    const std::string name = argv[1];
    bool known = false;
    std::string names;
    for (const Command& command : commands) {
      known = known || command.app->get_name() == name;
      names += (names.empty() ? "" : ", ") + command.app->get_name();
    }
    if (!known) {
      std::cerr << "galvaplan: unknown subcommand '" << name << "'; expected one of: " << names
                << " (see galvaplan --help)\n";
      return kExitBadInput;
    }
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message
    return kExitBadInput;
  }

  for (const Command& command : commands) {
    if (!command.app->parsed()) continue;
    try {
      return command.run();
    } catch (const UsageError& e) {
      std::cerr << "galvaplan " << command.app->get_name() << ": error: " << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::invalid_argument& e) {
      std::cerr << "galvaplan " << command.app->get_name() << ": error: " << e.what() << "\n";
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::cerr << "galvaplan " << command.app->get_name() << ": failed: " << e.what() << "\n";
      return kExitJobFailed;
    }
  }
  return kExitBadInput;
}
