# Every tests/test_*.c is one ctest executable (cmocka). Tests run with the Khronos validation
# layer on (T2S_VALIDATE=1); the gpu test fixture fails a test on any validation message.
# Tests label themselves by file name: test_host_* run without a GPU device (also under ASan);
# all others need a Vulkan device (lavapipe in CI).
file(GLOB T2S_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
add_library(t2s_testlib STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/testutil.c)
target_include_directories(t2s_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(t2s_testlib PUBLIC t2s_app t2s_ref PkgConfig::CMOCKA)
set(T2S_SHARED_DATA ${CMAKE_SOURCE_DIR}/../shared/data)
# Every GPU test runs with the layer's synchronization validation on (read/write hazards between
# dispatches and transfers are validation errors); the *_gpuav entries use GPU-assisted
# validation alone (shader instrumentation is costly enough without the hazard tracking).
set(T2S_TEST_ENV_BASE "T2S_VALIDATE=1;T2S_SHARED_DATA=${T2S_SHARED_DATA};T2S_BUILD_DIR=${CMAKE_BINARY_DIR};T2S_TOOL=$<TARGET_FILE:text2scene>;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;XDG_DATA_HOME=${CMAKE_BINARY_DIR}/test-data")
set(T2S_TEST_ENV "${T2S_TEST_ENV_BASE};VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT")
foreach(src ${T2S_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE t2s_testlib)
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
  # Every kernel choice that depends on the subgroup size runs at 16 lanes and at 4 (llvmpipe at
  # 128 bits, the size SwiftShader has: the 8-lane-multiple kernels give way to generic ones).
  if(name MATCHES "^(test_nn_ops_matmul|test_nn_ops_attention|test_nn_clip_gpu|test_style_hist)$")
    add_test(NAME ${name}_lanes16 COMMAND ${name})
    set_tests_properties(${name}_lanes16 PROPERTIES ENVIRONMENT "${props};LP_NATIVE_VECTOR_WIDTH=512;T2S_TEST_SUBGROUP=16"
                         TIMEOUT 900 LABELS gpu SKIP_RETURN_CODE 77)
    add_test(NAME ${name}_lanes4 COMMAND ${name})
    set_tests_properties(${name}_lanes4 PROPERTIES ENVIRONMENT "${props};LP_NATIVE_VECTOR_WIDTH=128;T2S_TEST_SUBGROUP=4"
                         TIMEOUT 900 LABELS gpu SKIP_RETURN_CODE 77)
  endif()
  # The kernels for devices without 64-bit integers or their atomics (T2S_NO_INT64: the *_w32
  # fixed-point scatters and two-pass visibility; shaderInt64 then stays disabled, so the
  # validation layer flags any 64-bit kernel left on that path) through every test of those ops.
  if(name MATCHES "^(test_nn_ops_embed_adam|test_render_raster|test_render_grad|test_render_augment|test_style_hist|test_style_lnsf|test_style_lnsf_visible)$")
    add_test(NAME ${name}_noi64 COMMAND ${name})
    set_tests_properties(${name}_noi64 PROPERTIES ENVIRONMENT "${props};T2S_NO_INT64=1" TIMEOUT 900 LABELS gpu
                         SKIP_RETURN_CODE 77)
  endif()
  # T2S_PROFILE_KIND=gpu: the kernel choices a discrete GPU gets (shared-memory tiles, the gemm
  # attention, the direct histogram, staging copies), on lavapipe, against the same references.
  if(name MATCHES "^(test_nn_ops.*|test_render_.*|test_style_hist)$")
    add_test(NAME ${name}_gpuprofile COMMAND ${name})
    set_tests_properties(${name}_gpuprofile PROPERTIES ENVIRONMENT "${props};T2S_PROFILE_KIND=gpu"
                         TIMEOUT 900 LABELS gpu SKIP_RETURN_CODE 77)
  endif()
  # T2S_DESCRIPTORS=sets: the binding of devices without VK_KHR_push_descriptor, under every op
  # of the generic harness, the runtime's own checks and the rasterizer (seconds each)
  if(name MATCHES "^(test_gpu_runtime|test_nn_ops|test_render_raster|test_render_grad)$")
    add_test(NAME ${name}_sets COMMAND ${name})
    set_tests_properties(${name}_sets PROPERTIES ENVIRONMENT "${props};T2S_DESCRIPTORS=sets"
                         TIMEOUT 900 LABELS gpu SKIP_RETURN_CODE 77)
  endif()
  # The op tests once more under GPU-assisted validation (the layer instruments every shader:
  # out-of-bounds buffer reads and writes are reported as validation errors, which fail the test).
  if(name MATCHES "^(test_nn_ops.*|test_render_(augment|grad|raster)|test_style_hist)$")
    add_test(NAME ${name}_gpuav COMMAND ${name})
    set_tests_properties(${name}_gpuav PROPERTIES
                         ENVIRONMENT "${T2S_TEST_ENV_BASE};VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_GPU_ASSISTED_EXT"
                         TIMEOUT 900 LABELS "gpu;gpuav" SKIP_RETURN_CODE 77)
  endif()
  if(name STREQUAL "test_stylize_paper_shaped")
    set_tests_properties(${name} PROPERTIES LABELS "gpu;slow" TIMEOUT 3600)
  endif()
endforeach()

# lavapipe against a second Vulkan implementation (T2S_SECOND_ICD): tools/test-swiftshader.sh
# runs it (label swiftshader, left out of the main ctest run), with SwiftShader's ICD.
set_tests_properties(test_stylize_second_device PROPERTIES LABELS swiftshader TIMEOUT 1200)

# Kills at any instant: about 15 runs of a small scene; a slow shared machine needs more time.
set_tests_properties(test_stylize_kill PROPERTIES TIMEOUT 2400)
# Tiny stylizes run twice each (push descriptors / descriptor sets; the CPU / GPU profile): over a
# minute on two cores
set_tests_properties(test_gpu_descriptors test_stylize_gpu_profile PROPERTIES LABELS "gpu;slow" TIMEOUT 1800)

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
