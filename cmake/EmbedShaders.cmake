# Compiles GLSL shaders to SPIR-V with glslangValidator (--vn emits a C array) and embeds them in
# a static library. glslang's --depfile makes ninja rebuild a shader when any file it #includes
# changes (shared.h, the .glsl headers). A compute shader NAME.comp is embedded as "NAME", any
# other stage as "NAME_EXT" (path_trace.rgen: "path_trace_rgen"), so stages may share a name.
function(rfpt_embed_shaders target)
  set(gen_dir ${CMAKE_BINARY_DIR}/generated)
  file(MAKE_DIRECTORY ${gen_dir})
  set(sources "")
  set(decls "")
  set(entries "")
  foreach(src ${ARGN})
    get_filename_component(name ${src} NAME_WE)
    get_filename_component(ext ${src} LAST_EXT)
    if(NOT ext STREQUAL ".comp")
      string(SUBSTRING ${ext} 1 -1 ext)
      set(name ${name}_${ext})
    endif()
    set(hdr ${gen_dir}/${name}.spv.h)
    set(cpp ${gen_dir}/${name}_spv.cpp)
    add_custom_command(
      OUTPUT ${hdr}
      COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -I${CMAKE_SOURCE_DIR}/shaders
              --vn spv_${name}_data --depfile ${hdr}.d -o ${hdr} ${src}
      DEPENDS ${src}
      DEPFILE ${hdr}.d
      COMMENT "glslang ${src}"
      VERBATIM)
    file(WRITE ${cpp}.in "#include <cstddef>\n#include <cstdint>\nnamespace rfpt {\n#include \"${name}.spv.h\"\nextern const uint32_t* const spv_${name} = spv_${name}_data;\nextern const size_t spv_${name}_words = sizeof(spv_${name}_data) / sizeof(uint32_t);\n}\n")
    configure_file(${cpp}.in ${cpp} COPYONLY)
    set_source_files_properties(${cpp} PROPERTIES OBJECT_DEPENDS ${hdr})
    list(APPEND sources ${cpp})
    string(APPEND decls "extern const uint32_t* const spv_${name}; extern const size_t spv_${name}_words;\n")
    string(APPEND entries "  {\"${name}\", spv_${name}, spv_${name}_words},\n")
  endforeach()
  set(reg ${gen_dir}/shader_registry.cpp)
  file(WRITE ${reg}.in "#include <cstddef>\n#include <cstdint>\n#include \"vk/shader_registry.h\"\nnamespace rfpt {\n${decls}const EmbeddedShader kEmbeddedShaders[] = {\n${entries}};\nconst size_t kEmbeddedShaderCount = sizeof(kEmbeddedShaders) / sizeof(kEmbeddedShaders[0]);\n}\n")
  configure_file(${reg}.in ${reg} COPYONLY)
  add_library(${target} STATIC ${sources} ${reg})
  target_include_directories(${target} PRIVATE ${CMAKE_SOURCE_DIR}/engine ${gen_dir})
endfunction()
