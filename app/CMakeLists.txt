file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# `facsimile --version`: the commit is looked up at every build, not only at configure time, so a
# build tree never reports a commit older than the one it compiled.
set(VERSION_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/version_info.cpp)
add_custom_target(facsimile_version_info
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${VERSION_SOURCE}
                          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
                  BYPRODUCTS ${VERSION_SOURCE}
                  COMMENT "Looking up the commit for facsimile --version")
set_source_files_properties(${VERSION_SOURCE} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

add_executable(facsimile ${APP_SOURCES} ${VERSION_SOURCE})
add_dependencies(facsimile facsimile_version_info)
target_link_libraries(facsimile PRIVATE facsimile_ui facsimile_render facsimile_core facsimile_bench CLI11::CLI11)
target_include_directories(facsimile PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
facsimile_precompile(facsimile CLI/CLI.hpp nlohmann/json.hpp)
