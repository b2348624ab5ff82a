#pragma once
// Shared by the libFuzzer harnesses (tests/fuzz/fuzz_*.cpp). Each harness defines
// LLVMFuzzerTestOneInput; the libFuzzer build links libFuzzer's main, the normal build links
// replay_main.cpp, which runs the harness over its seed corpus under ctest.
//
// A harness must not throw: the documented exceptions of the code under test are caught there,
// anything else escapes and aborts, which libFuzzer reports as a crash. FUZZ_CHECK turns a broken
// invariant into a crash as well.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#ifndef FACSIMILE_FUZZ_DATA_DIR
#error "FACSIMILE_FUZZ_DATA_DIR must name the shipped data folder"
#endif

#define FUZZ_CHECK(condition)                                                                      \
    do {                                                                                           \
        if (!(condition)) {                                                                        \
            std::fprintf(stderr, "%s:%d: invariant broken: %s\n", __FILE__, __LINE__, #condition); \
            std::abort();                                                                          \
        }                                                                                          \
    } while (false)

namespace facsimile::fuzz {

inline std::string_view asText(const std::uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

/// The shipped data folder, for harnesses that need the rig's channels or the expression names.
inline constexpr const char* kDataDir = FACSIMILE_FUZZ_DATA_DIR;

}  // namespace facsimile::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
