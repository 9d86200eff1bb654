# GoogleTest from Debian's googletest sources; every tests/test_*.cpp goes into one binary whose
# tests CTest discovers individually (so `ctest -j2` runs them in parallel).
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
if(EXISTS /usr/src/googletest/CMakeLists.txt)
  add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
else()
  find_package(GTest REQUIRED)
endif()
include(GoogleTest)

file(GLOB RFPT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(rfpt_tests ${RFPT_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/subprocess.cpp)
target_link_libraries(rfpt_tests PRIVATE rfpt_engine GTest::gtest_main)
target_include_directories(rfpt_tests PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(rfpt_tests PRIVATE
  RFPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  RFPT_BINARY="$<TARGET_FILE:rfpt>"
  RFPT_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test_output")
add_dependencies(rfpt_tests rfpt)

# A test-only Vulkan layer that hides VK_KHR_ray_query, for the "device without ray queries" tests.
add_library(rfpt_hide_ray_query_layer MODULE ${CMAKE_CURRENT_SOURCE_DIR}/layers/hide_ray_query_layer.cpp)
set_target_properties(rfpt_hide_ray_query_layer PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/test_layers)
set(RFPT_HIDE_RAY_QUERY_LIBRARY ${CMAKE_BINARY_DIR}/test_layers/$<TARGET_FILE_NAME:rfpt_hide_ray_query_layer>)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/layers/hide_ray_query_layer.json.in RFPT_LAYER_JSON)
string(REPLACE "@RFPT_HIDE_RAY_QUERY_LIBRARY@" "${RFPT_HIDE_RAY_QUERY_LIBRARY}" RFPT_LAYER_JSON "${RFPT_LAYER_JSON}")
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/test_layers/hide_ray_query_layer.json CONTENT "${RFPT_LAYER_JSON}")
add_dependencies(rfpt_tests rfpt_hide_ray_query_layer)
target_compile_definitions(rfpt_tests PRIVATE RFPT_TEST_LAYER_DIR="${CMAKE_BINARY_DIR}/test_layers")
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_output)
gtest_discover_tests(rfpt_tests
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600)

# The render farm's tests (scripts/farm/tests: a local Ray cluster, rfpt batch workers) run by
# .venv's Python, which `scripts/setup.sh --venv-only` makes (scripts/test.sh does so first). A
# missing .venv fails the test: it is not skipped.
add_test(NAME farm COMMAND ${CMAKE_SOURCE_DIR}/.venv/bin/python -m unittest discover -v -s ${CMAKE_SOURCE_DIR}/scripts/farm/tests)
set_tests_properties(farm PROPERTIES ENVIRONMENT "RFPT_BINARY=$<TARGET_FILE:rfpt>" TIMEOUT 900)

# The glTF loader's libFuzzer target (tests/fuzz/, its own CMake project because it needs clang;
# the main build uses g++), built as an ExternalProject in build/fuzz, and a short run of it as a
# CTest test: a sanitizer finding fails the suite. scripts/install-deps.sh installs what it needs.
option(RFPT_BUILD_FUZZ "Build the glTF loader fuzz target (clang, libFuzzer, ASan, UBSan) and run it briefly in CTest" ON)
if(RFPT_BUILD_FUZZ)
  find_program(RFPT_FUZZ_CXX NAMES clang++-14 clang++)
  set(fuzz_missing "")
  if(NOT RFPT_FUZZ_CXX)
    set(fuzz_missing "clang++ (Debian package clang-14)")
  else()
    execute_process(COMMAND ${RFPT_FUZZ_CXX} -print-file-name=libclang_rt.fuzzer-x86_64.a OUTPUT_VARIABLE fuzz_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${fuzz_rt}" OR NOT EXISTS "${fuzz_rt}")
      set(fuzz_missing "libFuzzer's runtime libclang_rt.fuzzer (Debian package libclang-rt-14-dev)")
    endif()
  endif()
  find_path(RFPT_NLOHMANN_JSON nlohmann/json.hpp)
  if(NOT RFPT_NLOHMANN_JSON)
    set(fuzz_missing "${fuzz_missing} nlohmann/json.hpp (Debian package nlohmann-json3-dev)")
  endif()
  if(fuzz_missing)
    message(FATAL_ERROR "the fuzz target needs ${fuzz_missing}: run scripts/install-deps.sh, or configure with -DRFPT_BUILD_FUZZ=OFF")
  endif()
  include(ExternalProject)
  ExternalProject_Add(rfpt_fuzz
    SOURCE_DIR ${CMAKE_SOURCE_DIR}/tests/fuzz
    BINARY_DIR ${CMAKE_BINARY_DIR}/fuzz
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${RFPT_FUZZ_CXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
    CMAKE_GENERATOR ${CMAKE_GENERATOR}
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    BUILD_BYPRODUCTS ${CMAKE_BINARY_DIR}/fuzz/fuzz_gltf_loader)
  add_test(NAME fuzz_gltf_loader_short
    COMMAND bash ${CMAKE_SOURCE_DIR}/tests/fuzz/ctest_run.sh ${CMAKE_BINARY_DIR}/fuzz/fuzz_gltf_loader
            ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus ${CMAKE_BINARY_DIR}/fuzz 100000 60)
  set_tests_properties(fuzz_gltf_loader_short PROPERTIES TIMEOUT 300)
endif()
