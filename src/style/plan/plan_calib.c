/* The plan's calibration: how fast this device and host run two fixed workloads, against the
 * machine the model was fitted on (plan_model.def's T2S_PLAN_CALIB_REF).
 *  - device: a rippled grid of PLAN_GRID² quads rendered from PLAN_VIEWS views at PLAN_SIZE²,
 *    PLAN_REPEATS times (after one untimed call that creates the pipelines): the rasterize +
 *    shade dispatches every training step is made of;
 *  - host: a smaller such grid's Katz–Tal over-segmentation at one level (uncached), what stage 2
 *    runs per object.
 * Cached per device and build in $XDG_CACHE_HOME/text2scene/plan/: the file is keyed by the
 * device's vendor, device and driver ids and name, and the build's shaders (T2S_ALGO_PIPELINES),
 * so another driver or another build measures again. Each figure is the best of PLAN_TRIES, the
 * least disturbed by other work on a shared machine. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/algo_versions.h"
#include "core/clock.h"
#include "core/fs.h"
#include "core/hash.h"
#include "geom/segment.h"
#include "render/camera.h"
#include "render/render_simple.h"
#include "style/plan/plan.h"

#define PLAN_GRID 40
#define PLAN_HOST_GRID 16 /* Katz–Tal's cost grows faster than its faces: a second of it is plenty */
#define PLAN_VIEWS 4
#define PLAN_SIZE 96
#define PLAN_REPEATS 8
#define PLAN_TRIES 3

static const double ref_calib[2] = {
#define T2S_PLAN_CALIB_REF(device_s, host_s) device_s, host_s
#include "style/plan/plan_model.def"
#undef T2S_PLAN_CALIB_REF
};

/* A unit square of n×n quads rippled in height (so the segmentation has creases to find). */
static t2s_status ripple_grid(uint32_t n, t2s_mesh *m)
{
    memset(m, 0, sizeof *m);
    m->nv = (n + 1) * (n + 1), m->nf = 2 * n * n;
    m->pos = malloc(sizeof(float) * 3 * m->nv);
    m->tri = malloc(sizeof(uint32_t) * 3 * m->nf);
    if (!m->pos || !m->tri) { t2s_mesh_free(m); return T2S_NOMEM("malloc(calibration grid)"); }
    for (uint32_t j = 0, v = 0; j <= n; j++)
        for (uint32_t i = 0; i <= n; i++, v++) {
            float x = (float)i / n - 0.5f, z = (float)j / n - 0.5f;
            m->pos[3 * v] = x, m->pos[3 * v + 2] = z;
            m->pos[3 * v + 1] = 0.08f * fabsf(sinf(9.0f * x)) + 0.05f * fabsf(sinf(7.0f * z));
        }
    for (uint32_t j = 0, f = 0; j < n; j++)
        for (uint32_t i = 0; i < n; i++, f += 2) {
            uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
            uint32_t *t = m->tri + 3 * f;
            t[0] = a, t[1] = c, t[2] = b, t[3] = b, t[4] = c, t[5] = d;
        }
    return T2S_OK;
}

