/* The Vulkan runtime: allocation and coalescing, transfers, dispatch by element counts,
 * automatic barrier placement, resubmission, validation-clean operation. */
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

typedef struct { uint32_t n; float step; } iota_push;

static void test_alloc_reuse_and_coalesce(void **state)
{
    uint64_t before = gpu_bytes_in_use(tu_gpu);
    gpu_buf a, b, c;
    assert_int_equal(gpu_alloc(tu_gpu, 1000, &a), T2S_OK);
    assert_int_equal(gpu_alloc(tu_gpu, 3000, &b), T2S_OK);
    assert_int_equal(gpu_alloc(tu_gpu, 5000, &c), T2S_OK);
    assert_true(a.offset % gpu_get_profile(tu_gpu)->storage_align == 0);
    assert_true(b.offset >= a.offset + 1000 || b.chunk != a.chunk);
    uint64_t a_off = a.offset;
    gpu_free(tu_gpu, &a);
    gpu_free(tu_gpu, &b);
    assert_int_equal(a.chunk, 0);
    /* the two freed neighbours coalesce: a 3900-byte block fits where a and b were */
    gpu_buf d;
    assert_int_equal(gpu_alloc(tu_gpu, 3900, &d), T2S_OK);
    assert_int_equal(d.offset, a_off);
    gpu_free(tu_gpu, &d);
    gpu_free(tu_gpu, &c);
    assert_int_equal(gpu_bytes_in_use(tu_gpu), before);
    assert_true(gpu_bytes_peak(tu_gpu) >= 9000);
    tu_assert_no_validation_messages();
}

static void test_upload_download_fill(void **state)
{
    enum { N = 10007 };
    float *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y);
    tu_fill_uniform(x, N, -1, 1, 7);
    gpu_buf b = tu_upload(x, N);
    assert_int_equal(gpu_download(tu_gpu, b, 0, y, N * sizeof *y), T2S_OK);
    assert_memory_equal(x, y, N * sizeof *x);
    /* partial transfers at an offset */
    assert_int_equal(gpu_upload(tu_gpu, b, 40, x, 400), T2S_OK);
    assert_int_equal(gpu_download(tu_gpu, b, 40, y, 400), T2S_OK);
    assert_memory_equal(x, y, 400);
    assert_int_equal(gpu_fill(tu_gpu, b, 0x3f800000u), T2S_OK);
    assert_int_equal(gpu_download(tu_gpu, b, 0, y, N * sizeof *y), T2S_OK);
    for (int i = 0; i < N; i++) assert_true(y[i] == 1.0f);
    gpu_free(tu_gpu, &b);
    free(x);
    free(y);
    tu_assert_no_validation_messages();
}

static void test_dispatch_odd_sizes(void **state)
{
    static const uint32_t sizes[] = {1, 7, 33, 50, 255, 256, 257, 100003};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        uint32_t n = sizes[k];
        gpu_buf b = tu_alloc(n + 64);
        assert_int_equal(gpu_fill(tu_gpu, b, 0xffffffffu), T2S_OK); /* NaN sentinel past the end */
        gpu_seq *s;
        assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
        iota_push pc = {n, 0.5f};
        gpu_cmd_dispatch(s, GPU_OP_fill_iota, &b, 1, &pc, sizeof pc, n, 1, 1);
        assert_int_equal(gpu_seq_run(s), T2S_OK);
        float *y = tu_download(b, n + 64);
        for (uint32_t i = 0; i < n; i++) assert_true(y[i] == 0.5f * (float)i);
        for (uint32_t i = n; i < n + 64; i++) assert_true(y[i] != y[i]); /* untouched */
        free(y);
        gpu_seq_destroy(s);
        gpu_free(tu_gpu, &b);
    }
    tu_assert_no_validation_messages();
}

static void test_barriers_only_on_hazards(void **state)
{
    gpu_buf b = tu_alloc(4096), c = tu_alloc(4096);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    iota_push pc = {1024, 1.0f};
    /* two writes to disjoint ranges: no barrier */
    gpu_buf lo = gpu_view(b, 0, 2048), hi = gpu_view(b, 2048, 2048);
    gpu_cmd_dispatch(s, GPU_OP_fill_iota, &lo, 1, &pc, sizeof pc, 512, 1, 1);
    gpu_cmd_dispatch(s, GPU_OP_fill_iota, &hi, 1, &pc, sizeof pc, 512, 1, 1);
    gpu_cmd_dispatch(s, GPU_OP_fill_iota, &c, 1, &pc, sizeof pc, 1024, 1, 1);
    assert_int_equal(gpu_seq_barrier_count(s), 0);
    /* writing a range written before: one barrier (write after write) */
    gpu_cmd_dispatch(s, GPU_OP_fill_iota, &lo, 1, &pc, sizeof pc, 512, 1, 1);
    assert_int_equal(gpu_seq_barrier_count(s), 1);
    /* copy reads b (written since the barrier) → barrier; then writes c */
    gpu_cmd_copy(s, b, c);
    assert_int_equal(gpu_seq_barrier_count(s), 2);
    assert_int_equal(gpu_seq_dispatch_count(s), 4);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    float *y = tu_download(c, 1024);
    for (int i = 0; i < 512; i++) assert_true(y[i] == (float)i && y[512 + i] == (float)i);
    free(y);
    /* resubmission of the same recording gives the same result */
    assert_int_equal(gpu_fill(tu_gpu, c, 0), T2S_OK);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    y = tu_download(c, 1024);
    for (int i = 0; i < 512; i++) assert_true(y[i] == (float)i);
    free(y);
    gpu_seq_destroy(s);
    gpu_free(tu_gpu, &b);
    gpu_free(tu_gpu, &c);
    tu_assert_no_validation_messages();
}

static void test_large_allocations_get_own_chunk(void **state)
{
    uint64_t reserved = gpu_bytes_reserved(tu_gpu);
    gpu_buf big;
    assert_int_equal(gpu_alloc(tu_gpu, 300ull << 20, &big), T2S_OK); /* larger than a chunk */
    assert_true(gpu_bytes_reserved(tu_gpu) >= reserved + (300ull << 20));
    /* bind only a range that respects maxStorageBufferRange */
    gpu_buf tail = gpu_view(big, (300ull << 20) - 4096, 4096);
    gpu_seq *s;
    assert_int_equal(gpu_seq_create(tu_gpu, &s), T2S_OK);
    iota_push pc = {1024, 2.0f};
    gpu_cmd_dispatch(s, GPU_OP_fill_iota, &tail, 1, &pc, sizeof pc, 1024, 1, 1);
    assert_int_equal(gpu_seq_run(s), T2S_OK);
    float v;
    assert_int_equal(gpu_download(tu_gpu, big, (300ull << 20) - 4, &v, 4), T2S_OK);
    assert_true(v == 2046.0f);
    gpu_seq_destroy(s);
    gpu_free(tu_gpu, &big);
    tu_assert_no_validation_messages();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_alloc_reuse_and_coalesce),
        cmocka_unit_test(test_upload_download_fill),
        cmocka_unit_test(test_dispatch_odd_sizes),
        cmocka_unit_test(test_barriers_only_on_hazards),
        cmocka_unit_test(test_large_allocations_get_own_chunk),
    };
    return tu_exit(tu_run_tests(tests, tu_gpu_setup, tu_gpu_teardown));
}
