# Every tests/test_*.c is one ctest executable (cmocka). Tests run with the Khronos validation
# layer on (T2S_VALIDATE=1); the gpu test fixture fails a test on any validation message.
# Tests label themselves by file name: test_host_* run without a GPU device (also under ASan);
# all others need a Vulkan device (lavapipe in CI).
file(GLOB T2S_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
add_library(t2s_testlib STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/testutil.c)
target_include_directories(t2s_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(t2s_testlib PUBLIC t2s_app t2s_ref PkgConfig::CMOCKA)
set(T2S_SHARED_DATA ${CMAKE_SOURCE_DIR}/../shared/data)
set(T2S_TEST_ENV "T2S_VALIDATE=1;T2S_SHARED_DATA=${T2S_SHARED_DATA};T2S_BUILD_DIR=${CMAKE_BINARY_DIR};T2S_TOOL=$<TARGET_FILE:text2scene>;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;XDG_DATA_HOME=${CMAKE_BINARY_DIR}/test-data")
foreach(src ${T2S_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE t2s_testlib)
  if(T2S_BUNDLE) # the tests' own sources read the tree's assets (t2s_core defines it otherwise)
    target_compile_definitions(${name} PRIVATE T2S_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endif()
  add_test(NAME ${name} COMMAND ${name})
  if(name MATCHES "^test_host_alloc_failures")
    # every allocation of the project's code goes through the failure-injecting wrappers
    target_sources(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_fail.c)
    target_link_options(${name} PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=strdup,--wrap=free)
  endif()
  set(props "${T2S_TEST_ENV}")
  # XDG_DATA_HOME: the user's own CLIP weights (the default folder) do not leak into tests.
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${props}" TIMEOUT 900 SKIP_RETURN_CODE 77)
  if(name MATCHES "^test_host_")
    set_tests_properties(${name} PROPERTIES LABELS host)
  else()
    set_tests_properties(${name} PROPERTIES LABELS gpu)
  endif()
  # A binary with any skipped check exits 77 (tu_exit), which ctest shows as skipped.
  # The CPU matmul tiles are built per subgroup size: llvmpipe runs 8 lanes at 256 bits (its
  # default on AVX2) and 16 at 512 (LP_NATIVE_VECTOR_WIDTH=512), so the tests of the kernels that
  # depend on it run once more at 16 lanes (the fixture checks that they really do).
  if(name MATCHES "^(test_nn_ops_matmul|test_nn_clip_gpu|test_style_hist)$")
    add_test(NAME ${name}_lanes16 COMMAND ${name})
    set_tests_properties(${name}_lanes16 PROPERTIES ENVIRONMENT "${props};LP_NATIVE_VECTOR_WIDTH=512;T2S_TEST_SUBGROUP=16"
                         TIMEOUT 900 LABELS gpu SKIP_RETURN_CODE 77)
  endif()
endforeach()

# The GPU tests that check kernels against their C references and need nothing but a device (no
# tool, no source tree): tools/bundle.sh carries them in the bundle (it asks ctest for the label
# bundle) and tools/gpu-check.sh --bundle runs them on the machine the bundle is taken to.
set_property(TEST test_gpu_runtime test_gpu_validation test_nn_ops test_nn_ops_matmul test_nn_ops_attention
             test_nn_ops_embed_adam test_nn_clip_gpu test_nn_clip_gpu_full test_render_raster test_render_grad
             test_render_augment test_style_hist test_style_lnsf test_style_lnsf_visible test_style_materials
             APPEND PROPERTY LABELS bundle)

# Kills at any instant: about 15 runs of a small scene; a slow shared machine needs more time.
set_tests_properties(test_stylize_kill PROPERTIES TIMEOUT 2400)

# The cluster deployment (deploy/): a real one-node Slurm cluster runs the array script (needs
# slurm-wlm and munge from tools/deps.txt, and root; exit 77 shows as skipped otherwise), and the
# Kubernetes manifest, container file and Slurm script are parsed and checked (python3-yaml).
add_test(NAME test_slurm_array COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_slurm_array.sh)
set_tests_properties(test_slurm_array PROPERTIES ENVIRONMENT "${T2S_TEST_ENV}" TIMEOUT 400 SKIP_RETURN_CODE 77 LABELS gpu)
add_test(NAME test_host_deploy_files COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_deploy_files.py)
set_tests_properties(test_host_deploy_files PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77 LABELS host)
# Fuzz harnesses of the parsers: libFuzzer targets with T2S_FUZZ, else replay executables that
# run the regression inputs and the seed corpus once in every test run.
add_subdirectory(fuzz)
# The generic op harness (tests/op_harness) belongs to test_nn_ops only.
file(GLOB T2S_OP_HARNESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/op_harness/*.c)
target_sources(test_nn_ops PRIVATE ${T2S_OP_HARNESS_SOURCES})
target_include_directories(test_nn_ops PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The build-time reflection of the shaders (tools/spv_reflect) on shaders made to test it.
add_test(NAME test_host_spv_reflect COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/spv_reflect/test_spv_reflect.sh
         ${GLSLANG_VALIDATOR} $<TARGET_FILE:spv_reflect>)
set_tests_properties(test_host_spv_reflect PROPERTIES TIMEOUT 60 LABELS host)

# Includes against the layer graph that the libraries link by (CMakeLists.txt T2S_LAYER_DEPS_*)
set(layer_args "")
foreach(layer ${T2S_LAYERS} app)
  string(REPLACE ";" "," d "${T2S_LAYER_DEPS_${layer}}")
  list(APPEND layer_args "${layer}=${d}")
endforeach()
add_test(NAME test_host_layers COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py
         ${CMAKE_SOURCE_DIR}/src ${layer_args}
         --ref-headers "nn/clip_ref.h,render/render_ref.h,geom/shapes.h,geom/geom_bench.h"
         --ref-users "(_ref\\.c|geom/shapes\\.c|geom/geom_bench\\.c|app/bench_[a-z_]+\\.c|app/cmd_bench\\.c)$")
set_tests_properties(test_host_layers PROPERTIES TIMEOUT 60 LABELS host)
# The stylize stages call services only, never one another (nm on t2s_style's stage objects)
add_test(NAME test_host_stages COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_stages.py
         ${CMAKE_SOURCE_DIR}/src/style $<TARGET_FILE:t2s_style> --nm ${CMAKE_NM})
set_tests_properties(test_host_stages PROPERTIES TIMEOUT 60 LABELS host)
# The cache algorithm versions (tools/algo_versions.cmake) follow their sources
add_test(NAME test_host_algo_versions COMMAND ${CMAKE_COMMAND} -DSCRIPT=${CMAKE_SOURCE_DIR}/tools/algo_versions.cmake
         -DWORK=${CMAKE_BINARY_DIR}/test-algo-versions -P ${CMAKE_CURRENT_SOURCE_DIR}/test_algo_versions.cmake)
set_tests_properties(test_host_algo_versions PROPERTIES TIMEOUT 60 LABELS host)
# Every ctest run starts from an empty cache folder (pipelines, segmentations, eigenfunctions):
# no test passes on what an earlier run or an older build left there.
add_test(NAME test_cache_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_BINARY_DIR}/test-cache)
set_tests_properties(test_cache_clean PROPERTIES FIXTURES_SETUP t2s_test_cache LABELS "host;gpu")
get_property(t2s_all_tests DIRECTORY PROPERTY TESTS)
list(REMOVE_ITEM t2s_all_tests test_cache_clean)
set_tests_properties(${t2s_all_tests} PROPERTIES FIXTURES_REQUIRED t2s_test_cache)

# The bundle's environment script on faked machines (loader and NVIDIA driver layouts), in seconds
add_test(NAME test_host_bundle_env COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/test_bundle_env.sh)
set_tests_properties(test_host_bundle_env PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77 LABELS host)
# The relocatable bundle (tools/bundle.sh) as a stranger runs it: made once by the fixture (a second
# build of the tool, in its own folder; T2S_TEST_BUNDLE names a ready one instead), run in a
# bubblewrap sandbox that hides this system (test_bundle), and the one-node Slurm cluster again
# through the bundle's launcher (test_slurm_array_bundle). Label slow: the fixture takes minutes.
add_test(NAME bundle_make COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/make_bundle.sh ${CMAKE_BINARY_DIR}/bundle)
set_tests_properties(bundle_make PROPERTIES FIXTURES_SETUP t2s_bundle TIMEOUT 3600 RUN_SERIAL TRUE LABELS slow)
add_test(NAME test_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/test_bundle.sh ${CMAKE_BINARY_DIR}/bundle)
set_tests_properties(test_bundle PROPERTIES FIXTURES_REQUIRED t2s_bundle TIMEOUT 1200 SKIP_RETURN_CODE 77 LABELS slow)
add_test(NAME test_slurm_array_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_slurm_array.sh)
set_tests_properties(test_slurm_array_bundle PROPERTIES FIXTURES_REQUIRED t2s_bundle TIMEOUT 400 SKIP_RETURN_CODE 77
                     LABELS slow ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;T2S_TOOL=${CMAKE_BINARY_DIR}/bundle/current/text2scene")
