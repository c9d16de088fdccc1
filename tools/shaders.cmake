# Compile every shaders/<area>/<op>.comp with glslangValidator at build time.
# A shader may declare variants with lines `//!variant <suffix> -DNAME=VALUE ...`; each becomes
# module <area>_<op>_<suffix>; a shader without such lines becomes module <area>_<op>.
# Each module is embedded as `const uint32_t t2s_spv_<module>[]`; spirv_registry.h declares them.
# Includes (.glsl) are tracked through glslangValidator's depfile.
function(t2s_compile_shaders shader_dir out_dir out_sources)
  file(GLOB_RECURSE comps CONFIGURE_DEPENDS ${shader_dir}/*.comp)
  file(MAKE_DIRECTORY ${out_dir})
  set(headers)
  set(decls "")
  set(defs "")
  foreach(comp ${comps})
    file(RELATIVE_PATH rel ${shader_dir} ${comp})
    get_filename_component(area ${rel} DIRECTORY)
    get_filename_component(op ${rel} NAME_WE)
    string(REPLACE "/" "_" area_id "${area}")
    # variant lines are read at configure time: editing a shader must re-run the configure step
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${comp})
    file(STRINGS ${comp} variant_lines REGEX "^//!variant ")
    set(variants)
    if(variant_lines)
      foreach(line ${variant_lines})
        string(REGEX REPLACE "^//!variant +" "" rest "${line}")
        string(REGEX MATCH "^[A-Za-z0-9_]+" suffix "${rest}")
        string(REGEX REPLACE "^[A-Za-z0-9_]+ *" "" defines "${rest}")
        list(APPEND variants "${area_id}_${op}_${suffix}|${defines}")
      endforeach()
    else()
      list(APPEND variants "${area_id}_${op}|")
    endif()
    foreach(v ${variants})
      string(REPLACE "|" ";" vparts "${v}")
      list(GET vparts 0 module)
      list(LENGTH vparts nparts)
      set(defines "")
      if(nparts GREATER 1)
        list(GET vparts 1 defines)
      endif()
      separate_arguments(define_args UNIX_COMMAND "${defines}")
      set(hdr ${out_dir}/${module}.h)
      add_custom_command(
        OUTPUT ${hdr}
        COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -I${shader_dir}
                -I${shader_dir}/${area} ${define_args} --vn t2s_spv_${module}
                --depfile ${hdr}.d -o ${hdr} ${comp}
        DEPENDS ${comp}
        DEPFILE ${hdr}.d
        COMMENT "glslang ${rel} -> ${module}"
        VERBATIM)
      list(APPEND headers ${hdr})
      string(APPEND decls "extern const uint32_t t2s_spv_${module}[];\nextern const size_t t2s_spv_${module}_words;\n")
      string(APPEND defs "#include \"${module}.h\"\nconst size_t t2s_spv_${module}_words = sizeof(t2s_spv_${module}) / sizeof(uint32_t);\n")
    endforeach()
  endforeach()
  file(CONFIGURE OUTPUT ${out_dir}/spirv_registry.h.in CONTENT
       "/* Generated: every embedded SPIR-V module. */\n#ifndef T2S_SPIRV_REGISTRY_H\n#define T2S_SPIRV_REGISTRY_H\n#include <stddef.h>\n#include <stdint.h>\n${decls}#endif\n")
  file(CONFIGURE OUTPUT ${out_dir}/spirv_registry.c.in CONTENT
       "/* Generated: embeds every SPIR-V module. */\n#include \"spirv_registry.h\"\n${defs}")
  # copy_if_different keeps timestamps stable so unchanged shader sets do not rebuild everything
  execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${out_dir}/spirv_registry.h.in ${out_dir}/spirv_registry.h)
  execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${out_dir}/spirv_registry.c.in ${out_dir}/spirv_registry.c)
  set_source_files_properties(${out_dir}/spirv_registry.c PROPERTIES OBJECT_DEPENDS "${headers}")
  set(${out_sources} ${out_dir}/spirv_registry.c ${headers} PARENT_SCOPE)
endfunction()
