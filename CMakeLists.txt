cmake_minimum_required(VERSION 3.25)
project(facsimile VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Wpedantic -Werror)

find_package(PkgConfig REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(glm REQUIRED)
find_package(CLI11 REQUIRED)
find_package(doctest REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# Where the shipped data lives; the executable also honours FACSIMILE_DATA_DIR.
set(FACSIMILE_DATA_DIR "${CMAKE_SOURCE_DIR}/data")
# Where the shared fixtures sit beside the project (tests skip when absent).
set(FACSIMILE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared")

enable_testing()

add_subdirectory(engine)
add_subdirectory(ui)
add_subdirectory(app)
add_subdirectory(tests)
