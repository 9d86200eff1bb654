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
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_output)
gtest_discover_tests(rfpt_tests
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 600)
