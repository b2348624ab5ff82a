#pragma once
// Subcommands of the `facsimile` executable. Each add* function registers one subcommand on
// the application; its callback runs the command and sets the exit code through CommandError.

#include <stdexcept>
#include <string>

namespace CLI {
class App;
}

namespace facsimile::app {

/// Thrown by a command for bad input or a failed operation; main prints it and exits non-zero.
class CommandError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

void addRenderCommand(CLI::App& app);
void addRigCommand(CLI::App& app);
void addServeCommand(CLI::App& app);
void addPlayCommand(CLI::App& app);
void addBlendCommand(CLI::App& app);
void addMixCommand(CLI::App& app);
void addEncodeCommand(CLI::App& app);
void addBenchCommand(CLI::App& app);
void addRelayCommand(CLI::App& app);

}  // namespace facsimile::app
