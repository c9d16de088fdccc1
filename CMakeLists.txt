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

find_package(PkgConfig REQUIRED)
find_package(Vulkan REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(UTF8PROC REQUIRED IMPORTED_TARGET libutf8proc)
pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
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

# ---- Core library: everything under src/ except the app ----
file(GLOB_RECURSE T2S_LIB_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/src/*.c ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER T2S_LIB_SOURCES EXCLUDE REGEX "/src/app/")
add_library(t2s_core STATIC ${T2S_LIB_SOURCES} ${T2S_SPIRV_SOURCES})
target_include_directories(t2s_core PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/spirv
                           ${CHOLMOD_INCLUDE})
target_include_directories(t2s_core PRIVATE ${TINYGLTF_INCLUDE} ${T2S_GENERATED_DIR})
add_dependencies(t2s_core t2s_html_entities)
if(TINYOBJ_INCLUDE)
  target_include_directories(t2s_core PRIVATE ${TINYOBJ_INCLUDE})
endif()
# Only the CGAL adapter sees CGAL and Eigen (a system include folder is never added again: that
# would break the C++ headers' #include_next)
set(T2S_CGAL_INCLUDES ${EIGEN3_INCLUDE})
if(NOT CGAL_INCLUDE STREQUAL "/usr/include")
  list(APPEND T2S_CGAL_INCLUDES ${CGAL_INCLUDE})
endif()
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/geom/uv_param_adapter.cpp PROPERTIES
  INCLUDE_DIRECTORIES "${T2S_CGAL_INCLUDES}" COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)
target_compile_definitions(t2s_core PUBLIC T2S_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           T2S_VERSION="${PROJECT_VERSION}")
target_link_libraries(t2s_core PUBLIC Vulkan::Vulkan PkgConfig::CJSON PkgConfig::PCRE2
                      PkgConfig::ZLIB PkgConfig::UTF8PROC PkgConfig::OIIO PkgConfig::CGLM
                      ${CHOLMOD_LIB} ${SUITESPARSECONFIG_LIB} ${ARPACK_LIB} m pthread dl)
if(TINYOBJ_LIB)
  target_link_libraries(t2s_core PUBLIC ${TINYOBJ_LIB})
endif()
if(OPENBLAS_LIB)
  target_link_libraries(t2s_core PUBLIC ${OPENBLAS_LIB})
  target_compile_definitions(t2s_core PUBLIC T2S_HAVE_OPENBLAS=1)
endif()

# ---- The tool ----
file(GLOB T2S_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.c)
add_executable(text2scene ${T2S_APP_SOURCES})
target_link_libraries(text2scene PRIVATE t2s_core)

# ---- The report's 3D viewer (three.js bundle) ----
add_subdirectory(web)

# ---- Tests ----
enable_testing()
add_subdirectory(tests)
add_subdirectory(tools)
