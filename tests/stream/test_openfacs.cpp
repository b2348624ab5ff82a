// OpenFACS out: the datagram's 18 AUs in 0..5 and Speed, its size limit, and the sender on
// loopback read back by a UDP receiver of our own.

#include <doctest/doctest.h>

#include <asio.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "stream/openfacs.hpp"

using namespace facsimile;

TEST_CASE("openfacs: a datagram holds the 18 AUs in 0..5 and Speed") {
    const std::string datagram =
        stream::openFacsDatagram(facs::parseExpression("{1:0.5,L12:0.6,R12:0.2,26,43,51}"), 0.25);
    const nlohmann::json json = nlohmann::json::parse(datagram);
    CHECK(json.size() == 19);
    for (int au : stream::kOpenFacsAus) CHECK(json.contains("AU" + std::to_string(au)));
    CHECK(json["AU1"] == 3);   // 0.5 * 5 = 2.5, rounded away from zero
    CHECK(json["AU12"] == 3);  // the larger side
    CHECK(json["AU26"] == 5);
    CHECK(json["AU45"] == 5);  // eyes closed, as the closure OpenFACS shows
    CHECK(json["AU2"] == 0);
    CHECK_FALSE(json.contains("AU51"));  // no head in OpenFACS: lost
    CHECK(json["Speed"] == 0.25);
    // Every AU at its most, the longest it gets: well under OpenFACS's buffer.
    facs::Expression all;
    for (int au : stream::kOpenFacsAus) all.units.push_back({au, 1.0f, facs::Side::Both});
    CHECK(stream::openFacsDatagram(all, 1.0).size() < stream::kOpenFacsMaxDatagram);
}

TEST_CASE("openfacs: Speed brings the face 95% of the way in the player's transition") {
    CHECK(stream::openFacsSpeed(1.0) == 1.0);           // under a tick: jump
    const double speed = stream::openFacsSpeed(500.0);  // 30 ticks at 60 Hz
    CHECK(std::pow(1.0 - speed, 30.0) == doctest::Approx(0.05));
    CHECK(stream::openFacsSpeed(1e9) == 0.01);
}

TEST_CASE("openfacs: the sender sends each new key frame once, to a receiver on loopback") {
    asio::io_context io;
    asio::ip::udp::socket face(io, asio::ip::udp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
    stream::OpenFacsSender sender({"127.0.0.1", face.local_endpoint().port()}, 1.0);
    sender.played("");  // before any key frame: nothing
    sender.played("{12:0.6}");
    sender.played("{12:0.6}");  // still playing towards it: nothing more
    sender.played("{26}");
    CHECK(sender.sent() == 2);
    char buffer[2048];
    asio::ip::udp::endpoint from;
    std::size_t got = face.receive_from(asio::buffer(buffer), from);
    nlohmann::json json = nlohmann::json::parse(std::string(buffer, got));
    CHECK(json["AU12"] == 3);
    CHECK(json["Speed"] == 1.0);
    got = face.receive_from(asio::buffer(buffer), from);
    json = nlohmann::json::parse(std::string(buffer, got));
    CHECK(json["AU12"] == 0);
    CHECK(json["AU26"] == 5);
    face.non_blocking(true);
    asio::error_code error;
    face.receive_from(asio::buffer(buffer), from, 0, error);
    CHECK(error == asio::error::would_block);  // exactly two came
}
