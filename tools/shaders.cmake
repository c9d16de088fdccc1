# Compile every shaders/<area>/<op>.comp with glslangValidator at build time.
# A shader may declare variants with lines `//!variant <suffix> -DNAME=VALUE ...`; each becomes
# module <area>_<op>_<suffix>; a shader without such lines becomes module <area>_<op>.
# Each module is embedded as `const uint32_t t2s_spv_<module>[]`; spirv_registry.h declares them.
# tools/spv_reflect reads each module's interface (bindings, which of them the code writes,
# texel buffers, push-constant size) into <module>.facts.h, all included by spirv_facts.h, which
# the op table (src/gpu/pipeline.c) reads; it fails the build where a shader leaves the contract
# the runtime assumes. Includes (.glsl) are tracked through glslangValidator's depfile.
# Headers made from the source's .def tables go to <out_dir>/glsl (on the include path):
# materials_def.glsl, the material family ids, by tools/gen_materials_glsl/ from
# src/style/materials/materials.def. A shader that includes one waits for it.
add_executable(spv_reflect ${CMAKE_CURRENT_LIST_DIR}/spv_reflect/spv_reflect.c)
pkg_check_modules(SPIRV_CROSS_C REQUIRED IMPORTED_TARGET spirv-cross-c-shared)
target_link_libraries(spv_reflect PRIVATE PkgConfig::SPIRV_CROSS_C)
# a build tool, not code under test: no sanitizer or fuzzer instrumentation (their runtimes
# would run inside the build)
target_compile_options(spv_reflect PRIVATE -fno-sanitize=all)
target_link_options(spv_reflect PRIVATE -fno-sanitize=all)
add_executable(gen_materials_glsl ${CMAKE_CURRENT_LIST_DIR}/gen_materials_glsl/gen_materials_glsl.c)
target_include_directories(gen_materials_glsl PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(gen_materials_glsl PRIVATE -fno-sanitize=all)
target_link_options(gen_materials_glsl PRIVATE -fno-sanitize=all)

function(t2s_compile_shaders shader_dir out_dir out_sources)
  file(GLOB_RECURSE comps CONFIGURE_DEPENDS ${shader_dir}/*.comp)
  file(MAKE_DIRECTORY ${out_dir} ${out_dir}/glsl)
  set(glsl_generated ${out_dir}/glsl/materials_def.glsl)
  add_custom_command(
    OUTPUT ${out_dir}/glsl/materials_def.glsl
    COMMAND gen_materials_glsl ${out_dir}/glsl/materials_def.glsl
    DEPENDS gen_materials_glsl ${CMAKE_SOURCE_DIR}/src/style/materials/materials.def
    COMMENT "material family ids for GLSL from materials.def"
    VERBATIM)
  set(headers)
  set(decls "")
  set(defs "")
  set(facts "")
  foreach(comp ${comps})
    file(RELATIVE_PATH rel ${shader_dir} ${comp})
    get_filename_component(area ${rel} DIRECTORY)
    get_filename_component(op ${rel} NAME_WE)
    string(REPLACE "/" "_" area_id "${area}")
    # variant lines are read at configure time: editing a shader must re-run the configure step
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${comp})
    file(STRINGS ${comp} variant_lines REGEX "^//!variant ")
    set(gen_deps)
    foreach(g ${glsl_generated})
      get_filename_component(gname ${g} NAME)
      file(STRINGS ${comp} uses REGEX "^#include \"${gname}\"")
      if(uses)
        list(APPEND gen_deps ${g})
      endif()
    endforeach()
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
      set(spv ${out_dir}/${module}.spv)
      set(hdr ${out_dir}/${module}.h)
      set(fact ${out_dir}/${module}.facts.h)
      add_custom_command(
        OUTPUT ${spv} ${hdr} ${fact}
        COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -I${shader_dir}
                -I${shader_dir}/${area} -I${out_dir}/glsl ${define_args}
                --depfile ${hdr}.d -o ${spv} ${comp}
        COMMAND spv_reflect ${spv} ${module} ${hdr} ${fact}
        DEPENDS ${comp} spv_reflect ${gen_deps}
        DEPFILE ${hdr}.d
        COMMENT "glslang ${rel} -> ${module}"
        VERBATIM)
      list(APPEND headers ${hdr} ${fact})
      string(APPEND facts "#include \"${module}.facts.h\"\n")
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
  file(CONFIGURE OUTPUT ${out_dir}/spirv_facts.h.in CONTENT
       "/* Generated: what tools/spv_reflect read from every module (t2s_spv_<module>_bindings etc.). */\n#ifndef T2S_SPIRV_FACTS_H\n#define T2S_SPIRV_FACTS_H\n${facts}#endif\n")
  execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${out_dir}/spirv_registry.c.in ${out_dir}/spirv_registry.c)
  execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${out_dir}/spirv_facts.h.in ${out_dir}/spirv_facts.h)
  set_source_files_properties(${out_dir}/spirv_registry.c PROPERTIES OBJECT_DEPENDS "${headers}")
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/gpu/pipeline.c PROPERTIES OBJECT_DEPENDS "${headers}")
  set(${out_sources} ${out_dir}/spirv_registry.c ${headers} PARENT_SCOPE)
endfunction()
