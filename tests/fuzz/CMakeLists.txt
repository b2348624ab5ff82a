# The libFuzzer harnesses, one per parser or loader (docs/reliability.md).
#
# Two ways in:
#  - As its own project, `cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++`
#    (what `make fuzz` does): each harness becomes a libFuzzer binary fuzz_NAME, built with
#    clang's -fsanitize=fuzzer,address,undefined over the engine sources it needs.
#  - From tests/CMakeLists.txt in the normal build: each harness is linked with replay_main.cpp
#    instead of libFuzzer and ctest runs it over its seed corpus, corpus/NAME/, so the harnesses
#    compile with the project's compiler and warnings, and every input that once crashed stays a
#    test (under AddressSanitizer too in build-asan).

set(FUZZ_HARNESSES packets notation au_library rig openface script settings expressions rules mesh
                   livelink mediapipe facsvatar)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(facsimile_fuzz LANGUAGES CXX)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "the fuzz build needs clang (libFuzzer): "
                        "cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  get_filename_component(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

  find_package(nlohmann_json 3 REQUIRED)
  find_package(glm REQUIRED)

  set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined)
  add_compile_options(-Wall -Wextra -Wpedantic -Werror -fno-omit-frame-pointer -g
                      -fsanitize=fuzzer-no-link ${SANITIZERS})

  find_package(Threads REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)

  # The engine below rendering, and the suite's settings loader, compiled here with the fuzzer's
  # instrumentation; whatever draws is left out.
  file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS ${ROOT}/engine/face/*.cpp ${ROOT}/engine/facs/*.cpp
       ${ROOT}/engine/stream/*.cpp)
  list(APPEND ENGINE_SOURCES ${ROOT}/ui/settings.cpp ${ROOT}/ui/layout.cpp)
  add_library(fuzz_engine STATIC ${ENGINE_SOURCES})
  target_include_directories(fuzz_engine PUBLIC ${ROOT}/engine ${ROOT})
  target_compile_definitions(fuzz_engine PRIVATE FACSIMILE_DEFAULT_DATA_DIR="${ROOT}/data"
                             FACSIMILE_INSTALLED_DATA_FROM_EXE="../share/facsimile"
                             PUBLIC ASIO_STANDALONE)
  target_link_libraries(fuzz_engine PUBLIC nlohmann_json::nlohmann_json glm::glm Threads::Threads
                                           PkgConfig::ZMQ)

  foreach(harness ${FUZZ_HARNESSES})
    add_executable(fuzz_${harness} fuzz_${harness}.cpp)
    target_link_libraries(fuzz_${harness} PRIVATE fuzz_engine)
    target_compile_definitions(fuzz_${harness} PRIVATE FACSIMILE_FUZZ_DATA_DIR="${ROOT}/data")
    target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer ${SANITIZERS})
  endforeach()
  return()
endif()

# In the normal build (included from tests/CMakeLists.txt). replay_main.cpp is compiled once.
add_library(facsimile_replay_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
target_compile_definitions(facsimile_replay_main PRIVATE FACSIMILE_FUZZ_DATA_DIR="${FACSIMILE_DATA_DIR}")
foreach(harness ${FUZZ_HARNESSES})
  add_executable(replay_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${harness}.cpp)
  target_link_libraries(replay_${harness} PRIVATE facsimile_replay_main facsimile_face facsimile_facs
                                                  facsimile_stream)
  target_compile_definitions(replay_${harness} PRIVATE FACSIMILE_FUZZ_DATA_DIR="${FACSIMILE_DATA_DIR}")
  add_test(NAME "fuzz corpus: ${harness}"
           COMMAND replay_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${harness})
endforeach()
target_link_libraries(replay_settings PRIVATE facsimile_ui)
