cmake_minimum_required(VERSION 3.20)
project(text2scene VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(T2S_SANITIZE "Build host code with AddressSanitizer + UBSan" OFF)
if(T2S_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer build of the parser harnesses (tests/fuzz; tools/fuzz.sh configures it with clang):
# everything compiled with coverage instrumentation + ASan + UBSan; only the fuzz targets are built.
option(T2S_FUZZ "Build the libFuzzer harnesses (clang only)" OFF)
if(T2S_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "T2S_FUZZ needs clang and clang++ (CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
# Image files: OpenImageIO (every format it reads; the design card's choice) or, for the
# relocatable bundle, libpng + libjpeg behind the same C header (src/io/image_minimal.c: PNG and
# JPEG, other formats refused by name), which spares the bundle OpenImageIO's codecs and GIS
# libraries.
set(T2S_IMAGE_IO "oiio" CACHE STRING "image I/O: oiio (OpenImageIO) or minimal (libpng + libjpeg: PNG and JPEG)")
set_property(CACHE T2S_IMAGE_IO PROPERTY STRINGS oiio minimal)
if(NOT T2S_IMAGE_IO MATCHES "^(oiio|minimal)$")
  message(FATAL_ERROR "T2S_IMAGE_IO is '${T2S_IMAGE_IO}': oiio or minimal")
endif()
# The relocatable build of tools/bundle.sh: no source or build path compiled in (the tool's own
# files are found beside the executable, core/fs.h t2s_data_dir), static archives where Debian
# ships them, libstdc++ static (tools/bundle.cmake).
option(T2S_BUNDLE "Relocatable build for tools/bundle.sh" OFF)
if(T2S_BUNDLE)
  # __FILE__ (error lines, assertions) and debug info name files relative to the tree
  add_compile_options(-ffile-prefix-map=${CMAKE_BINARY_DIR}/=build/ -ffile-prefix-map=${CMAKE_SOURCE_DIR}/=)
endif()

find_package(PkgConfig REQUIRED)
find_package(Vulkan REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(UTF8PROC REQUIRED IMPORTED_TARGET libutf8proc)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
if(T2S_IMAGE_IO STREQUAL "oiio")
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
  set(T2S_IMAGE_LIBS PkgConfig::OIIO)
  set(T2S_IO_EXCLUDE_REGEX "/io/image_minimal\\.c$")
else()
  pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
  pkg_check_modules(JPEG REQUIRED IMPORTED_TARGET libjpeg)
  set(T2S_IMAGE_LIBS PkgConfig::PNG PkgConfig::JPEG)
  set(T2S_IO_EXCLUDE_REGEX "/io/image_adapter\\.cpp$")
  pkg_check_modules(OIIO QUIET IMPORTED_TARGET OpenImageIO) # only the fuzz seeds' writer (tests/fuzz)
endif()
pkg_check_modules(CGLM REQUIRED IMPORTED_TARGET cglm)
find_library(CHOLMOD_LIB cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIB suitesparseconfig REQUIRED)
find_library(ARPACK_LIB arpack REQUIRED)
find_library(OPENBLAS_LIB openblas)
find_path(CHOLMOD_INCLUDE cholmod.h PATHS /usr/include/suitesparse REQUIRED)
find_path(TINYGLTF_INCLUDE tiny_gltf.h REQUIRED)
find_library(TINYOBJ_LIB tinyobjloader)
find_path(TINYOBJ_INCLUDE tiny_obj_loader.h)
# CGAL (header-only) for the UV atlas's chart parameterisation; its LSCM solver needs Eigen
find_path(CGAL_INCLUDE CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h REQUIRED)
find_path(EIGEN3_INCLUDE Eigen/SparseCore PATH_SUFFIXES eigen3 REQUIRED)

# ---- Shaders: shaders/<area>/<op>.comp -> SPIR-V -> C arrays behind one generated header ----
include(tools/shaders.cmake)
t2s_compile_shaders(${CMAKE_SOURCE_DIR}/shaders ${CMAKE_BINARY_DIR}/spirv T2S_SPIRV_SOURCES)

# ---- HTML5 entity table for the CLIP tokenizer, from Python's standard library ----
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(T2S_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_command(OUTPUT ${T2S_GENERATED_DIR}/html_entities.inc
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${T2S_GENERATED_DIR}
                   COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tools/gen_html_entities.py
                           ${T2S_GENERATED_DIR}/html_entities.inc
                   DEPENDS ${CMAKE_SOURCE_DIR}/tools/gen_html_entities.py
                   COMMENT "HTML5 entities from Python's html.entities")
# a target, so that every library compiling the tokenizer (t2s_core, the fuzz build's parser
# library in tests/fuzz) can wait for the table
add_custom_target(t2s_html_entities DEPENDS ${T2S_GENERATED_DIR}/html_entities.inc)
# core/build_info.h: the git revision of the sources at configure time (summary.json records it;
# "unknown" outside a git checkout). Written only when it changes, so a rebuild stays incremental.
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE T2S_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE t2s_git_rc)
if(NOT t2s_git_rc EQUAL 0 OR T2S_GIT_REVISION STREQUAL "")
  set(T2S_GIT_REVISION unknown)
endif()
file(CONFIGURE OUTPUT ${T2S_GENERATED_DIR}/core/build_info.h
     CONTENT "/* generated by CMakeLists.txt at configure time */\n#define T2S_GIT_REVISION \"@T2S_GIT_REVISION@\"\n")

# ---- Libraries: one per layer; a layer links only the layers below it ----
# core <- gpu <- nn;  core <- io <- geom;  core, gpu, io <- render;  all of them <- style <- app.
# Each layer's sources are globbed from its folder and its subfolders (new files are picked up); the C reference
# implementations and test-only shapes go to t2s_ref instead, which only the tests and the
# tool's `bench` command link. tests/check_layers.py (test_host_src_layers) checks the includes
# against the same graph, and the link_check_<layer> targets link each layer's whole archive
# against only what it declares, so a call that runs up the layers fails the build.
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
if(T2S_BUNDLE) # static archives instead of the shared libraries found above
  include(tools/bundle.cmake)
endif()
set(T2S_LAYERS core gpu nn io geom render style)
set(T2S_LAYER_DEPS_core "")
set(T2S_LAYER_DEPS_gpu core)
set(T2S_LAYER_DEPS_nn gpu core)
set(T2S_LAYER_DEPS_io core)
set(T2S_LAYER_DEPS_geom io core)
set(T2S_LAYER_DEPS_render gpu io core)
set(T2S_LAYER_DEPS_style render geom nn gpu io core)
set(T2S_LAYER_DEPS_app style render geom nn gpu io core)
# reference implementations and test shapes (t2s_ref)
set(T2S_REF_REGEX "(_ref\\.c|/geom/shapes\\.c|/geom/geom_bench\\.c)$")

# Algorithm versions of the on-disk caches (core/algo_versions.h, regenerated at build time):
# each a hash of the sources that compute what that cache stores.
set(T2S_ALGO_INPUTS ${CMAKE_BINARY_DIR}/algo_inputs.txt)
set(T2S_ALGO_HEADER ${T2S_GENERATED_DIR}/core/algo_versions.h)
file(GLOB T2S_ALGO_SEGMENT CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/src/geom/segment.* ${CMAKE_SOURCE_DIR}/src/geom/seg_*.[ch]
     ${CMAKE_SOURCE_DIR}/src/geom/dual.* ${CMAKE_SOURCE_DIR}/src/geom/edges.*
     ${CMAKE_SOURCE_DIR}/src/geom/clean.* ${CMAKE_SOURCE_DIR}/src/geom/laplace.*
     ${CMAKE_SOURCE_DIR}/src/geom/maxflow.* ${CMAKE_SOURCE_DIR}/src/geom/part_merge.*
     ${CMAKE_SOURCE_DIR}/src/core/hmap.* ${CMAKE_SOURCE_DIR}/src/core/heap.*
     ${CMAKE_SOURCE_DIR}/src/core/union_find.*)
list(FILTER T2S_ALGO_SEGMENT EXCLUDE REGEX "/seg_metrics\\.")
file(GLOB T2S_ALGO_EIGEN CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/geom/laplace.*
     ${CMAKE_SOURCE_DIR}/src/geom/edges.* ${CMAKE_SOURCE_DIR}/src/core/union_find.*)
file(GLOB_RECURSE T2S_ALGO_PIPELINES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.comp
     ${CMAKE_SOURCE_DIR}/shaders/*.glsl ${CMAKE_SOURCE_DIR}/src/gpu/*)
# material.comp includes a header made from materials.def (tools/shaders.cmake)
list(APPEND T2S_ALGO_PIPELINES ${CMAKE_SOURCE_DIR}/src/style/materials/materials.def)
set(algo_lines "")
foreach(kind SEGMENT EIGEN PIPELINES)
  foreach(f ${T2S_ALGO_${kind}})
    string(APPEND algo_lines "${kind} ${f}\n")
  endforeach()
endforeach()
file(WRITE ${T2S_ALGO_INPUTS}.new "${algo_lines}")
configure_file(${T2S_ALGO_INPUTS}.new ${T2S_ALGO_INPUTS} COPYONLY)
add_custom_command(OUTPUT ${T2S_ALGO_HEADER}
                   COMMAND ${CMAKE_COMMAND} -DINPUTS=${T2S_ALGO_INPUTS} -DROOT=${CMAKE_SOURCE_DIR}
                           -DOUT=${T2S_ALGO_HEADER} -P ${CMAKE_SOURCE_DIR}/tools/algo_versions.cmake
                   DEPENDS ${T2S_ALGO_INPUTS} ${CMAKE_SOURCE_DIR}/tools/algo_versions.cmake
                           ${T2S_ALGO_SEGMENT} ${T2S_ALGO_EIGEN} ${T2S_ALGO_PIPELINES}
                   COMMENT "Cache algorithm versions (hashes of their sources)")
add_custom_target(t2s_algo_versions DEPENDS ${T2S_ALGO_HEADER})

file(GLOB_RECURSE T2S_ALL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.c ${CMAKE_SOURCE_DIR}/src/*.cpp)
set(T2S_REF_SOURCES ${T2S_ALL_SOURCES})
list(FILTER T2S_REF_SOURCES INCLUDE REGEX "${T2S_REF_REGEX}")
foreach(layer ${T2S_LAYERS})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${layer}/*.c ${CMAKE_SOURCE_DIR}/src/${layer}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "${T2S_REF_REGEX}")
  list(FILTER srcs EXCLUDE REGEX "${T2S_IO_EXCLUDE_REGEX}")
  if(layer STREQUAL "gpu")
    list(APPEND srcs ${T2S_SPIRV_SOURCES})
  endif()
  add_library(t2s_${layer} STATIC ${srcs})
  add_dependencies(t2s_${layer} t2s_algo_versions)
  foreach(dep ${T2S_LAYER_DEPS_${layer}})
    target_link_libraries(t2s_${layer} PUBLIC t2s_${dep})
  endforeach()
endforeach()

# generated/: core/algo_versions.h and the tokenizer's html_entities.inc
target_include_directories(t2s_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${T2S_GENERATED_DIR})
target_compile_definitions(t2s_core PUBLIC T2S_VERSION="${PROJECT_VERSION}")
if(NOT T2S_BUNDLE) # a bundle finds its files beside the executable (core/fs.h t2s_data_dir)
  target_compile_definitions(t2s_core PUBLIC T2S_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
else()
  target_compile_definitions(t2s_core PRIVATE T2S_BUNDLE=1) # core/glibc_compat.c
endif()
target_link_libraries(t2s_core PUBLIC PkgConfig::XXHASH PkgConfig::CJSON m pthread dl)
target_include_directories(t2s_gpu PUBLIC ${CMAKE_BINARY_DIR}/spirv)
target_link_libraries(t2s_gpu PUBLIC Vulkan::Vulkan)
add_dependencies(t2s_nn t2s_html_entities)
target_link_libraries(t2s_nn PUBLIC PkgConfig::PCRE2 PkgConfig::ZLIB PkgConfig::UTF8PROC)
if(OPENBLAS_LIB)
  target_link_libraries(t2s_nn PUBLIC ${OPENBLAS_LIB})
  target_compile_definitions(t2s_nn PUBLIC T2S_HAVE_OPENBLAS=1)
endif()
target_include_directories(t2s_io PRIVATE ${TINYGLTF_INCLUDE})
if(TINYOBJ_INCLUDE)
  target_include_directories(t2s_io PRIVATE ${TINYOBJ_INCLUDE})
endif()
target_link_libraries(t2s_io PUBLIC ${T2S_IMAGE_LIBS} PkgConfig::ZLIB PkgConfig::CGLM)
if(T2S_IMAGE_IO STREQUAL "minimal")
  target_compile_definitions(t2s_io PUBLIC T2S_IMAGE_IO_MINIMAL=1) # (tests: what it refuses)
endif()
if(TINYOBJ_LIB AND NOT T2S_BUNDLE)
  target_link_libraries(t2s_io PUBLIC ${TINYOBJ_LIB})
else()
  set_property(SOURCE ${CMAKE_SOURCE_DIR}/src/io/obj_adapter.cpp TARGET_DIRECTORY t2s_io APPEND PROPERTY
               COMPILE_DEFINITIONS T2S_TINYOBJ_IMPLEMENTATION)
endif()
target_include_directories(t2s_geom PUBLIC ${CHOLMOD_INCLUDE})
target_link_libraries(t2s_geom PUBLIC ${CHOLMOD_LIB} ${SUITESPARSECONFIG_LIB} ${ARPACK_LIB})
if(OPENBLAS_LIB)
  target_link_libraries(t2s_geom PUBLIC ${OPENBLAS_LIB})
  target_compile_definitions(t2s_geom PUBLIC T2S_HAVE_OPENBLAS=1) # laplace.c's dense products
endif()
# Only the CGAL adapter sees CGAL and Eigen (a system include folder is never added again: that
# would break the C++ headers' #include_next)
set(T2S_CGAL_INCLUDES ${EIGEN3_INCLUDE})
if(NOT CGAL_INCLUDE STREQUAL "/usr/include")
  list(APPEND T2S_CGAL_INCLUDES ${CGAL_INCLUDE})
endif()
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/geom/uv_param_adapter.cpp PROPERTIES
  INCLUDE_DIRECTORIES "${T2S_CGAL_INCLUDES}" COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)

# Reference implementations and test shapes: the tests and `bench` only
add_library(t2s_ref STATIC ${T2S_REF_SOURCES})
target_link_libraries(t2s_ref PUBLIC t2s_style)

# ---- The tool: the app library (commands), `bench` apart (it links t2s_ref), and main ----
file(GLOB T2S_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.c)
set(T2S_BENCH_SOURCES ${T2S_APP_SOURCES})
list(FILTER T2S_BENCH_SOURCES INCLUDE REGEX "/(bench_[a-z_]+|cmd_bench)\\.c$")
list(FILTER T2S_APP_SOURCES EXCLUDE REGEX "/(bench_[a-z_]+|cmd_bench|main)\\.c$")
add_library(t2s_app STATIC ${T2S_APP_SOURCES})
target_link_libraries(t2s_app PUBLIC t2s_style)
add_library(t2s_bench STATIC ${T2S_BENCH_SOURCES})
target_link_libraries(t2s_bench PUBLIC t2s_app t2s_ref)
add_executable(text2scene ${CMAKE_SOURCE_DIR}/src/app/main.c)
target_link_libraries(text2scene PRIVATE t2s_app t2s_bench)

# Every library's whole archive linked against only the libraries it declares: an object that
# calls into a layer above (or into t2s_ref) leaves an undefined symbol and fails this link.
file(WRITE ${CMAKE_BINARY_DIR}/link_check_main.c "int main(void) { return 0; }\n")
foreach(lib ${T2S_LAYERS} ref app bench)
  add_executable(link_check_${lib} ${CMAKE_BINARY_DIR}/link_check_main.c)
  target_link_libraries(link_check_${lib} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,t2s_${lib}>")
  set_target_properties(link_check_${lib} PROPERTIES LINKER_LANGUAGE CXX)
endforeach()

# ---- The report's 3D viewer (three.js bundle) ----
add_subdirectory(web)

# ---- Tests ----
enable_testing()
add_subdirectory(tests)
add_subdirectory(tools)
