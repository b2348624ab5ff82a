# Compile time (docs/reliability.md, "Compile time"): `make test` compiles the project three times
# (normal, ASan+UBSan, TSan), so every target is compiled as a unity build (its sources in batches
# of CMAKE_UNITY_BUILD_BATCH_SIZE, each batch one translation unit: the heavy headers parsed and
# their inline code generated once per batch instead of once per file). The heavy third-party
# headers are precompiled per target (facsimile_precompile below) only when the unity build is
# off: a unity batch parses them once anyway, and loading a 100-190 MB precompiled header costs
# more than parsing them (docs/reliability.md), while an edit-compile cycle of single files gains.
# Sources of one target share a batch, so names in their anonymous namespaces must differ.
option(FACSIMILE_UNITY_BUILD "Compile each target's sources in batches (unity build)" ON)
set(CMAKE_UNITY_BUILD ${FACSIMILE_UNITY_BUILD})
if(FACSIMILE_UNITY_BUILD)
  set(pch_by_default OFF)
else()
  set(pch_by_default ON)
endif()
option(FACSIMILE_PCH "Precompile the heavy third-party headers (doctest, nlohmann-json, asio, CLI11)"
       ${pch_by_default})
# One translation unit per target (batch size 0): every batch re-parses the same headers and
# re-generates their inline code, so fewer batches is less work (the ASan build: 420 s of CPU as
# one batch per target, 452 s in batches of 16, 508 s in batches of 8). The few targets whose
# single unit would run alone at the end of a build are split (facsimile_unity_split below).
set(CMAKE_UNITY_BUILD_BATCH_SIZE 0)
if(FACSIMILE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC exempts only the main file from -Wsubobject-linkage (a class holding a member of an
  # anonymous-namespace type); in a unity build every source is an included file, so a .cpp's
  # private Impl would warn. Non-unity builds keep the warning for headers.
  add_compile_options(-Wno-subobject-linkage)
endif()

# lld links in about a third of the time of GNU ld (test_stream, ASan: 0.8 s against 2.3 s), and
# every build links some 25 executables. Used where the compiler accepts it.
option(FACSIMILE_LLD "Link with lld when it is installed" ON)
if(FACSIMILE_LLD)
  include(CheckLinkerFlag)
  check_linker_flag(CXX "-fuse-ld=lld" FACSIMILE_HAVE_LLD)
  if(FACSIMILE_HAVE_LLD)
    add_link_options(-fuse-ld=lld)
  endif()
endif()

# facsimile_optimise_test_code(target): a test's own code (doctest's expansions, fixtures) at -Og
# in the optimised builds. The code under test, the engine libraries and the program the app
# tests run, keeps the build type's -O3/-O2; the test sources compile in about half the time.
# The sanitizer builds set their own level for everything (CMakeLists.txt).
function(facsimile_optimise_test_code target)
  if(NOT FACSIMILE_SANITIZE AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
    target_compile_options(${target} PRIVATE -Og)
  endif()
endfunction()

# facsimile_precompile(target header...): precompile these system headers for target.
function(facsimile_precompile target)
  if(FACSIMILE_PCH)
    list(TRANSFORM ARGN PREPEND "<")
    list(TRANSFORM ARGN APPEND ">")
    target_precompile_headers(${target} PRIVATE ${ARGN})
  endif()
endfunction()

# facsimile_unity_split(target parts): the target's sources in `parts` unity batches instead of
# one, for the biggest targets (facsimile_stream, test_stream: about 80 s each as one unit under
# ASan), so that two cores share them rather than one compiling the last of them alone.
function(facsimile_unity_split target parts)
  get_target_property(sources ${target} SOURCES)
  list(FILTER sources INCLUDE REGEX "\\.cpp$")
  list(LENGTH sources count)
  math(EXPR batch "(${count} + ${parts} - 1) / ${parts}")
  set_target_properties(${target} PROPERTIES UNITY_BUILD_BATCH_SIZE ${batch})
endfunction()
