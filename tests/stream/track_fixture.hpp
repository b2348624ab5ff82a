#pragma once
// Synthetic AU tracks as sources, for the encoding tests.

#include "facs/notation.hpp"
#include "stream/encoding.hpp"
#include "stream/source.hpp"

/// A source whose packets are `track`'s frames, as a timed script.
inline facsimile::stream::StreamSource sourceOfTrack(const facsimile::stream::AuTrack& track) {
    using namespace facsimile;
    stream::StreamSource source;
    source.origin = "synthetic";
    source.timed = true;
    for (std::size_t i = 0; i < track.frameCount(); ++i) {
        facs::Expression expression;
        for (std::size_t c = 0; c < track.channels.size(); ++c)
            if (track.values[i][c] > 0.0f)
                expression.units.push_back(
                    {track.channels[c].au, track.values[i][c], track.channels[c].side});
        source.frames.push_back(
            {facs::formatPacket(expression), track.seconds[i], static_cast<int>(i + 1)});
    }
    return source;
}