static t2s_status measure(gpu_ctx *g, double *device_s, double *host_s)
{
    t2s_mesh m, hm;
    T2S_TRY(ripple_grid(PLAN_GRID, &m));
    if (ripple_grid(PLAN_HOST_GRID, &hm) != T2S_OK) { t2s_mesh_free(&m); return T2S_NOMEM("malloc(calibration grid)"); }
    t2s_object_view_opts vo;
    t2s_object_view_opts_default(&vo);
    t2s_camera cams[PLAN_VIEWS];
    t2s_cameras_object_ring(PLAN_VIEWS, 0.5f, &vo, cams);
    t2s_render_view views[PLAN_VIEWS];
    for (int i = 0; i < PLAN_VIEWS; i++) t2s_render_view_from_camera(&cams[i], 1.0f, 0.05f, 20.0f, &views[i]);
    float *img = malloc(sizeof(float) * 3 * PLAN_VIEWS * PLAN_SIZE * PLAN_SIZE);
    t2s_status s = img ? T2S_OK : T2S_NOMEM("malloc(calibration images)");
    const t2s_render_look look = {0};
    if (s == T2S_OK) s = t2s_render_mesh_images(g, &m, &look, views, PLAN_VIEWS, PLAN_SIZE, 1, img, NULL);
    *device_s = *host_s = INFINITY;
    for (int t = 0; t < PLAN_TRIES && s == T2S_OK; t++) {
        double t0 = t2s_now_ms();
        for (int r = 0; r < PLAN_REPEATS && s == T2S_OK; r++)
            s = t2s_render_mesh_images(g, &m, &look, views, PLAN_VIEWS, PLAN_SIZE, 1, img, NULL);
        double dt = (t2s_now_ms() - t0) / 1e3;
        if (dt < *device_s) *device_s = dt;
        t2s_seg_opts so;
        t2s_seg_opts_default(&so, T2S_SEG_KATZ);
        so.levels = 1; /* one split: the work per face the stage repeats per level */
        t2s_seg seg;
        t0 = t2s_now_ms();
        if (s == T2S_OK && (s = t2s_segment(&hm, &so, &seg)) == T2S_OK) t2s_seg_free(&seg);
        dt = (t2s_now_ms() - t0) / 1e3;
        if (dt < *host_s) *host_s = dt;
    }
    free(img);
    t2s_mesh_free(&m);
    t2s_mesh_free(&hm);
    return s;
}

static void cache_file(gpu_ctx *g, char *out, size_t n)
{
    char dir[900];
    out[0] = 0;
    if (!t2s_cache_dir("plan", dir, sizeof dir)) return;
    const gpu_profile *p = gpu_get_profile(g);
    uint64_t key = t2s_cache_key("plan", T2S_ALGO_PIPELINES);
    key = t2s_hash64(key, p->device_name, strlen(p->device_name));
    const int work[] = {PLAN_GRID, PLAN_HOST_GRID, PLAN_VIEWS, PLAN_SIZE, PLAN_REPEATS};
    key = t2s_hash64(key, work, sizeof work);
    snprintf(out, n, "%s/%08x-%08x-%08x-%016llx.json", dir, p->vendor_id, p->device_id, p->driver_version,
             (unsigned long long)key);
}

static int read_cached(const char *path, double *device_s, double *host_s)
{
    char *text;
    size_t n;
    if (!path[0] || t2s_read_file(path, &text, &n) != T2S_OK) { t2s_clear_error(); return 0; }
    cJSON *root = cJSON_Parse(text);
    free(text);
    const cJSON *d = cJSON_GetObjectItemCaseSensitive(root, "device_seconds");
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(root, "host_seconds");
    int ok = cJSON_IsNumber(d) && cJSON_IsNumber(h) && d->valuedouble > 0 && h->valuedouble > 0;
    if (ok) *device_s = d->valuedouble, *host_s = h->valuedouble;
    cJSON_Delete(root);
    return ok;
}

t2s_status t2s_plan_calibrate(gpu_ctx *g, int force, t2s_plan_calib *out)
{
    memset(out, 0, sizeof *out);
    cache_file(g, out->path, sizeof out->path);
    if (!force && read_cached(out->path, &out->device_s, &out->host_s)) {
        out->from_cache = 1;
    } else {
        T2S_TRY(measure(g, &out->device_s, &out->host_s));
        if (out->path[0]) {
            char text[256];
            int n = snprintf(text, sizeof text, "{\"device\": \"calibration of stylize --plan\", \"device_seconds\": %.6f, "
                             "\"host_seconds\": %.6f}\n", out->device_s, out->host_s);
            /* a cache that cannot be written only means measuring again next time */
            if (t2s_write_file_atomic(out->path, text, (size_t)n) != T2S_OK) t2s_clear_error();
        }
    }
    out->device_ratio = out->device_s / ref_calib[0];
    out->host_ratio = out->host_s / ref_calib[1];
    return T2S_OK;
}
