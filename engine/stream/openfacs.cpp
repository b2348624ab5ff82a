#include "stream/openfacs.hpp"

#include <algorithm>
#include <asio.hpp>
#include <cmath>
#include <map>
#include <stdexcept>

namespace facsimile::stream {

double openFacsSpeed(double transition_ms) {
    const double ticks = transition_ms / 1000.0 * kOpenFacsTickHz;
    if (ticks <= 1.0) return 1.0;
    // (1 - speed)^ticks = 0.05: 95% of the way after the transition.
    return std::clamp(1.0 - std::pow(0.05, 1.0 / ticks), 0.01, 1.0);
}

std::string openFacsDatagram(const facs::Expression& expression, double speed) {
    std::map<int, float> largest;
    for (const facs::AuActivation& unit : expression.units) {
        const int au = unit.au == 43 ? 45 : unit.au;
        largest[au] = std::max(largest[au], unit.intensity);
    }
    std::string text = "{";
    for (int au : kOpenFacsAus) {
        const auto found = largest.find(au);
        const long value = found == largest.end() ? 0 : std::lround(found->second * 5.0f);
        text += "\"AU" + std::to_string(au) + "\":" + std::to_string(value) + ",";
    }
    char speed_text[32];
    std::snprintf(speed_text, sizeof speed_text, "%.3f", std::clamp(speed, 0.0, 1.0));
    return text + "\"Speed\":" + speed_text + "}";
}

struct OpenFacsSender::Impl {
    asio::io_context io;
    asio::ip::udp::socket socket{io};
    asio::ip::udp::endpoint to;
};

OpenFacsSender::OpenFacsSender(const HostPort& to, double transition_ms)
    : impl_(std::make_unique<Impl>()), speed_(openFacsSpeed(transition_ms)) {
    try {
        asio::ip::udp::resolver resolver(impl_->io);
        impl_->to = resolver.resolve(to.host, std::to_string(to.port))->endpoint();
        impl_->socket.open(impl_->to.protocol());
    } catch (const std::system_error& error) {
        throw std::runtime_error("--openfacs " + formatHostPort(to.host, to.port) + ": " +
                                 error.code().message());
    }
}

OpenFacsSender::~OpenFacsSender() = default;

void OpenFacsSender::played(std::string_view key_frame) {
    if (key_frame.empty() || key_frame == last_) return;
    last_ = std::string(key_frame);
    facs::Expression expression;
    try {
        expression = facs::parseExpression(key_frame);
    } catch (const facs::NotationError&) {
        return;  // the player only plays what parses; nothing to send otherwise
    }
    const std::string datagram = openFacsDatagram(expression, speed_);
    asio::error_code error;
    impl_->socket.send_to(asio::buffer(datagram), impl_->to, 0, error);
    if (error)
        ++failed_;  // nobody listening (ICMP refused) is no reason to stop playing
    else
        ++sent_;
}

}  // namespace facsimile::stream
