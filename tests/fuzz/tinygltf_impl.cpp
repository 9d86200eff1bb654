// tinygltf (the header Debian's libtinygltf-dev ships, the same 2.7.0 source as its libtinygltf.so)
// compiled into the fuzzer so that its parser is instrumented too. stb_image comes from Debian's
// libstb (stb_image and stb_image_write), as in the main build.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
