/* Cameras: object views on the hemisphere (radius, elevation range, azimuth around the front,
 * labels), determinism by key, scene poses inside the room that do not stare at one wall. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "testutil.h"
#include "render/camera.h"
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static void test_object_views(void **state)
{
    t2s_object_view_opts o;
    t2s_object_view_opts_default(&o);
    o.front[0] = 1; o.front[2] = 0; /* front along +x */
    enum { N = 400 };
    static t2s_camera c[N], d[N];
    t2s_cameras_object(t2s_rng_key(1, 2, 3), N, &o, c);
    t2s_cameras_object(t2s_rng_key(1, 2, 3), N, &o, d);
    assert_memory_equal(c, d, sizeof c);
    int counts[3] = {0, 0, 0};
    double mean_dx = 0;
    for (int i = 0; i < N; i++) {
        float r = sqrtf(c[i].eye[0] * c[i].eye[0] + c[i].eye[1] * c[i].eye[1] + c[i].eye[2] * c[i].eye[2]);
        assert_float_equal(r, 2.0f, 1e-4);
        float el = asinf(c[i].eye[1] / r) * 180 / (float)M_PI;
        assert_true(el >= 10 - 1e-3 && el <= 80 + 1e-3);
        counts[c[i].label]++;
        mean_dx += c[i].eye[0] / N;
        float az = atan2f(c[i].eye[0], c[i].eye[2]); /* angle from +z; front is +x = pi/2 */
        float rel = fabsf(fmodf(az - (float)M_PI / 2 + 3 * (float)M_PI, 2 * (float)M_PI) - (float)M_PI);
        assert_int_equal(c[i].label, rel <= M_PI / 4 + 1e-4 ? T2S_VIEW_FRONT : rel >= 3 * M_PI / 4 - 1e-4 ? T2S_VIEW_BACK : T2S_VIEW_SIDE);
    }
    /* Gaussian sigma pi/4: ~68% within +-45 degrees of the front */
    assert_true(counts[T2S_VIEW_FRONT] > N * 55 / 100 && counts[T2S_VIEW_FRONT] < N * 80 / 100);
    assert_true(counts[T2S_VIEW_SIDE] > 0);
    assert_true(mean_dx > 0.5);
    assert_string_equal(t2s_view_label_name(T2S_VIEW_BACK), "back");
}

static void test_scene_views(void **state)
{
    float lo[3] = {-2, 0, -2.5f}, hi[3] = {2, 2.7f, 2.5f};
    t2s_camera c[20];
    assert_int_equal(t2s_cameras_scene(9, lo, hi, 20, 1.0f, c), T2S_OK);
    int sectors[4] = {0, 0, 0, 0};
    for (int i = 0; i < 20; i++) {
        for (int a = 0; a < 3; a++) assert_true(c[i].eye[a] > lo[a] && c[i].eye[a] < hi[a]);
        float dx = c[i].target[0] - c[i].eye[0], dz = c[i].target[2] - c[i].eye[2];
        assert_true(c[i].target[1] < c[i].eye[1]); /* looking slightly down */
        int q = (int)floorf((atan2f(dx, dz) + (float)M_PI) / ((float)M_PI / 2)) & 3;
        sectors[q]++;
    }
    for (int q = 0; q < 4; q++) assert_true(sectors[q] >= 3); /* together they look every way */
    t2s_camera e[20];
    assert_int_equal(t2s_cameras_scene(9, lo, hi, 20, 1.0f, e), T2S_OK);
    assert_memory_equal(c, e, sizeof c);
    float flat[3] = {2, 0, 2.5f};
    assert_int_equal(t2s_cameras_scene(9, lo, flat, 20, 1.0f, e), T2S_E_INPUT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_object_views),
        cmocka_unit_test(test_scene_views),
    };
    return tu_exit(tu_run_tests(tests, NULL, NULL));
}
