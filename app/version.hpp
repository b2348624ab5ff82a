#pragma once
// The version of facsimile (CMake's project(VERSION)) and the commit it was built from (git
// describe, "-dirty" when the checkout had changes, "unknown" outside a git checkout). Defined
// in a file generated at build time by cmake/write_version.cmake.

namespace facsimile::app {

const char* version();
const char* buildCommit();

}  // namespace facsimile::app
