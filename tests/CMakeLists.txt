# Every tests/test_*.c is one ctest executable (cmocka), named as its file. Names, labels and how
# to run one test or one case of it: docs/testing.md. Tests run with the Khronos validation
# layer on (T2S_VALIDATE=1); the gpu test fixture fails a test on any validation message.
# Labels: host (test_host_*: no Vulkan device, also run under ASan by tools/test.sh) or gpu (all
# others: a Vulkan device, lavapipe in CI); e2e (the built tool run on whole scenes); slow
# (T2S_SLOW_TESTS below): ctest -LE slow is the quick set.
file(GLOB T2S_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
add_library(t2s_testlib STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/testutil.c)
target_include_directories(t2s_testlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(t2s_testlib PUBLIC t2s_app t2s_ref PkgConfig::CMOCKA)
set(T2S_SHARED_DATA ${CMAKE_SOURCE_DIR}/../shared/data)
# XDG_*: the user's own caches and CLIP weights (the default folder) do not leak into tests.
# Every GPU test runs with the layer's synchronization validation on (read/write hazards between
# dispatches and transfers are validation errors); the *_gpuav entries use GPU-assisted
# validation alone (shader instrumentation is costly enough without the hazard tracking).
# LP_NATIVE_VECTOR_WIDTH=256: the tests' llvmpipe runs the 8-lane kernels (its own default, and the
# tool's everywhere but on Zen 5, where the tool picks 512: gpu/vector_width.c) whatever the CPU, so
# a test means the same on every machine; the 16-lane ones are the _lanes16 entries below.
set(T2S_TEST_ENV_BASE "LP_NATIVE_VECTOR_WIDTH=256;T2S_VALIDATE=1;T2S_SHARED_DATA=${T2S_SHARED_DATA};T2S_BUILD_DIR=${CMAKE_BINARY_DIR};T2S_TOOL=$<TARGET_FILE:text2scene>;XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;XDG_DATA_HOME=${CMAKE_BINARY_DIR}/test-data")
set(T2S_TEST_ENV "${T2S_TEST_ENV_BASE};VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT")
# The CPU matmul tiles are built per subgroup size: llvmpipe runs 8 lanes at 256 bits (its
# default on AVX2) and 16 at 512 (LP_NATIVE_VECTOR_WIDTH=512, the tool's pick on Zen 5), so the tests of the kernels that
# depend on it run once more at 16 lanes as NAME_lanes16 (the fixture checks that they really do).
set(T2S_LANES16_ENV "LP_NATIVE_VECTOR_WIDTH=512;T2S_TEST_SUBGROUP=16")
# ... and at 4 lanes (llvmpipe at 128 bits, the size SwiftShader has: the kernels built for
# multiples of 8 lanes give way to generic ones) as NAME_lanes4.
set(T2S_LANES4_ENV "LP_NATIVE_VECTOR_WIDTH=128;T2S_TEST_SUBGROUP=4")
# The fallbacks, each forced on lavapipe: NAME_noi64 (T2S_NO_INT64: the *_w32 fixed-point
# scatters and two-pass visibility of devices without 64-bit integers; shaderInt64 stays disabled,
# so the layer flags any 64-bit kernel left on that path), NAME_gpuprofile (T2S_PROFILE_KIND=gpu:
# the kernel choices of a discrete GPU), NAME_sets (T2S_DESCRIPTORS=sets: the binding of devices
# without VK_KHR_push_descriptor), NAME_gpuav (GPU-assisted validation: out-of-bounds accesses).
set(T2S_NOI64_ENV "T2S_NO_INT64=1")
set(T2S_GPUPROFILE_ENV "T2S_PROFILE_KIND=gpu")
set(T2S_SETS_ENV "T2S_DESCRIPTORS=sets")
set(T2S_NOI64_TESTS test_nn_ops_embed_adam test_render_raster test_render_grad test_render_augment test_style_hist
    test_style_lnsf test_style_lnsf_visible)
set(T2S_GPUPROFILE_TESTS test_nn_ops test_nn_ops_attention test_nn_ops_matmul test_nn_ops_embed_adam test_render_augment
    test_render_cli test_render_grad test_render_raster test_style_hist)
set(T2S_SETS_TESTS test_gpu_runtime test_nn_ops test_render_raster test_render_grad)
set(T2S_GPUAV_TESTS test_nn_ops test_nn_ops_attention test_nn_ops_matmul test_nn_ops_embed_adam test_render_augment
    test_render_grad test_render_raster test_style_hist)

# t2s_add_test(NAME EXE [VAR=value ...]): a ctest entry running EXE with the tests' environment and
# the extra variables. A binary with any skipped check exits 77 (tu_exit), which ctest shows as
# skipped.
function(t2s_add_test name exe)
  set(env ${T2S_TEST_ENV} ${ARGN})
  add_test(NAME ${name} COMMAND ${exe})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${env}" TIMEOUT 900 SKIP_RETURN_CODE 77)
endfunction()
# t2s_add_variants(NAME EXE [VAR=value ...]): NAME's forced-fallback entries, for the lists above.
function(t2s_add_variants name exe)
  if(name IN_LIST T2S_NOI64_TESTS)
    t2s_add_test(${name}_noi64 ${exe} ${ARGN} ${T2S_NOI64_ENV})
  endif()
  if(name IN_LIST T2S_GPUPROFILE_TESTS)
    t2s_add_test(${name}_gpuprofile ${exe} ${ARGN} ${T2S_GPUPROFILE_ENV})
  endif()
  if(name IN_LIST T2S_SETS_TESTS)
    t2s_add_test(${name}_sets ${exe} ${ARGN} ${T2S_SETS_ENV})
  endif()
  if(name IN_LIST T2S_GPUAV_TESTS)
    add_test(NAME ${name}_gpuav COMMAND ${exe})
    set_tests_properties(${name}_gpuav PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 ENVIRONMENT
      "${T2S_TEST_ENV_BASE};VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_GPU_ASSISTED_EXT;${ARGN}")
  endif()
endfunction()

foreach(src ${T2S_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE t2s_testlib)
  if(T2S_BUNDLE) # the tests' own sources read the tree's assets (t2s_core defines it otherwise)
    target_compile_definitions(${name} PRIVATE T2S_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endif()
  if(name MATCHES "^test_host_io_alloc_failures")
    # every allocation of the project's code goes through the failure-injecting wrappers
    target_sources(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support/alloc_fail.c)
    target_link_options(${name} PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=strdup,--wrap=free)
  endif()
  if(NOT name STREQUAL "test_nn_ops") # below: one entry per group of ops
    t2s_add_test(${name} ${name})
    t2s_add_variants(${name} ${name})
  endif()
  if(name MATCHES "^(test_nn_clip_gpu|test_style_hist)$")
    t2s_add_test(${name}_lanes16 ${name} ${T2S_LANES16_ENV})
    t2s_add_test(${name}_lanes4 ${name} ${T2S_LANES4_ENV})
  endif()
endforeach()

# The generic op harness (tests/op_harness) belongs to test_nn_ops only. Its matmul descriptors
# (every kernel variant, transpose mode and weight storage; also at 16 lanes) and attention are
# entries of their own; test_nn_ops is every other op (T2S_TEST_OP, test_nn_ops.c's op filter).
file(GLOB T2S_OP_HARNESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/op_harness/*.c)
target_sources(test_nn_ops PRIVATE ${T2S_OP_HARNESS_SOURCES})
target_include_directories(test_nn_ops PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(group "test_nn_ops|-matmul*,-attention*" "test_nn_ops_attention|attention*" "test_nn_ops_matmul|matmul*")
  string(REPLACE "|" ";" g "${group}")
  list(GET g 0 name)
  list(GET g 1 ops)
  t2s_add_test(${name} test_nn_ops "T2S_TEST_OP=${ops}")
  t2s_add_variants(${name} test_nn_ops "T2S_TEST_OP=${ops}")
endforeach()
t2s_add_test(test_nn_ops_matmul_lanes16 test_nn_ops "T2S_TEST_OP=matmul*" ${T2S_LANES16_ENV})
t2s_add_test(test_nn_ops_attention_lanes16 test_nn_ops "T2S_TEST_OP=attention*" ${T2S_LANES16_ENV})
t2s_add_test(test_nn_ops_matmul_lanes4 test_nn_ops "T2S_TEST_OP=matmul*" ${T2S_LANES4_ENV})
t2s_add_test(test_nn_ops_attention_lanes4 test_nn_ops "T2S_TEST_OP=attention*" ${T2S_LANES4_ENV})

# Kills at any instant: about 15 runs of a small scene; a slow shared machine needs more time.
set_tests_properties(test_e2e_stylize_kill PROPERTIES TIMEOUT 2400)
# The paper preset's sizes with the counts cut, colour-only and with a 224-px random CLIP
set_tests_properties(test_e2e_stylize_paper_shaped PROPERTIES TIMEOUT 3600)
# Tiny stylizes run twice each (push descriptors / descriptor sets; the CPU / GPU profile)
set_tests_properties(test_gpu_descriptors test_e2e_stylize_gpu_profile PROPERTIES TIMEOUT 1800)
set_tests_properties(test_e2e_stylize_second_device PROPERTIES TIMEOUT 1200)
# Two renders and two tiny stylizes, each unforced and with the device limits forced small
set_tests_properties(test_e2e_limits_forced PROPERTIES TIMEOUT 1800)

# The cluster deployment (deploy/): a real one-node Slurm cluster runs the array script (needs
# slurm-wlm and munge from tools/deps.txt, and root; exit 77 shows as skipped otherwise), and the
# Kubernetes manifest, container file and Slurm script are parsed and checked (python3-yaml).
add_test(NAME test_deploy_slurm_array COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_slurm_array.sh)
set_tests_properties(test_deploy_slurm_array PROPERTIES ENVIRONMENT "${T2S_TEST_ENV}" TIMEOUT 400 SKIP_RETURN_CODE 77)
add_test(NAME test_host_deploy_files COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_deploy_files.py)
set_tests_properties(test_host_deploy_files PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77)
# The relocatable bundle (tools/bundle.sh, docs/gpu-check.md): its environment script on faked
# machines (loader and NVIDIA driver layouts, seconds); the bundle as a stranger runs it, made once
# by the fixture test_deploy_bundle_make (a second build of the tool in its own folder, minutes;
# T2S_TEST_BUNDLE names a ready bundle or .tar.zst instead), run in a bubblewrap sandbox that hides
# this system (test_deploy_bundle: the libraries, info, the quick bundled tests, a tiny stylize;
# test_deploy_bundle_gpu_check: gpu-check.sh's rehearsal on lavapipe, under 8 minutes), and the one-node Slurm cluster again through the
# bundle's launcher (test_deploy_slurm_array_bundle).
add_test(NAME test_host_deploy_bundle_env COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/test_bundle_env.sh)
set_tests_properties(test_host_deploy_bundle_env PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77)
add_test(NAME test_deploy_bundle_make COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/make_bundle.sh ${CMAKE_BINARY_DIR}/bundle)
set_tests_properties(test_deploy_bundle_make PROPERTIES TIMEOUT 3600 RUN_SERIAL TRUE)
add_test(NAME test_deploy_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/test_bundle.sh ${CMAKE_BINARY_DIR}/bundle)
set_tests_properties(test_deploy_bundle PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77)
add_test(NAME test_deploy_bundle_gpu_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bundle/test_bundle_gpu_check.sh
         ${CMAKE_BINARY_DIR}/bundle)
set_tests_properties(test_deploy_bundle_gpu_check PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
add_test(NAME test_deploy_slurm_array_bundle COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/test_slurm_array.sh)
set_tests_properties(test_deploy_slurm_array_bundle PROPERTIES TIMEOUT 400 SKIP_RETURN_CODE 77
                     ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;T2S_TOOL=${CMAKE_BINARY_DIR}/bundle/current/text2scene")
# Fuzz harnesses of the parsers: libFuzzer targets with T2S_FUZZ, else replay executables that
# run the regression inputs and the seed corpus once in every test run.
add_subdirectory(fuzz)

# The build-time reflection of the shaders (tools/spv_reflect) on shaders made to test it.
add_test(NAME test_host_tools_spv_reflect COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/spv_reflect/test_spv_reflect.sh
         ${GLSLANG_VALIDATOR} $<TARGET_FILE:spv_reflect>)
set_tests_properties(test_host_tools_spv_reflect PROPERTIES TIMEOUT 60)

# Includes against the layer graph that the libraries link by (CMakeLists.txt T2S_LAYER_DEPS_*)
set(layer_args "")
foreach(layer ${T2S_LAYERS} app)
  string(REPLACE ";" "," d "${T2S_LAYER_DEPS_${layer}}")
  list(APPEND layer_args "${layer}=${d}")
endforeach()
add_test(NAME test_host_src_layers COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py
         ${CMAKE_SOURCE_DIR}/src ${layer_args}
         --ref-headers "nn/clip_ref.h,render/render_ref.h,geom/shapes.h,geom/geom_bench.h"
         --ref-users "(_ref\\.c|geom/shapes\\.c|geom/geom_bench\\.c|app/bench_[a-z_]+\\.c|app/cmd_bench\\.c)$")
set_tests_properties(test_host_src_layers PROPERTIES TIMEOUT 60)
# The stylize stages call services only, never one another (nm on t2s_style's stage objects)
add_test(NAME test_host_src_stages COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_stages.py
         ${CMAKE_SOURCE_DIR}/src/style $<TARGET_FILE:t2s_style> --nm ${CMAKE_NM})
set_tests_properties(test_host_src_stages PROPERTIES TIMEOUT 60)
# The cache algorithm versions (tools/algo_versions.cmake) follow their sources
add_test(NAME test_host_tools_algo_versions COMMAND ${CMAKE_COMMAND} -DSCRIPT=${CMAKE_SOURCE_DIR}/tools/algo_versions.cmake
         -DWORK=${CMAKE_BINARY_DIR}/test-algo-versions -P ${CMAKE_CURRENT_SOURCE_DIR}/test_algo_versions.cmake)
set_tests_properties(test_host_tools_algo_versions PROPERTIES TIMEOUT 60)
# Every ctest run starts from an empty cache folder (pipelines, segmentations, eigenfunctions):
# no test passes on what an earlier run or an older build left there.
add_test(NAME test_cache_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_BINARY_DIR}/test-cache)
set_tests_properties(test_cache_clean PROPERTIES FIXTURES_SETUP t2s_test_cache LABELS "host;gpu")
get_property(t2s_all_tests DIRECTORY PROPERTY TESTS)
list(REMOVE_ITEM t2s_all_tests test_cache_clean)
set_tests_properties(${t2s_all_tests} PROPERTIES FIXTURES_REQUIRED t2s_test_cache)

# Slow: over about 20 s alone on the 2-core development machine (ctest -j1; docs/testing.md has
# the measured times); ctest -LE slow, the quick set, leaves them out.
set(T2S_SLOW_TESTS
    test_e2e_stylize test_e2e_stylize_kill test_e2e_stylize_structure test_e2e_stylize_structure_labels
    test_e2e_stylize_texture test_e2e_stylize_viewer test_e2e_blender test_e2e_edit test_e2e_batch_cluster
    test_e2e_clip_default_folder test_deploy_slurm_array test_deploy_bundle_make test_deploy_bundle
    test_deploy_bundle_gpu_check test_deploy_slurm_array_bundle test_nn_clip_gpu_full test_nn_clip_gpu_lanes16
    test_nn_ops_matmul
    test_nn_ops_matmul_lanes16 test_host_app_cli_numbers
    test_host_app_batch_shard test_host_geom_parts test_host_geom_uv_atlas test_host_geom_cli
    test_e2e_stylize_paper_shaped test_e2e_stylize_gpu_profile test_e2e_stylize_no_int64 test_e2e_stylize_second_device
    test_e2e_eval test_e2e_plan test_gpu_descriptors test_style_clip_guide test_nn_ops_matmul_gpuprofile
    test_nn_ops_matmul_lanes4 test_style_hist_gpuprofile test_style_hist_noi64 test_style_hist_lanes16
    test_style_hist_lanes4 test_e2e_limits_forced)
# Extra labels: swiftshader (lavapipe against a second Vulkan implementation, T2S_SECOND_ICD: run by
# tools/test-swiftshader.sh with SwiftShader's ICD, left out of the main ctest run), gpuav.
set(T2S_SWIFTSHADER_TESTS test_e2e_stylize_second_device)
# Labels by name (docs/testing.md): host or gpu, e2e, slow.
foreach(t ${t2s_all_tests})
  if(t MATCHES "^test_host_")
    set(labels host)
  else()
    set(labels gpu)
  endif()
  if(t MATCHES "^test_(e2e|deploy)_")
    list(APPEND labels e2e)
  endif()
  if(t IN_LIST T2S_SLOW_TESTS)
    list(APPEND labels slow)
  endif()
  if(t IN_LIST T2S_SWIFTSHADER_TESTS)
    list(APPEND labels swiftshader)
  endif()
  if(t MATCHES "_gpuav$")
    list(APPEND labels gpuav)
  endif()
  set_tests_properties(${t} PROPERTIES LABELS "${labels}")
endforeach()
foreach(t ${T2S_SLOW_TESTS})
  if(NOT t IN_LIST t2s_all_tests)
    message(FATAL_ERROR "T2S_SLOW_TESTS names ${t}, which is not a test")
  endif()
endforeach()
# ctest -j starts the tests of highest COST first: the slow ones, so the quick ones fill the end of
# the run instead of one slow test running alone on a core (a clean clone has no timings of an
# earlier run to order by; the last CI run ended with test_nn_ops_matmul_lanes16 alone for 85 s)
set_tests_properties(${T2S_SLOW_TESTS} PROPERTIES COST 100)
# Set after the labels: the bundle's fixture, and the label bundle on the GPU tests that check
# kernels against their C references and need nothing but a device (no tool, no source tree):
# tools/bundle.sh builds their programs (t2s_bundle_tests), asks ctest for that label and carries
# them; gpu-check.sh --bundle runs them.
set_property(TEST test_deploy_bundle test_deploy_bundle_gpu_check test_deploy_slurm_array_bundle APPEND PROPERTY
             FIXTURES_REQUIRED t2s_bundle)
set_property(TEST test_deploy_bundle_make APPEND PROPERTY FIXTURES_SETUP t2s_bundle)
# Label deploy_bundle: a second build of the tool and about 15 minutes on the 2-core machine,
# more than CI's 30 minutes leave; tools/test.sh runs them with T2S_TEST_DEPLOY_BUNDLE=1 only.
set_property(TEST test_deploy_bundle_make test_deploy_bundle test_deploy_bundle_gpu_check test_deploy_slurm_array_bundle
             APPEND PROPERTY LABELS deploy_bundle)
set_property(TEST test_gpu_runtime test_gpu_validation test_nn_ops test_nn_ops_matmul test_nn_ops_attention
             test_nn_ops_embed_adam test_nn_clip_gpu test_nn_clip_gpu_full test_render_raster test_render_grad
             test_render_augment test_style_hist test_style_lnsf test_style_lnsf_visible test_style_materials
             APPEND PROPERTY LABELS bundle)
add_custom_target(t2s_bundle_tests DEPENDS test_gpu_runtime test_gpu_validation test_nn_ops test_nn_ops_embed_adam
                  test_nn_clip_gpu test_nn_clip_gpu_full test_render_raster test_render_grad test_render_augment
                  test_style_hist test_style_lnsf test_style_lnsf_visible test_style_materials)
