#pragma once
// Skipping a test case whose prerequisite (the shared OpenFace fixture) is absent: call skip()
// and return. ctest then reports the test as Skipped rather than Passed (tests/doctest_main.cpp).

#include <string>

namespace facsimile::test {

/// The exit code of a doctest executable whose test cases were all skipped.
inline constexpr int kSkipReturnCode = 77;

/// Marks the running test case as skipped, saying why.
void skip(const std::string& reason);

}  // namespace facsimile::test
