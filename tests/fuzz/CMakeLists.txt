# The glTF loader's libFuzzer target, a project of its own because it needs clang (the main build
# uses g++). Configured by tests/fuzz/build_and_run.sh, or by the main build as an ExternalProject
# when RFPT_BUILD_FUZZ is on. The loader and tinygltf are built with ASan, UBSan and libFuzzer's
# coverage instrumentation.
cmake_minimum_required(VERSION 3.25)
project(rfpt_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz target needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()
get_filename_component(RFPT_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

set(RFPT_BUILTIN_ASSETS ${RFPT_ROOT}/assets/cornell.gltf ${RFPT_ROOT}/assets/furnace.gltf)
set(RFPT_BUILTIN_CPP ${CMAKE_BINARY_DIR}/generated/builtin_assets.cpp)
add_custom_command(
  OUTPUT ${RFPT_BUILTIN_CPP}
  COMMAND ${CMAKE_COMMAND} "-DFILES=${RFPT_BUILTIN_ASSETS}" -DOUT=${RFPT_BUILTIN_CPP} -P ${RFPT_ROOT}/cmake/EmbedText.cmake
  DEPENDS ${RFPT_BUILTIN_ASSETS} ${RFPT_ROOT}/cmake/EmbedText.cmake
  VERBATIM)

set(SAN -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
# Everything load_scene runs: geometry and nodes, materials, lights, the default environment (its
# image reader brings OpenEXR along, though a scene from memory never names an --env file).
find_package(OpenEXR REQUIRED)
set(RFPT_LOADER_SOURCES gltf_file.cpp gltf_loader.cpp gltf_materials.cpp gltf_lights.cpp gltf_animations.cpp gltf_deform.cpp animation.cpp
  environment.cpp scene.cpp)
list(TRANSFORM RFPT_LOADER_SOURCES PREPEND ${RFPT_ROOT}/engine/scene/)
add_executable(fuzz_gltf_loader
  fuzz_gltf_loader.cpp tinygltf_impl.cpp ${RFPT_LOADER_SOURCES} ${RFPT_ROOT}/engine/io/image_io.cpp
  ${RFPT_ROOT}/engine/io/hdr_reader.cpp ${RFPT_BUILTIN_CPP})
target_include_directories(fuzz_gltf_loader PRIVATE ${RFPT_ROOT} ${RFPT_ROOT}/engine /usr/include/stb)
target_compile_options(fuzz_gltf_loader PRIVATE -g -O1 -fsanitize=fuzzer-no-link ${SAN})
target_link_options(fuzz_gltf_loader PRIVATE -fsanitize=fuzzer ${SAN})
target_link_libraries(fuzz_gltf_loader PRIVATE stb OpenEXR::OpenEXR)
