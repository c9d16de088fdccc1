/* Every GPU test runs under the Khronos validation layer: check that it is really active when
 * T2S_VALIDATE=1 (so a clean test run means something), that the chosen device has what the
 * kernels need, and that the profile picks kernel variants by device type. */
#include <stdlib.h>
#include <string.h>

#include <vulkan/vulkan.h>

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
    assert_true(p->atomic_int64);
    assert_true(p->subgroup_size >= 1);
    /* kernel variant choice follows the device type */
    assert_int_equal(p->prefer_shared_tiles, !p->is_cpu);
    if (strstr(p->device_name, "llvmpipe")) assert_true(p->is_cpu && p->unified_memory);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_validation_layer_active),
        cmocka_unit_test(test_profile_is_consistent),
        cmocka_unit_test(test_op_table_rows_are_sane),
    };
    return tu_exit(cmocka_run_group_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}
