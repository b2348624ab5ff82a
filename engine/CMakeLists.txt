# Engine core: no OpenGL, no ImGui, no GLFW. Each folder is its own library so that a wrong
# include fails to link. `facsimile_layer(name folder deps...)` builds one folder.
function(facsimile_layer name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

facsimile_layer(facsimile_face face glm::glm nlohmann_json::nlohmann_json)
target_compile_definitions(facsimile_face PRIVATE FACSIMILE_DEFAULT_DATA_DIR="${FACSIMILE_DATA_DIR}"
                           FACSIMILE_INSTALLED_DATA_FROM_EXE="${FACSIMILE_INSTALLED_DATA_FROM_EXE}")
facsimile_layer(facsimile_facs facs facsimile_face)
facsimile_precompile(facsimile_facs nlohmann/json.hpp)
# Networking: standalone asio (Debian libasio-dev, header-only), without Boost.
# NATS: the official C client (Debian libnats-dev), for publishing, relays and direct players.
# Through pkg-config: bookworm's CMake config names a static library the package does not ship.
find_package(PkgConfig REQUIRED)
pkg_check_modules(NATS REQUIRED IMPORTED_TARGET libnats)
facsimile_layer(facsimile_stream stream facsimile_facs Threads::Threads PkgConfig::NATS
                PkgConfig::ZMQ)
facsimile_unity_split(facsimile_stream 2)
target_compile_definitions(facsimile_stream PUBLIC ASIO_STANDALONE)
# An atomic of a small struct (the server's std::atomic<std::optional<clockid_t>>) is a call into
# libatomic with clang, inlined by GCC: link libatomic where the compiler needs it.
include(CheckCXXSourceCompiles)
check_cxx_source_compiles("#include <atomic>
#include <optional>
std::atomic<std::optional<int>> value;
int main() { value.store(std::optional<int>(1)); return value.load().value_or(0); }"
                          FACSIMILE_ATOMICS_WITHOUT_LIBATOMIC)
if(NOT FACSIMILE_ATOMICS_WITHOUT_LIBATOMIC)
  target_link_libraries(facsimile_stream PUBLIC atomic)
endif()
facsimile_precompile(facsimile_stream asio.hpp nlohmann/json.hpp)

add_library(facsimile_core INTERFACE)
target_link_libraries(facsimile_core INTERFACE facsimile_face facsimile_facs facsimile_stream)

# Render layer: OpenGL 3.3 core through libepoxy; EGL for rendering with no display at all.
facsimile_layer(facsimile_render render facsimile_face PkgConfig::EPOXY PkgConfig::STB)

# Measurements shared by the benchmarks (tests/bench) and `facsimile bench`.
facsimile_layer(facsimile_bench bench facsimile_core facsimile_render)
facsimile_precompile(facsimile_bench asio.hpp)
set_source_files_properties(bench/tcp_segments.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON
                                                               SKIP_UNITY_BUILD_INCLUSION ON)
