cmake_minimum_required(VERSION 3.25)
project(rfpt LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Vulkan REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(TinyGLTF REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

include(cmake/EmbedShaders.cmake)

# Every .comp in shaders/ becomes SPIR-V at build time and is embedded in the binary, and so does
# every ray-tracing stage (.rgen .rchit .rahit .rmiss) of the pipeline backend.
file(GLOB RFPT_SHADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.comp ${CMAKE_SOURCE_DIR}/shaders/*.rgen
     ${CMAKE_SOURCE_DIR}/shaders/*.rchit ${CMAKE_SOURCE_DIR}/shaders/*.rahit ${CMAKE_SOURCE_DIR}/shaders/*.rmiss)
rfpt_embed_shaders(rfpt_shaders ${RFPT_SHADERS})

# The scenes of assets/ that builtin:NAME serves, embedded so they need no files at run time.
set(RFPT_BUILTIN_ASSETS ${CMAKE_SOURCE_DIR}/assets/cornell.gltf ${CMAKE_SOURCE_DIR}/assets/furnace.gltf)
set(RFPT_BUILTIN_CPP ${CMAKE_BINARY_DIR}/generated/builtin_assets.cpp)
add_custom_command(
  OUTPUT ${RFPT_BUILTIN_CPP}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${RFPT_BUILTIN_ASSETS}" -DOUT=${RFPT_BUILTIN_CPP} -P ${CMAKE_SOURCE_DIR}/cmake/EmbedText.cmake
  DEPENDS ${RFPT_BUILTIN_ASSETS} ${CMAKE_SOURCE_DIR}/cmake/EmbedText.cmake
  COMMENT "embedding builtin scenes"
  VERBATIM)

file(GLOB_RECURSE RFPT_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/engine/*.cpp)
add_library(rfpt_engine STATIC ${RFPT_ENGINE_SOURCES} ${RFPT_BUILTIN_CPP})
target_include_directories(rfpt_engine PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/engine /usr/include/stb)
target_link_libraries(rfpt_engine PUBLIC Vulkan::Vulkan OpenEXR::OpenEXR rfpt_shaders tinygltf stb ${CMAKE_DL_LIBS})
target_compile_options(rfpt_engine PRIVATE -Wall -Wextra -Wno-missing-field-initializers)

# The viewer (rfpt view) is the only part that needs a window system; the engine stays headless.
find_package(glfw3 REQUIRED)
add_executable(rfpt apps/main.cpp apps/render_options.cpp apps/denoise_options.cpp apps/render_command.cpp apps/render_request.cpp apps/batch_command.cpp apps/diff_command.cpp apps/png_command.cpp apps/view_command.cpp apps/devices_command.cpp)
target_link_libraries(rfpt PRIVATE rfpt_engine glfw)
set_target_properties(rfpt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_executable(rfpt_bench apps/bench.cpp)
target_link_libraries(rfpt_bench PRIVATE rfpt_engine)
add_executable(rfpt_bench_rf apps/bench_rf.cpp)
target_link_libraries(rfpt_bench_rf PRIVATE rfpt_engine)
add_executable(rfpt_bench_anim apps/bench_anim.cpp)
target_link_libraries(rfpt_bench_anim PRIVATE rfpt_engine)
add_executable(rfpt_bench_passes apps/bench_passes.cpp)
target_link_libraries(rfpt_bench_passes PRIVATE rfpt_engine)

option(RFPT_BUILD_TESTS "Build tests" ON)
if(RFPT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
