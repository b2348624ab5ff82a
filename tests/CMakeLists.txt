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

# Benchmarks (Google Benchmark). ctest runs them briefly as a smoke test; the figures in
# docs/benchmarks.md come from full runs.
find_package(benchmark REQUIRED)
add_executable(bench_deform bench/bench_deform.cpp)
target_link_libraries(bench_deform PRIVATE facsimile_face benchmark::benchmark)
target_compile_definitions(bench_deform PRIVATE ${FACSIMILE_TEST_DEFINES})
add_test(NAME "bench: deformation (smoke)" COMMAND bench_deform --benchmark_min_time=0.01)
facsimile_test(test_facs facs facsimile_facs)
facsimile_test(test_stream stream facsimile_stream)
facsimile_test(test_render render facsimile_render)
facsimile_test(test_ui ui facsimile_ui)
facsimile_test(test_app app facsimile_render)
if(TARGET test_app)
  target_compile_definitions(test_app PRIVATE FACSIMILE_EXE="$<TARGET_FILE:facsimile>")
  add_dependencies(test_app facsimile)
endif()

# Whole-program checks, run as a user would: the suite draws frames and saves a screenshot
# (under the xvfb-run that `make test` wraps ctest in), the subcommands work on real input and
# refuse bad input with a message naming what is wrong and a non-zero exit.
set(FACSIMILE_EXE $<TARGET_FILE:facsimile>)
set(EXPECT_FAILURE ${CMAKE_CURRENT_SOURCE_DIR}/expect_failure.sh)
add_test(NAME "app: the suite opens, draws frames and saves a screenshot"
         COMMAND ${FACSIMILE_EXE} --quit-after-frames 3 --screenshot ${CMAKE_CURRENT_BINARY_DIR}/suite-smoke.png)
# The suite keeps its settings in the user's configuration folder; tests get their own.
set_tests_properties("app: the suite opens, draws frames and saves a screenshot" PROPERTIES
                     ENVIRONMENT "XDG_CONFIG_HOME=${CMAKE_CURRENT_BINARY_DIR}/config")
add_test(NAME "app: render draws the neutral face"
         COMMAND ${FACSIMILE_EXE} render -o ${CMAKE_CURRENT_BINARY_DIR}/neutral.png --size 320x240)
add_test(NAME "app: render with muscles, a view and overlays"
         COMMAND ${FACSIMILE_EXE} render --muscles "Left_Zygomatic_Major=1.2,Right_Zygomatic_Major=1.2,Jaw=0.4"
                 --view three-quarter --wireframe --overlay -o ${CMAKE_CURRENT_BINARY_DIR}/smile.png --size 320x240)
add_test(NAME "app: rig lists the channels" COMMAND ${FACSIMILE_EXE} rig)
set_tests_properties("app: rig lists the channels" PROPERTIES
                     PASS_REGULAR_EXPRESSION "Left_Orbicularis_Oculi +sphincter +0..1")
add_test(NAME "app: render refuses an unknown muscle"
         COMMAND ${EXPECT_FAILURE} "no channel named 'Left_Nose'" ${FACSIMILE_EXE} render --muscles Left_Nose=1 -o x.png)
add_test(NAME "app: render refuses an out-of-range value"
         COMMAND ${EXPECT_FAILURE} "Jaw = 3" ${FACSIMILE_EXE} render --muscles Jaw=3 -o x.png)
add_test(NAME "app: render refuses a bad size"
         COMMAND ${EXPECT_FAILURE} "--size '12by7'" ${FACSIMILE_EXE} render --size 12by7 -o x.png)
add_test(NAME "app: render refuses a bad view"
         COMMAND ${EXPECT_FAILURE} "--view 'top'" ${FACSIMILE_EXE} render --view top -o x.png)
add_test(NAME "app: render into a missing folder says why"
         COMMAND ${EXPECT_FAILURE} "no/such/folder/x.png" ${FACSIMILE_EXE} render -o /no/such/folder/x.png)
