#include "serving.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <thread>

#include "arguments.hpp"
#include "commands.hpp"

namespace facsimile::app {

ServerOptions::ServerOptions() {
    settings.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void addServerOptions(CLI::App& command, ServerOptions& options, const std::string& peers) {
    stream::ServerSettings& settings = options.settings;
    command.add_option("--host", settings.host, "address to listen on")->capture_default_str();
    command.add_option("--port", settings.port, "TCP port; 0 takes a free one")
        ->capture_default_str();
    command
        .add_option("--threads", settings.threads,
                    "I/O threads the " + peers + " are spread over (default: one per core)")
        ->capture_default_str();
    command
        .add_option("--window", settings.window,
                    "packets one of the " + peers + " may have unacknowledged (1 = stop and wait)")
        ->capture_default_str();
    command
        .add_option("--max-clients", settings.max_clients,
                    peers + " served at once; one more is told \"server full\" and closed")
        ->capture_default_str();
    command
        .add_option("--ack-timeout", settings.ack_timeout_seconds,
                    "close a connection that leaves a packet unacknowledged this many seconds "
                    "while not paused (0 never)")
        ->capture_default_str();
    command
        .add_option("--coalesce", settings.coalesce_seconds,
                    "seconds a packet may be held to share a TCP segment with the next (fewer "
                    "headers, that much more delay; needs --window 2 or more); 0 writes each at "
                    "once")
        ->capture_default_str();
    command
        .add_option("--mode", options.mode,
                    "full (the paper's packets), or the extension changes, keyframes or live for " +
                        peers + " that offer it (docs/protocol.md); others still get full")
        ->capture_default_str();
    command
        .add_option("--tolerance", settings.encoding.tolerance,
                    "keyframes, live: largest miss allowed, AU intensity 0..1")
        ->capture_default_str();
    command
        .add_option("--step", options.step,
                    "changes, keyframes: quantisation step of intensities, whole hundredths")
        ->capture_default_str();
    command
        .add_option(
            "--max-interval", settings.encoding.max_interval,
            "keyframes: seconds between key frames at most; live: seconds without a packet at most")
        ->capture_default_str();
}

void applyServerOptions(ServerOptions& options) {
    options.settings.encoding.mode = parseStreamModeArgument(options.mode);
    options.settings.encoding.step_hundredths = parseStepHundredths(options.step);
}

StopSignals::StopSignals() {
    sigemptyset(&signals_);
    sigaddset(&signals_, SIGINT);
    sigaddset(&signals_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
}

StopSignals::~StopSignals() {
    pthread_sigmask(SIG_UNBLOCK, &signals_, nullptr);
}

std::string StopSignals::wait() {
    int received = 0;
    sigwait(&signals_, &received);
    return received == SIGINT ? "SIGINT" : "SIGTERM";
}

void throwServerError(const stream::ServerError& error, const std::string& verb) {
    if (!error.problems().empty())
        throw CommandError("cannot " + verb + ": " + describeServerProblems(error.problems()));
    throw CommandError(error.what());
}

}  // namespace facsimile::app
