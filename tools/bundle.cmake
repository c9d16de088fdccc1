# The libraries of a bundle build (T2S_BUNDLE, tools/bundle.sh): the static archive wherever
# Debian ships one, so the bundle carries only the code the tool calls (OpenBLAS alone is 37 MB
# as a shared library, every CPU's kernels and all of LAPACK), and libstdc++ static: no C++
# runtime of ours meets the host's in one process (a host's Vulkan driver may bring its own), and
# Debian 12's libstdc++.so needs glibc 2.36. libgcc_s stays the host's, like glibc (which loads
# it itself): Debian 12's needs glibc 2.35. What has no archive (cJSON, METIS, cmocka for the
# bundled tests) stays shared and tools/bundle.sh copies it beside the binary. The newest glibc
# symbol a bundle then needs is 2.34's (tools/bundle.sh checks).
function(t2s_find_archive var name)
  find_library(${var} NAMES lib${name}.a PATH_SUFFIXES openblas-pthread)
  if(NOT ${var})
    message(FATAL_ERROR "T2S_BUNDLE: no static lib${name}.a (its Debian -dev package ships it)")
  endif()
endfunction()
# archives that come with the compiler (gfortran for ARPACK's and LAPACK's Fortran, OpenMP for CHOLMOD)
function(t2s_compiler_archive var name)
  execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=lib${name}.a OUTPUT_VARIABLE path
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT IS_ABSOLUTE "${path}" OR NOT EXISTS "${path}")
    message(FATAL_ERROR "T2S_BUNDLE: the compiler has no lib${name}.a")
  endif()
  set(${var} ${path} PARENT_SCOPE)
endfunction()

# pkg-config targets keep their include folders; their link is the archive
foreach(pair XXHASH:xxhash PCRE2:pcre2-8 ZLIB:z UTF8PROC:utf8proc PNG:png16 JPEG:jpeg)
  string(REPLACE ":" ";" pair ${pair})
  list(GET pair 0 target)
  list(GET pair 1 lib)
  if(TARGET PkgConfig::${target})
    t2s_find_archive(T2S_A_${target} ${lib})
    set_target_properties(PkgConfig::${target} PROPERTIES INTERFACE_LINK_LIBRARIES "${T2S_A_${target}}")
  endif()
endforeach()
if(TARGET PkgConfig::PNG) # libpng calls zlib: the two as a group, whatever order the rest comes in
  set_target_properties(PkgConfig::PNG PROPERTIES INTERFACE_LINK_LIBRARIES
                        "$<LINK_GROUP:RESCAN,${T2S_A_PNG},${T2S_A_ZLIB}>;m")
endif()
# utf8proc's header marks its functions dllimport unless told the library is static
set_property(TARGET PkgConfig::UTF8PROC APPEND PROPERTY INTERFACE_COMPILE_DEFINITIONS UTF8PROC_STATIC)

# CHOLMOD with the SuiteSparse orderings it calls, ARPACK, OpenBLAS (BLAS and LAPACK) and the
# Fortran runtime, as one group the linker rescans (they call one another in circles)
foreach(lib cholmod amd camd colamd ccolamd suitesparseconfig arpack openblas)
  t2s_find_archive(T2S_A_${lib} ${lib})
endforeach()
t2s_compiler_archive(T2S_A_gfortran gfortran)
t2s_compiler_archive(T2S_A_quadmath quadmath)
t2s_compiler_archive(T2S_A_gomp gomp)
find_library(T2S_METIS_LIB NAMES metis libmetis.so.5 REQUIRED) # no archive in Debian: shared, bundled
add_library(t2s_bundle_math INTERFACE)
target_link_libraries(t2s_bundle_math INTERFACE
  "$<LINK_GROUP:RESCAN,${T2S_A_cholmod},${T2S_A_amd},${T2S_A_camd},${T2S_A_colamd},${T2S_A_ccolamd},${T2S_A_suitesparseconfig},${T2S_A_arpack},${T2S_A_openblas},${T2S_A_gfortran},${T2S_A_quadmath},${T2S_A_gomp}>"
  ${T2S_METIS_LIB} pthread m dl)
set(CHOLMOD_LIB t2s_bundle_math)
set(SUITESPARSECONFIG_LIB "")
set(ARPACK_LIB "")
set(OPENBLAS_LIB t2s_bundle_math)

add_link_options(-static-libstdc++ -Wl,--undefined=arc4random) # src/core/glibc_compat.c
execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.a OUTPUT_VARIABLE T2S_A_stdcxx
                OUTPUT_STRIP_TRAILING_WHITESPACE)
# what is linked in, for the bundle's MANIFEST.txt and copyright files (tools/bundle.sh)
set(archives "")
foreach(a T2S_A_XXHASH T2S_A_PCRE2 T2S_A_ZLIB T2S_A_UTF8PROC T2S_A_PNG T2S_A_JPEG T2S_A_cholmod T2S_A_amd T2S_A_camd
          T2S_A_colamd T2S_A_ccolamd T2S_A_suitesparseconfig T2S_A_arpack T2S_A_openblas T2S_A_gfortran T2S_A_quadmath
          T2S_A_gomp T2S_A_stdcxx)
  if(${a})
    string(APPEND archives "${${a}}\n")
  endif()
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/bundle-archives.txt "${archives}")
