/* Every GPU test runs under the Khronos validation layer: check that it is really active when
 * T2S_VALIDATE=1 (so a clean test run means something), that the chosen device has what the
 * kernels need, and that the profile picks kernel variants by device type. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vulkan/vulkan.h>

#include "gpu/gpu_internal.h"
#include "testutil.h"

static void test_validation_layer_active(void **state)
{
    const char *v = getenv("T2S_VALIDATE");
    if (v && !strcmp(v, "0")) { /* gpu-check.sh --bundle where the layer is not installed */
        tu_skip_note(1, "T2S_VALIDATE=0: the validation layer is off by request");
        return;
    }
    assert_true(gpu_validation_enabled(tu_gpu));
    assert_int_equal(gpu_validation_messages(tu_gpu), 0);
}

static void test_profile_is_consistent(void **state)
{
    const gpu_profile *p = gpu_get_profile(tu_gpu);
    assert_true(strlen(p->device_name) > 0);
    /* the limits the profile keeps are the device's own, as Vulkan reports them to anyone */
    VkInstanceCreateInfo ici = {.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    VkInstance inst;
    assert_int_equal(vkCreateInstance(&ici, NULL, &inst), VK_SUCCESS);
    uint32_t n = 0;
    vkEnumeratePhysicalDevices(inst, &n, NULL);
    VkPhysicalDevice devs[16];
    if (n > 16) n = 16;
    vkEnumeratePhysicalDevices(inst, &n, devs);
    int found = 0;
    for (uint32_t i = 0; i < n; i++) {
        VkPhysicalDeviceProperties dp;
        vkGetPhysicalDeviceProperties(devs[i], &dp);
        if (strcmp(dp.deviceName, p->device_name)) continue;
        found = 1;
        assert_int_equal(p->max_storage_range, dp.limits.maxStorageBufferRange);
        assert_int_equal(p->storage_align, dp.limits.minStorageBufferOffsetAlignment);
    }
    vkDestroyInstance(inst, NULL);
    assert_true(found);
    /* the 64-bit kernels only where the device has 64-bit integers and their buffer atomics */
    assert_int_equal(p->fixed_words, !p->atomic_int64);
    if (p->atomic_int64) assert_true(p->int64);
    assert_true(p->subgroup_size >= 1);
    /* kernel variant choice follows the device type the driver reports, never its name */
    assert_int_equal(p->prefer_shared_tiles, !p->is_cpu);
    if (!p->profile_forced) {
        assert_int_equal(p->is_cpu, p->device_type == VK_PHYSICAL_DEVICE_TYPE_CPU);
        if (p->device_type == VK_PHYSICAL_DEVICE_TYPE_CPU) assert_true(p->unified_memory);
    }
}

/* T2S_PROFILE_KIND (here its gpu_options twin) forces either profile on any device; the GPU one
 * also moves memory behind staging copies, as on a discrete GPU */
static void test_profile_kind_forced(void **state)
{
    for (int k = 0; k < 2; k++) {
        /* the layer as the fixture has it (a bundle's gpu-check.sh runs without it where it is absent) */
        gpu_options opt = {.validate = gpu_validation_enabled(tu_gpu), .profile = 0, .profile_kind = k ? "gpu" : "cpu"};
        gpu_ctx *g = NULL;
        assert_int_equal(gpu_create(&opt, &g), T2S_OK);
        const gpu_profile *p = gpu_get_profile(g);
        assert_true(p->profile_forced);
        assert_int_equal(p->is_cpu, !k);
        assert_int_equal(p->prefer_shared_tiles, k);
        if (k) assert_false(p->unified_memory);
        /* transfers work either way (mapped, or through the staging buffer) */
        float x[1000], y[1000];
        for (int i = 0; i < 1000; i++) x[i] = (float)i * 0.25f;
        gpu_buf b;
        assert_int_equal(gpu_alloc(g, sizeof x, &b), T2S_OK);
        assert_int_equal(gpu_upload(g, b, 0, x, sizeof x), T2S_OK);
        assert_int_equal(gpu_download(g, b, 0, y, sizeof y), T2S_OK);
        assert_memory_equal(x, y, sizeof x);
        assert_int_equal(gpu_fill(g, b, 0x3f800000u), T2S_OK);
        assert_int_equal(gpu_download(g, b, 40, y, 400), T2S_OK);
        for (int i = 0; i < 100; i++) assert_true(y[i] == 1.0f);
        gpu_free(g, &b);
        assert_int_equal(gpu_validation_messages(g), 0);
        gpu_destroy(g);
    }
    gpu_options bad = {.validate = 0, .profile = 0, .profile_kind = "fast"};
    gpu_ctx *g = NULL;
    assert_int_equal(gpu_create(&bad, &g), T2S_E_USAGE);
    assert_non_null(strstr(t2s_last_error(), "T2S_PROFILE_KIND=fast"));
}

static void test_op_table_rows_are_sane(void **state)
{
    for (int i = 0; i < GPU_OP_COUNT; i++) {
        const gpu_op_info *op = gpu_op_get((gpu_op)i);
        assert_non_null(op->spirv);
        assert_true(op->spirv_words > 5);
        assert_int_equal(op->spirv[0], 0x07230203u); /* SPIR-V magic */
        assert_true(op->push_bytes % 4 == 0 && op->push_bytes <= 128);
        assert_true(op->write_mask != 0 && op->write_mask < (1u << op->n_bindings));
        /* reflected: texel buffers are read-only; their texel size comes from op_texel.def */
        assert_int_equal(op->texel_mask & op->write_mask, 0);
        assert_true(op->texel_mask < (1u << op->n_bindings));
        assert_true(op->texel_floats == 1 || op->texel_floats == 4);
        assert_true(op->den[0] >= 1 && op->den[1] >= 1 && op->den[2] >= 1);
        for (int k = 0; k < i; k++) assert_string_not_equal(op->name, gpu_op_get((gpu_op)k)->name);
    }
}

/* The suite runs with synchronization validation (tests/CMakeLists.txt): a clean run means
 * "0 hazards" only if the layer really reports one. Two fills of one range with no barrier
 * between them (a write-after-write hazard) on a context of its own must be reported. */
static void test_sync_validation_reports_a_hazard(void **state)
{
    const char *en = getenv("VK_LAYER_ENABLES");
    if (!en || !strstr(en, "SYNCHRONIZATION")) {
        tu_skip_note(0, "synchronization validation is not enabled (VK_LAYER_ENABLES)");
        skip();
    }
    gpu_options opt = {.device = NULL, .validate = 1, .profile = 0};
    char idx[16];
    snprintf(idx, sizeof idx, "%u", gpu_device_index(tu_gpu));
    opt.device = idx;
    gpu_ctx *c;
    assert_int_equal(gpu_create(&opt, &c), T2S_OK);
    gpu_buf b;
    assert_int_equal(gpu_alloc(c, 4096, &b), T2S_OK);
    VkCommandBufferAllocateInfo ai = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO, .commandPool = c->pool,
                                      .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY, .commandBufferCount = 1};
    VkCommandBuffer cb;
    assert_int_equal(vkAllocateCommandBuffers(c->device, &ai, &cb), VK_SUCCESS);
    VkCommandBufferBeginInfo bi = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    assert_int_equal(vkBeginCommandBuffer(cb, &bi), VK_SUCCESS);
    VkBuffer vb = c->chunks[b.chunk - 1].buffer;
    vkCmdFillBuffer(cb, vb, b.offset, 4096, 0);
    vkCmdFillBuffer(cb, vb, b.offset, 4096, 1); /* no barrier: write after write */
    assert_int_equal(vkEndCommandBuffer(cb), VK_SUCCESS);
    VkSubmitInfo si = {.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO, .commandBufferCount = 1, .pCommandBuffers = &cb};
    assert_int_equal(vkQueueSubmit(c->queue, 1, &si, VK_NULL_HANDLE), VK_SUCCESS);
    assert_int_equal(vkQueueWaitIdle(c->queue), VK_SUCCESS);
    vkFreeCommandBuffers(c->device, c->pool, 1, &cb);
    uint32_t n = gpu_validation_messages(c);
    gpu_free(c, &b);
    gpu_destroy(c);
    if (n == 0) fail_msg("synchronization validation is on but reported no hazard for two unordered fills");
    printf("synchronization validation reported the planted hazard (%u message(s) above are expected)\n", n);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_validation_layer_active),
        cmocka_unit_test(test_profile_is_consistent),
        cmocka_unit_test(test_profile_kind_forced),
        cmocka_unit_test(test_op_table_rows_are_sane),
        cmocka_unit_test(test_sync_validation_reports_a_hazard),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}
