#pragma once
// What `serve` and `relay` share: the Server's command-line options, the run until Ctrl-C, and
// the Server's refusals as command errors.

#include <signal.h>

#include <string>

#include "stream/server.hpp"

namespace CLI {
class App;
}

namespace facsimile::app {

/// The Server's options as typed: the mode and the step are parsed by applyServerOptions().
struct ServerOptions {
    ServerOptions();  ///< threads: one per core
    stream::ServerSettings settings;
    std::string mode = "full";
    double step = 0.02;
};

/// --host, --port, --threads, --window, --max-clients, --ack-timeout, --mode, --tolerance,
/// --step, --max-interval; `peers` names who connects ("clients", "players").
void addServerOptions(CLI::App& command, ServerOptions& options, const std::string& peers);
/// Parses --mode and --step into the settings. Throws CommandError.
void applyServerOptions(ServerOptions& options);

/// SIGINT and SIGTERM blocked from construction to destruction. Made before any thread (the
/// server's, the NATS library's), so that every thread inherits the mask and only wait() sees
/// them.
class StopSignals {
  public:
    StopSignals();
    ~StopSignals();
    StopSignals(const StopSignals&) = delete;
    StopSignals& operator=(const StopSignals&) = delete;
    /// Waits for one; "SIGINT" or "SIGTERM".
    std::string wait();

  private:
    sigset_t signals_;
};

/// A ServerError as a CommandError: "cannot VERB: " and each problem under its flag.
[[noreturn]] void throwServerError(const stream::ServerError& error, const std::string& verb);

}  // namespace facsimile::app
