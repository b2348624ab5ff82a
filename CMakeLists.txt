cmake_minimum_required(VERSION 3.25)
project(facsimile VERSION 0.1.0
        DESCRIPTION "FACS-driven facial animation on a Waters muscle rig, animated from AU streams"
        LANGUAGES CXX)
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(cmake/compile_time.cmake)

# Warnings are errors in the team's builds (`make`, `make test`, CI turn FACSIMILE_WERROR on), not
# in a user's or packager's plain configure: another compiler version may warn where ours does not.
option(FACSIMILE_WERROR "Treat compiler warnings as errors" OFF)
add_compile_options(-Wall -Wextra -Wpedantic)
if(FACSIMILE_WERROR)
  add_compile_options(-Werror)
  # GCC 12's flow-based string warnings report std::string concatenations as out-of-bounds
  # memcpys once enough is inlined into one function (GCC bugs 105329, 105651); unity batches
  # make that depend on which files share a batch, so a new file elsewhere can trip them. They
  # stay warnings, printed, but do not fail the team's builds.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-error=stringop-overflow -Wno-error=array-bounds -Wno-error=restrict)
  endif()
endif()

# FACSIMILE_SANITIZE=thread or address builds everything with that sanitizer (`make test` runs
# the stream tests under ThreadSanitizer in build-tsan, and every test under address in
# build-asan). "address" means AddressSanitizer with LeakSanitizer and UndefinedBehaviorSanitizer,
# plus float-cast-overflow (not part of GCC's -fsanitize=undefined); undefined behaviour aborts
# the test instead of printing and going on.
set(FACSIMILE_SANITIZE "" CACHE STRING "Sanitizer to build with: thread, address or empty for none")
set_property(CACHE FACSIMILE_SANITIZE PROPERTY STRINGS "" thread address)
if(FACSIMILE_SANITIZE)
  if(NOT FACSIMILE_SANITIZE MATCHES "^(thread|address)$")
    message(FATAL_ERROR "FACSIMILE_SANITIZE='${FACSIMILE_SANITIZE}': expected thread or address")
  endif()
  set(SANITIZER_FLAGS -fsanitize=${FACSIMILE_SANITIZE})
  if(FACSIMILE_SANITIZE STREQUAL "address")
    set(SANITIZER_FLAGS -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all)
  endif()
  # -Og -g1 whatever the build type: the checks and the tests are the same, reports still name
  # file and line (line tables), and most of a sanitizer build's time is the optimiser working
  # on instrumented code: -Og compiles in about 60% of -O1's time and a third of -O2 -g's
  # (docs/reliability.md, "Compile time").
  add_compile_options(${SANITIZER_FLAGS} -fno-omit-frame-pointer -Og -g1)
  add_link_options(${SANITIZER_FLAGS})
  if(FACSIMILE_SANITIZE STREQUAL "thread")
    # ThreadSanitizer does not model std::atomic_thread_fence (GCC warns, -Werror fails). asio's
    # fenced blocks only duplicate the ordering its scheduler's mutex already gives; drop them.
    add_compile_definitions(ASIO_DISABLE_FENCED_BLOCK)
  endif()
endif()

find_package(PkgConfig REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# FACSvatar in and out (docs/ingest.md): ZeroMQ, with the header-only cppzmq over it.
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

# Where the shipped data lives: the source tree's data/ for a build tree, and
# <prefix>/share/facsimile once installed, found from the executable's own folder
# (engine/face/data_paths.hpp); FACSIMILE_DATA_DIR in the environment overrides both.
set(FACSIMILE_DATA_DIR "${CMAKE_SOURCE_DIR}/data")
set(FACSIMILE_INSTALL_DATADIR "${CMAKE_INSTALL_DATADIR}/facsimile")
file(RELATIVE_PATH FACSIMILE_INSTALLED_DATA_FROM_EXE "/${CMAKE_INSTALL_BINDIR}"
     "/${FACSIMILE_INSTALL_DATADIR}")
# Where the shared fixtures sit beside the project (tests skip when absent).
set(FACSIMILE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared")

# BUILD_TESTING=OFF builds only the program (the Release build of `make package`).
option(BUILD_TESTING "Build the tests and benchmarks" ON)

add_subdirectory(engine)
add_subdirectory(ui)
add_subdirectory(app)
if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(tests)
endif()

include(cmake/install.cmake)
