#include "stream/interpolation.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace facsimile::stream {

TransitionChain::TransitionChain(std::size_t width)
    : values_(width, 0.0f), from_(width, 0.0f), to_(width, 0.0f) {}

void TransitionChain::advance(Clock::time_point now, const NextKeyFrame& next,
                              const Reached& reached) {
    std::optional<Clock::time_point> chain_from;
    while (true) {
        if (interpolating_) {
            const Clock::time_point end = start_ + duration_;
            if (now < end) {
                const double t = std::chrono::duration<double>(now - start_) /
                                 std::chrono::duration<double>(duration_);
                progress_ = std::clamp(t, 0.0, 1.0);
                const auto weight = static_cast<float>(progress_);
                for (std::size_t i = 0; i < values_.size(); ++i)
                    values_[i] = from_[i] + (to_[i] - from_[i]) * weight;
                return;
            }
            values_ = to_;
            progress_ = 1.0;
            interpolating_ = false;
            if (reached) reached(start_, end, now);
            chain_from = end;
        }
        std::optional<Transition> key = next ? next() : std::nullopt;
        if (!key) return;
        if (key->target.size() != values_.size())
            throw std::invalid_argument("a key frame has " + std::to_string(key->target.size()) +
                                        " values for a chain of " + std::to_string(values_.size()));
        from_ = values_;
        to_ = std::move(key->target);
        duration_ = std::max(key->duration, Clock::duration::zero());
        start_ = chain_from ? *chain_from : now;
        chain_from.reset();
        interpolating_ = true;
        progress_ = 0.0;
    }
}

}  // namespace facsimile::stream
