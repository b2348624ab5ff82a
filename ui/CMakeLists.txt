# The tool suite: panels over the engine, Dear ImGui 1.86 (Debian's libimgui, which carries the
# GLFW and OpenGL 3 backends) and GLFW.
file(GLOB UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(facsimile_ui STATIC ${UI_SOURCES})
target_include_directories(facsimile_ui PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(facsimile_ui PUBLIC facsimile_render facsimile_core PkgConfig::IMGUI PkgConfig::GLFW)
