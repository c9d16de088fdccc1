/* The plan's calibration: how fast this device and host run two fixed workloads, against the
 * machine the model was fitted on (plan_model.def's T2S_PLAN_CALIB_REF).
 *  - device: a rippled grid of PLAN_GRID² quads rendered from PLAN_VIEWS views at PLAN_SIZE²,
 *    PLAN_REPEATS times (after one untimed call that creates the pipelines): the rasterize +
 *    shade dispatches every training step is made of;
 *  - host: a smaller such grid's Katz–Tal over-segmentation at one level (uncached), what stage 2
 *    runs per object.
 * Cached per device and build in $XDG_CACHE_HOME/text2scene/plan/: the file is keyed by the
 * device's vendor, device and driver ids and name, and the build's shaders (T2S_ALGO_PIPELINES),
 * so another driver or another build measures again.
 *
 * Load: on a CPU device the device is the machine's cores, so its seconds move with whatever else
 * runs there. Every plan measures the share of the CPUs a thread gets now (cpu_share: one spinning
 * thread held on each CPU the process may use, a few times over half a second); the cache holds
 * the calibration as it would be on an idle machine (the median try times the share at
 * calibration), and the plan's times are divided by the share now. So a calibration cached while the machine was busy still carries to a quiet one and
 * back. A GPU's own work does not slow with the CPUs' load: there only the host term is scaled. */
#define _GNU_SOURCE /* sched_getaffinity, pthread_setaffinity_np */
#include <cjson/cJSON.h>
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/algo_versions.h"
#include "core/clock.h"
#include "core/fs.h"
#include "core/hash.h"
#include "geom/segment.h"
#include "render/camera.h"
#include "render/render_simple.h"
#include "style/plan/plan.h"

/* The device workload's dispatches are about the size of a training step's (tens of thousands of
 * faces, views of 128²): a much smaller one is dominated by waking the driver's threads, which a
 * busy machine delays far more than it delays a run. */
#define PLAN_GRID 100
#define PLAN_HOST_GRID 16 /* Katz–Tal's cost grows faster than its faces: a second of it is plenty */
#define PLAN_VIEWS 8
#define PLAN_SIZE 128
#define PLAN_REPEATS 12
#define PLAN_TRIES 5      /* the median try */
#define PLAN_SHARE_MS 100.0
#define PLAN_SHARE_SAMPLES 4
#define PLAN_SHARE_GAP_MS 50.0
#define PLAN_SHARE_MAX_THREADS 256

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

static double median(double *v, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && v[j] < v[j - 1]; j--) {
            double x = v[j];
            v[j] = v[j - 1], v[j - 1] = x;
        }
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double thread_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + ts.tv_nsec / 1e9;
}

typedef struct share_probe {
    double until_ms, cpu_s;
    int cpu; /* the CPU it is held on: a short probe must not wait for the scheduler to spread it */
} share_probe;

static void *spin(void *arg)
{
    share_probe *p = arg;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(p->cpu, &one);
    (void)pthread_setaffinity_np(pthread_self(), sizeof one, &one); /* unpinned, it still measures, only noisier */
    double c0 = thread_cpu_s();
    volatile double x = 1.0;
    while (t2s_now_ms() < p->until_ms)
        for (int i = 0; i < 1000; i++) x = x * 1.0000001 + 1e-9;
    p->cpu_s = thread_cpu_s() - c0;
    return NULL;
}

/* One sample of the share: one thread on each of the n CPUs this process may use spins for
 * PLAN_SHARE_MS, and the CPU time they got is divided by what an idle machine would give them. */
static double share_sample(const int *cpus, long n)
{
    pthread_t th[PLAN_SHARE_MAX_THREADS];
    share_probe probe[PLAN_SHARE_MAX_THREADS];
    double t0 = t2s_now_ms();
    long started = 0;
    for (long i = 0; i < n; i++) {
        probe[i] = (share_probe){.until_ms = t0 + PLAN_SHARE_MS, .cpu = cpus[i]};
        if (pthread_create(&th[i], NULL, spin, &probe[i]) != 0) break;
        started++;
    }
    double cpu = 0;
    for (long i = 0; i < started; i++) pthread_join(th[i], NULL), cpu += probe[i].cpu_s;
    double wall = (t2s_now_ms() - t0) / 1e3;
    if (started == 0 || wall <= 0) return 1.0; /* no threads to measure with: assume an idle machine */
    return cpu / ((double)started * wall);
}

/* The share of the machine's CPUs a run's threads get now, in (0, 1]: the mean of PLAN_SHARE_SAMPLES
 * samples PLAN_SHARE_GAP_MS apart, so that a burst of someone else's work (a compiler starting) is
 * averaged rather than taken for the load. Other work at the same priority takes its fair share
 * (on Linux, per session: autogroups): k busy threads on n CPUs leave n / (n + k). */