add_test(NAME "app: blend shows the rules that fired"
         COMMAND ${FACSIMILE_EXE} blend surprise)
set_tests_properties("app: blend shows the rules that fired" PROPERTIES
                     PASS_REGULAR_EXPRESSION "input:  1\\+2\\+5\\+15\\+16\\+20\\+26.*rule: .*source: .*output: ")
add_test(NAME "app: blend refuses a number that is not a FACS code"
         COMMAND ${EXPECT_FAILURE} "AU 99 is not a FACS code" ${FACSIMILE_EXE} blend "1+2+99")
add_test(NAME "app: mix prints every channel as JSON"
         COMMAND ${FACSIMILE_EXE} mix "{1,6,12,14}" --mixer maximum --no-rules --json)
set_tests_properties("app: mix prints every channel as JSON" PROPERTIES
                     PASS_REGULAR_EXPRESSION "\"muscles\": \\{.*\"Jaw\": .*\"Right_Zygomatic_Major\"")
add_test(NAME "app: mix refuses an unknown mixer"
         COMMAND ${EXPECT_FAILURE} "--mixer 'median'" ${FACSIMILE_EXE} mix happiness --mixer median)
add_test(NAME "app: mix refuses a broken library naming the file"
         COMMAND ${EXPECT_FAILURE} "no_such_library.json" ${FACSIMILE_EXE} mix happiness --library no_such_library.json)
add_test(NAME "app: render an expression by name"
         COMMAND ${FACSIMILE_EXE} render happiness -o ${CMAKE_CURRENT_BINARY_DIR}/happiness.png --size 320x240)
add_test(NAME "app: render a batch of stimuli with a contact sheet"
         COMMAND ${FACSIMILE_EXE} render --batch ${CMAKE_SOURCE_DIR}/data/stimuli/basic_expressions.txt
                 --out-dir ${CMAKE_CURRENT_BINARY_DIR}/batch --size 160x120)
set_tests_properties("app: render a batch of stimuli with a contact sheet" PROPERTIES
                     PASS_REGULAR_EXPRESSION "contact_sheet.png \\(7 stimuli\\)")
add_test(NAME "app: serve and play the six basic expressions end to end"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/serve_and_play.sh ${FACSIMILE_EXE}
                 ${CMAKE_SOURCE_DIR}/data/stimuli/basic_expressions.txt --speed 20)
set_tests_properties("app: serve and play the six basic expressions end to end" PROPERTIES
                     PASS_REGULAR_EXPRESSION "\"packets_played\": 7")
if(EXISTS ${FACSIMILE_SHARED_DIR}/fixtures/openface/facsvatar-demo-raw.csv)
  add_test(NAME "app: serve and play the real OpenFace clip end to end"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/serve_and_play.sh ${FACSIMILE_EXE}
                   ${FACSIMILE_SHARED_DIR}/fixtures/openface/facsvatar-demo-raw.csv --speed 40)
  set_tests_properties("app: serve and play the real OpenFace clip end to end" PROPERTIES
                       PASS_REGULAR_EXPRESSION "\"packets_played\": 490")
endif()
add_test(NAME "app: play says when it cannot connect"
         COMMAND ${EXPECT_FAILURE} "cannot connect to 127.0.0.1:1" ${FACSIMILE_EXE} play 1)
add_test(NAME "app: play checks the Figure 4 fields"
         COMMAND ${EXPECT_FAILURE} "Player Buffer Size 20 is larger than Buffer Size 10"
                 ${FACSIMILE_EXE} play 9999 --buffer 10 --player-buffer 20)
add_test(NAME "app: serve refuses a script line that is not FACS"
         COMMAND ${EXPECT_FAILURE} "AU 99 is not a FACS code" ${FACSIMILE_EXE} serve
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_script.txt --port 0)
