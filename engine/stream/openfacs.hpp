#pragma once
// OpenFACS out (docs/ingest.md): phuselab's openFACS face (an Unreal Engine 4 app) listens on UDP
// port 5000 for one JSON object a datagram: its 18 AUs as whole numbers 0..5 and "Speed", the
// per-tick blend factor 0..1 towards the new values. It copies a datagram into 1,024 bytes
// without a check, so every datagram stays under that.
//
// AUs it does not have are lost; a one-sided AU is sent at its larger side; AU 43 (eyes closed)
// is sent as its AU 45, the only eye closure it can show.

#include <array>
#include <memory>
#include <string>
#include <string_view>

#include "facs/notation.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {

inline constexpr int kOpenFacsDefaultPort = 5000;
inline constexpr std::size_t kOpenFacsMaxDatagram = 1024;
/// OpenFACS's AUs in the order its own client sends them.
inline constexpr std::array<int, 18> kOpenFacsAus{1,  2,  4,  5,  6,  7,  9,  10, 12,
                                                  14, 15, 17, 20, 23, 25, 26, 28, 45};
/// The app's frame rate that Speed is a per-tick factor at (Unreal's usual 60 Hz).
inline constexpr double kOpenFacsTickHz = 60.0;

/// The per-tick blend factor that brings OpenFACS 95% of the way in `transition_ms` (1 for none).
double openFacsSpeed(double transition_ms);

/// {"AU1":0,...,"AU45":5,"Speed":0.25} for `expression`.
std::string openFacsDatagram(const facs::Expression& expression, double speed);

/// Sends datagrams to an OpenFACS face. One thread only (play's main thread).
class OpenFacsSender {
  public:
    /// Throws std::runtime_error naming the address when it cannot be resolved.
    OpenFacsSender(const HostPort& to, double transition_ms);
    ~OpenFacsSender();

    /// A played key frame (its canonical packet): sends it unless it is the one sent last.
    void played(std::string_view key_frame);
    std::size_t sent() const { return sent_; }
    std::size_t failed() const { return failed_; }

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::string last_;
    double speed_;
    std::size_t sent_ = 0;
    std::size_t failed_ = 0;
};

}  // namespace facsimile::stream