static double cpu_share(void)
{
    /* the CPUs this process may run on (a container's or a Slurm job's cpuset, not the machine's) */
    int cpus[PLAN_SHARE_MAX_THREADS];
    long n = 0;
    cpu_set_t allowed;
    if (sched_getaffinity(0, sizeof allowed, &allowed) == 0) {
        for (int c = 0; c < CPU_SETSIZE && n < PLAN_SHARE_MAX_THREADS; c++)
            if (CPU_ISSET(c, &allowed)) cpus[n++] = c;
    }
    if (n == 0) cpus[n++] = 0;
    double sum = 0;
    for (int k = 0; k < PLAN_SHARE_SAMPLES; k++) {
        if (k) nanosleep(&(struct timespec){0, (long)(PLAN_SHARE_GAP_MS * 1e6)}, NULL);
        sum += share_sample(cpus, n);
    }
    double share = sum / PLAN_SHARE_SAMPLES;
    return share > 1.0 ? 1.0 : share < 0.01 ? 0.01 : share;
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
    double dev[PLAN_TRIES], host[PLAN_TRIES];
    for (int t = 0; t < PLAN_TRIES && s == T2S_OK; t++) {
        double t0 = t2s_now_ms();
        for (int r = 0; r < PLAN_REPEATS && s == T2S_OK; r++)
            s = t2s_render_mesh_images(g, &m, &look, views, PLAN_VIEWS, PLAN_SIZE, 1, img, NULL);
        dev[t] = (t2s_now_ms() - t0) / 1e3;
        t2s_seg_opts so;
        t2s_seg_opts_default(&so, T2S_SEG_KATZ);
        so.levels = 1; /* one split: the work per face the stage repeats per level */
        t2s_seg seg;
        t0 = t2s_now_ms();
        if (s == T2S_OK && (s = t2s_segment(&hm, &so, &seg)) == T2S_OK) t2s_seg_free(&seg);
        host[t] = (t2s_now_ms() - t0) / 1e3;
    }
    if (s == T2S_OK) *device_s = median(dev, PLAN_TRIES), *host_s = median(host, PLAN_TRIES);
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

static int read_cached(const char *path, double *device_s, double *host_s, double *share)
{
    char *text;
    size_t n;
    if (!path[0] || t2s_read_file(path, &text, &n) != T2S_OK) { t2s_clear_error(); return 0; }
    cJSON *root = cJSON_Parse(text);
    free(text);
    const cJSON *d = cJSON_GetObjectItemCaseSensitive(root, "device_seconds");
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(root, "host_seconds");
    const cJSON *c = cJSON_GetObjectItemCaseSensitive(root, "cpu_share");
    /* an entry without the share is from before the calibration followed the load: measure again */
    int ok = cJSON_IsNumber(d) && cJSON_IsNumber(h) && cJSON_IsNumber(c) && d->valuedouble > 0 && h->valuedouble > 0 &&
             c->valuedouble > 0 && c->valuedouble <= 1;
    if (ok) *device_s = d->valuedouble, *host_s = h->valuedouble, *share = c->valuedouble;
    cJSON_Delete(root);
    return ok;
}

t2s_status t2s_plan_calibrate(gpu_ctx *g, int force, t2s_plan_calib *out)
{
    memset(out, 0, sizeof *out);
    cache_file(g, out->path, sizeof out->path);
    /* one share probe per process: a batch plans every job at the same moment */
    static double share_now = 0;
    if (share_now <= 0) share_now = cpu_share();
    out->cpu_share = share_now;
    const int cpu_device = strcmp(gpu_get_profile(g)->device_type_name, "cpu") == 0;
    if (!force && read_cached(out->path, &out->device_s, &out->host_s, &out->calib_cpu_share)) {
        out->from_cache = 1;
    } else {
        /* the share just before it is the one measured above */
        T2S_TRY(measure(g, &out->device_s, &out->host_s));
        out->calib_cpu_share = 0.5 * (share_now + cpu_share());
        /* kept as on an idle machine; a GPU's own work does not wait for the CPUs */
        if (cpu_device) out->device_s *= out->calib_cpu_share;
        out->host_s *= out->calib_cpu_share;
        if (out->path[0]) {
            char text[320];
            int n = snprintf(text, sizeof text, "{\"device\": \"calibration of stylize --plan\", \"device_seconds\": %.6f, "
                             "\"host_seconds\": %.6f, \"cpu_share\": %.4f}\n", out->device_s, out->host_s,
                             out->calib_cpu_share);
            /* a cache that cannot be written only means measuring again next time */
            if (t2s_write_file_atomic(out->path, text, (size_t)n) != T2S_OK) t2s_clear_error();
        }
    }
    out->device_ratio = out->device_s / ref_calib[0];
    out->host_ratio = out->host_s / ref_calib[1];
    out->host_load = 1.0 / out->cpu_share;
    out->device_load = cpu_device ? out->host_load : 1.0;
    return T2S_OK;
}
