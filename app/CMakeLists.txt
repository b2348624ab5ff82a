file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(facsimile ${APP_SOURCES})
target_link_libraries(facsimile PRIVATE facsimile_ui facsimile_render facsimile_core facsimile_bench CLI11::CLI11)
target_include_directories(facsimile PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
