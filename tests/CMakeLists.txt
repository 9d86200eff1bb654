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
