# One harness per parser: fuzz_<name>.c defines LLVMFuzzerTestOneInput.
#  T2S_FUZZ=ON (build-fuzz/, tools/fuzz.sh): fuzz_<name> libFuzzer executables, linked with a
#    library of just the parsers and what they call (no Vulkan code), and make_fuzz_seeds.
#  otherwise: fuzz_replay_<name> runs regressions/<name>/* and the generated seed corpus once
#    (ctest fuzz_regress_<name>, label host, so also under ASan + UBSan in build-asan/).
file(GLOB T2S_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.c)
# Globbed only so that a new regression input (maybe a new folder) re-runs cmake at build time.
file(GLOB T2S_FUZZ_REGRESSION_INPUTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/*/*)
set(T2S_FUZZ_SEEDS ${CMAKE_BINARY_DIR}/fuzz-seeds)
# OpenImageIO writes the image seeds (seed_images.cpp): a build without it (T2S_IMAGE_IO=minimal on a
# machine without OpenImageIO) has no fuzz targets
if(NOT TARGET PkgConfig::OIIO)
  message(STATUS "fuzz harnesses: left out (no OpenImageIO to write the image seeds)")
  return()
endif()

if(T2S_FUZZ)
  file(GLOB parser_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/core/*.c
       ${CMAKE_SOURCE_DIR}/src/io/*.c ${CMAKE_SOURCE_DIR}/src/io/*.cpp
       ${CMAKE_SOURCE_DIR}/src/nn/clip_tokenizer*.c ${CMAKE_SOURCE_DIR}/src/nn/clip_normalize.c)
  list(FILTER parser_sources EXCLUDE REGEX "${T2S_IO_EXCLUDE_REGEX}")
  list(APPEND parser_sources ${CMAKE_SOURCE_DIR}/src/nn/clip_weights.c
       ${CMAKE_SOURCE_DIR}/src/style/job/checkpoint.c
       ${CMAKE_SOURCE_DIR}/src/style/settings.c ${CMAKE_SOURCE_DIR}/src/style/job/fault.c)
  add_library(t2s_fuzz_lib STATIC ${parser_sources} harness_util.c harness_fixtures.c)
  target_include_directories(t2s_fuzz_lib PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(t2s_fuzz_lib PRIVATE ${TINYGLTF_INCLUDE} ${T2S_GENERATED_DIR})
  add_dependencies(t2s_fuzz_lib t2s_html_entities)
  if(TINYOBJ_INCLUDE)
    target_include_directories(t2s_fuzz_lib PRIVATE ${TINYOBJ_INCLUDE})
  endif()
  target_compile_definitions(t2s_fuzz_lib PUBLIC T2S_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             T2S_VERSION="${PROJECT_VERSION}")
  target_link_libraries(t2s_fuzz_lib PUBLIC PkgConfig::XXHASH PkgConfig::CJSON PkgConfig::PCRE2 PkgConfig::ZLIB
                        PkgConfig::UTF8PROC ${T2S_IMAGE_LIBS} PkgConfig::CGLM m pthread)
  if(TINYOBJ_LIB)
    target_link_libraries(t2s_fuzz_lib PUBLIC ${TINYOBJ_LIB})
  endif()
  set(targets make_fuzz_seeds)
  foreach(src ${T2S_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE t2s_fuzz_lib)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    list(APPEND targets ${name})
  endforeach()
  add_executable(make_fuzz_seeds make_fuzz_seeds.c seed_images.cpp)
  target_link_libraries(make_fuzz_seeds PRIVATE t2s_fuzz_lib PkgConfig::OIIO)
  add_custom_target(fuzz_all DEPENDS ${targets})
  return()
endif()

add_library(t2s_fuzz_support STATIC harness_util.c harness_fixtures.c)
target_include_directories(t2s_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(t2s_fuzz_support PUBLIC t2s_style)
if(T2S_BUNDLE) # (t2s_core defines it otherwise)
  target_compile_definitions(t2s_fuzz_support PUBLIC T2S_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
add_executable(make_fuzz_seeds make_fuzz_seeds.c seed_images.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE t2s_fuzz_support PkgConfig::OIIO)
add_test(NAME fuzz_seeds_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${T2S_FUZZ_SEEDS})
add_test(NAME fuzz_seeds_make COMMAND make_fuzz_seeds ${T2S_FUZZ_SEEDS})
set_tests_properties(fuzz_seeds_clean PROPERTIES FIXTURES_SETUP fuzz_seeds_clean LABELS "host;fuzz")
set_tests_properties(fuzz_seeds_make PROPERTIES FIXTURES_REQUIRED fuzz_seeds_clean FIXTURES_SETUP fuzz_seeds LABELS "host;fuzz")
foreach(src ${T2S_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" harness ${name})
  add_executable(fuzz_replay_${harness} ${src} replay_main.c)
  target_link_libraries(fuzz_replay_${harness} PRIVATE t2s_fuzz_support)
  set(inputs ${T2S_FUZZ_SEEDS}/${harness})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${harness})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${harness})
  endif()
  add_test(NAME fuzz_regress_${harness} COMMAND fuzz_replay_${harness} ${inputs})
  set_tests_properties(fuzz_regress_${harness} PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS "host;fuzz" TIMEOUT 300)
endforeach()
