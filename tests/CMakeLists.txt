include(${doctest_DIR}/doctest.cmake OPTIONAL RESULT_VARIABLE DOCTEST_CMAKE)
if(NOT DOCTEST_CMAKE)
  include(/usr/lib/cmake/doctest/doctest.cmake)
endif()

set(FACSIMILE_TEST_DEFINES
    FACSIMILE_TEST_DATA_DIR="${FACSIMILE_DATA_DIR}"
    FACSIMILE_TEST_SHARED_DIR="${FACSIMILE_SHARED_DIR}")

# One doctest executable per engine folder; each test case becomes a ctest entry.
function(facsimile_test name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp ${sources})
  target_link_libraries(${name} PRIVATE doctest::doctest ${ARGN})
  target_compile_definitions(${name} PRIVATE ${FACSIMILE_TEST_DEFINES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  doctest_discover_tests(${name} TEST_PREFIX "${folder}: ")
endfunction()

facsimile_test(test_face face facsimile_face)
facsimile_test(test_facs facs facsimile_facs)
facsimile_test(test_stream stream facsimile_stream)
facsimile_test(test_render render facsimile_render)
facsimile_test(test_ui ui facsimile_ui)
