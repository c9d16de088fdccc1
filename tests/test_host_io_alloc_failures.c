/* The out-of-memory policy (core/status.h) by test: host entry points (mesh load of OFF, OBJ and
 * glb; cleanup + segmentation; settings from a --config file; the glb export) run with their k-th
 * allocation failing, for every k (support/alloc_fail.h says how and what counts as passing).
 * The scene manifest has its own binary, test_host_io_alloc_failures_scene. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc_fail.h"
#include "core/hash.h"
#include "core/fs.h"
#include "core/status.h"
#include "geom/clean.h"
#include "geom/segment.h"
#include "geom/shapes.h"
#include "io/export.h"
#include "io/mesh.h"
#include "style/settings.h"


static uint64_t mesh_digest(uint64_t h, const t2s_mesh *m)
{
    h = t2s_hash64(h, &m->nv, sizeof m->nv);
    h = t2s_hash64(h, &m->nf, sizeof m->nf);
    h = t2s_hash64(h, m->pos, sizeof(float) * 3 * m->nv);
    h = t2s_hash64(h, m->tri, sizeof(uint32_t) * 3 * m->nf);
    return h;
}

static t2s_status load_mesh(const char *name, uint64_t *digest)
{
    t2s_mesh m;
    T2S_TRY(t2s_mesh_load(ta_path(name), &m));
    *digest = mesh_digest(0, &m);
    t2s_mesh_free(&m);
    return T2S_OK;
}
static t2s_status load_off(uint64_t *digest) { return load_mesh("box.off", digest); }
static t2s_status load_obj(uint64_t *digest) { return load_mesh("box.obj", digest); }
static t2s_status load_glb(uint64_t *digest) { return load_mesh("box.glb", digest); }

static t2s_status segment(uint64_t *digest)
{
    t2s_mesh m;
    T2S_TRY(t2s_mesh_load(ta_path("box.off"), &m));
    t2s_clean c;
    t2s_status s = t2s_geom_clean(&m, NULL, &c);
    if (s == T2S_OK) {
        t2s_seg_opts o;
        t2s_seg_opts_default(&o, T2S_SEG_KATZ);
        o.levels = 2;
        t2s_seg seg = {0};
        s = t2s_segment(&c.mesh, &o, &seg);
        if (s == T2S_OK) *digest = t2s_hash64(t2s_hash64(0, &seg.nseg, 4), seg.label, sizeof(uint32_t) * seg.nf);
        if (seg.label) t2s_seg_free(&seg);
        t2s_clean_free(&c);
    }
    t2s_mesh_free(&m);
    return s;
}

static t2s_status settings(uint64_t *digest)
{
    t2s_settings st;
    T2S_TRY(t2s_settings_preset(&st, "fast"));
    T2S_TRY(t2s_settings_apply_file(&st, ta_path("config.json")));
    char *json = t2s_settings_to_json(&st);
    if (!json) return T2S_NOMEM("t2s_settings_to_json");
    *digest = t2s_hash64(0, json, strlen(json));
    free(json);
    return T2S_OK;
}

static t2s_mesh g_box; /* made in setup, outside the armed runs */

static t2s_status export_glb(uint64_t *digest)
{
    T2S_TRY(t2s_export_mesh_glb(ta_path("export.glb"), &g_box, "box", NULL));
    char *bytes;
    size_t n;
    T2S_TRY(t2s_read_file(ta_path("export.glb"), &bytes, &n));
    *digest = t2s_hash64(0, bytes, n);
    free(bytes);
    return T2S_OK;
}

static void test_mesh_load(void **state)
{
    (void)state;
    ta_sweep("load OFF", load_off);
    ta_sweep("load OBJ", load_obj);
    ta_sweep("load glb", load_glb);
}
static void test_segment(void **state) { (void)state; ta_sweep("segment", segment); }
static void test_settings(void **state) { (void)state; ta_sweep("settings", settings); }
static void test_export(void **state) { (void)state; ta_sweep("export glb", export_glb); }

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(ta_dir, sizeof ta_dir);
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 0.5f, 2};
    if (t2s_shape_box(lo, hi, 3, &g_box) != T2S_OK) return -1;
    /* a handle: a second, smaller box on top, so that the segmentation has parts to find */
    t2s_mesh top;
    const float lo2[3] = {0.3f, 0.5f, 0.8f}, hi2[3] = {0.7f, 1.2f, 1.2f};
    if (t2s_shape_box(lo2, hi2, 2, &top) != T2S_OK || t2s_shape_append(&g_box, &top) != T2S_OK) return -1;
    t2s_mesh_free(&top);
    char text[65536];
    size_t n = 0;
    n += (size_t)snprintf(text + n, sizeof text - n, "OFF\n%u %u 0\n", g_box.nv, g_box.nf);
    for (uint32_t i = 0; i < g_box.nv; i++)
        n += (size_t)snprintf(text + n, sizeof text - n, "%g %g %g\n", g_box.pos[3 * i], g_box.pos[3 * i + 1], g_box.pos[3 * i + 2]);
    for (uint32_t f = 0; f < g_box.nf; f++)
        n += (size_t)snprintf(text + n, sizeof text - n, "3 %u %u %u\n", g_box.tri[3 * f], g_box.tri[3 * f + 1], g_box.tri[3 * f + 2]);
    assert_true(n < sizeof text);
    tu_write_text(ta_path("box.off"), text);
    n = 0;
    for (uint32_t i = 0; i < g_box.nv; i++)
        n += (size_t)snprintf(text + n, sizeof text - n, "v %g %g %g\n", g_box.pos[3 * i], g_box.pos[3 * i + 1], g_box.pos[3 * i + 2]);
    n += (size_t)snprintf(text + n, sizeof text - n, "g body\n");
    for (uint32_t f = 0; f < g_box.nf; f++)
        n += (size_t)snprintf(text + n, sizeof text - n, "f %u %u %u\n", g_box.tri[3 * f] + 1, g_box.tri[3 * f + 1] + 1,
                              g_box.tri[3 * f + 2] + 1);
    assert_true(n < sizeof text);
    tu_write_text(ta_path("box.obj"), text);
    if (t2s_export_mesh_glb(ta_path("box.glb"), &g_box, "box", NULL) != T2S_OK) return -1;
    tu_write_text(ta_path("config.json"), "{\"seed\": 7, \"base\": {\"iterations\": 3, \"lr\": 0.01}, \"output.export\": \"vertex\"}");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    t2s_mesh_free(&g_box);
    return tu_rmtree(ta_dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mesh_load),
        cmocka_unit_test(test_segment),
        cmocka_unit_test(test_settings),
        cmocka_unit_test(test_export),
    };
    return tu_exit(tu_run_tests(tests, setup, teardown));
}
