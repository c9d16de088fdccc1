/* Stage 1 against hand labels (`text2scene stylize --stages structure`, tiny preset, CLIP off,
 * the demo bedroom): for each target the chosen wall, floor and ceiling have the lightness and hue
 * of that surface in the target, measured on the target's pixels a person marked as that
 * surface, not on the tool's own estimate of it. Pass: the pick's median L* within 15 of the
 * labelled region's, and its hue within 30 degrees (LCh), or both achromatic (C* < 10). The pick
 * is measured as the scoring renders show it (the log's render_lch: the group's pixels, shaded as
 * the renders shade it, against the photograph's lit pixels), and a pick no scoring pose sees on
 * its own texture (swatch_lch); the region on the target's sRGB pixels.
 * Targets: the two shared photographs, labelled by hand in tests/data/structure_labels.json
 * (polygons in fractions of the image; studio_small_02 was not used to tune the search, lebombo
 * was), and four synthetic rooms made here, whose labels are the pixels painted as each surface:
 * a bright plain wall over a dark floor, a dark wood-panelled study, a white-tiled bathroom and a
 * cluttered band (a fireplace, sofas, a bookcase and their shadows in front of an ochre wall lit
 * unevenly: more furniture and shadow than wall in the wall band, as in the photograph that gave
 * near-black walls before). It also checks that every element is scored (no default material:
 * the tiny preset's two poses never see the ceiling, which is then scored against its band).
 * The table it prints is docs/stylize.md's. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/colour.h"
#include "io/image.h"
#include "testutil.h"

static char tmp[512];
static const char *demo = T2S_SOURCE_DIR "/assets/demo/scene.json";
static const char *class_names[3] = { "floor", "wall", "ceiling" };
enum { OTHER = 3 };

typedef struct lch {
    double l, c, h;
} lch;

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, size_t n)
{
    qsort(v, n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The median L* and the chroma and hue of the median a*, b* of the pixels of img (sRGB) where
 * cls[p] == want, as the tool's swatch_lch is measured. */
static lch region_lch(const t2s_image *img, const uint8_t *cls, int want)
{
    const size_t n = (size_t)img->w * img->h;
    double *v[3];
    size_t m = 0;
    for (int k = 0; k < 3; k++) v[k] = malloc(sizeof(double) * n);
    for (size_t p = 0; p < n; p++) {
        if (cls[p] != want) continue;
        float lin[3], lab[3];
        for (int k = 0; k < 3; k++) lin[k] = t2s_srgb_to_linear(img->px[4 * p + k]);
        t2s_linear_to_lab(lin, lab);
        for (int k = 0; k < 3; k++) v[k][m] = lab[k];
        m++;
    }
    if (m == 0) fail_msg("no labelled pixels of %s", class_names[want]);
    double l = median(v[0], m), a = median(v[1], m), b = median(v[2], m);
    for (int k = 0; k < 3; k++) free(v[k]);
    double h = atan2(b, a) * 180.0 / 3.14159265358979323846;
    return (lch){ l, hypot(a, b), h < 0 ? h + 360 : h };
}

static int lch_match(lch t, lch p, double *dh)
{
    double d = fabs(t.h - p.h);
    *dh = d > 180 ? 360 - d : d;
    return fabs(t.l - p.l) <= 15 && ((t.c < 10 && p.c < 10) || *dh <= 30);
}

/* ---- the hand labels ---- */

static int inside(const cJSON *poly, double x, double y)
{
    int in = 0, n = cJSON_GetArraySize(poly);
    for (int i = 0, j = n - 1; i < n; j = i++) {
        const cJSON *a = cJSON_GetArrayItem(poly, i), *b = cJSON_GetArrayItem(poly, j);
        double xa = cJSON_GetArrayItem(a, 0)->valuedouble, ya = cJSON_GetArrayItem(a, 1)->valuedouble;
        double xb = cJSON_GetArrayItem(b, 0)->valuedouble, yb = cJSON_GetArrayItem(b, 1)->valuedouble;
        if ((ya > y) != (yb > y) && x < (xb - xa) * (y - ya) / (yb - ya) + xa) in = !in;
    }
    return in;
}

/* cls from the labels of `name`: every pixel inside one of a surface's polygons is that surface. */
static void label_map(const cJSON *labels, const char *name, const t2s_image *img, uint8_t *cls)
{
    const cJSON *entry = cJSON_GetObjectItem(labels, name);
    if (!entry) fail_msg("structure_labels.json has no '%s'", name);
    memset(cls, OTHER, (size_t)img->w * img->h);
    for (int r = 0; r < 3; r++) {
        const cJSON *polys = cJSON_GetObjectItem(entry, class_names[r]), *poly;
        if (!cJSON_IsArray(polys)) fail_msg("structure_labels.json: %s has no %s polygons", name, class_names[r]);
        cJSON_ArrayForEach(poly, polys)
            for (uint32_t y = 0; y < img->h; y++)
                for (uint32_t x = 0; x < img->w; x++)
                    if (inside(poly, (x + 0.5) / img->w, (y + 0.5) / img->h)) cls[(size_t)y * img->w + x] = (uint8_t)r;
    }
}

/* ---- the synthetic rooms: 384 x 256, as a photograph at eye height frames a room ---- */

enum { W = 384, H = 256 };

static double noise(uint32_t x, uint32_t y, uint32_t k)
{
    uint32_t h = x * 73856093u ^ y * 19349663u ^ k * 83492791u;
    h ^= h >> 13, h *= 0x5bd1e995u, h ^= h >> 15;
    return (h & 0xffff) / 65535.0 - 0.5;
}

static void put(t2s_image *img, uint8_t *cls, uint32_t x, uint32_t y, double r, double g, double b, int c)
{
    const double v[3] = { r, g, b };
    for (int k = 0; k < 3; k++) img->px[4 * ((size_t)y * W + x) + k] = (float)fmin(1.0, fmax(0.0, v[k] / 255.0));
    img->px[4 * ((size_t)y * W + x) + 3] = 1.0f;
    cls[(size_t)y * W + x] = (uint8_t)c;
}

/* planks: a factor per board (boards `len` px long, rows of `row` px, staggered) and fine grain */
static double plank(uint32_t x, uint32_t y, uint32_t row, uint32_t len)
{
    uint32_t r = y / row, i = (x + r * (len / 3)) / len;
    return 0.88 + 0.24 * (noise(i, r, 7) + 0.5) + 0.06 * noise(x, y / 2, 8);
}

typedef enum { BRIGHT_WALL, DARK_STUDY, WHITE_BATHROOM, CLUTTERED } synth;
static const char *synth_names[] = { "bright wall, dark floor", "dark wood-panelled study", "white-tiled bathroom",
                                     "dark furniture before a light wall" };

static void make_synthetic(synth kind, t2s_image *img, uint8_t *cls)
{
    if (t2s_image_alloc(img, W, H, 1) != T2S_OK) fail_msg("image allocation");
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            const double fx = (x + 0.5) / W, fy = (y + 0.5) / H, n = 3.0 * noise(x, y, 1);
            if (fy < 0.18) { /* ceilings: near white */
                const double c[4][3] = { { 244, 242, 236 }, { 226, 220, 208 }, { 246, 246, 244 }, { 232, 220, 196 } };
                put(img, cls, x, y, c[kind][0] + n, c[kind][1] + n, c[kind][2] + n, 2);
            } else if (fy < 0.66) { /* walls */
                if (kind == BRIGHT_WALL) {
                    double f = 0.95 + 0.05 * fx;
                    put(img, cls, x, y, 238 * f + n, 230 * f + n, 212 * f + n, 1);
                } else if (kind == DARK_STUDY) {
                    int frame = x % 64 < 4 || (fy > 0.41 && fy < 0.43);
                    double f = (frame ? 0.62 : 1.0) * (0.9 + 0.2 * (noise(x / 64, 0, 3) + 0.5)) + 0.05 * noise(x, y / 3, 4);
                    put(img, cls, x, y, 92 * f, 60 * f, 38 * f, 1);
                } else if (kind == WHITE_BATHROOM) {
                    if (fx > 0.35 && fx < 0.65 && fy > 0.24 && fy < 0.44) put(img, cls, x, y, 95 + n, 105 + n, 115 + n, OTHER); /* mirror */
                    else if (fx > 0.3 && fx < 0.7 && fy > 0.52) put(img, cls, x, y, 140 + n, 100 + n, 70 + n, OTHER); /* vanity */
                    else if (x % 24 < 2 || y % 24 < 2) put(img, cls, x, y, 190 + n, 192 + n, 194 + n, 1); /* grout */
                    else put(img, cls, x, y, 236 + n, 238 + n, 240 + n, 1);
                } else { /* CLUTTERED: ochre plaster, a lamp at the right, the rest in shade */
                    double f = 0.55 + 0.45 * exp(-(fx - 0.8) * (fx - 0.8) / (2 * 0.18 * 0.18));
                    if (fy > 0.38 && fy < 0.44 && ((fx > 0.03 && fx < 0.38) || (fx > 0.6 && fx < 0.97))) f *= 0.6; /* shadows */
                    if (fx > 0.40 && fx < 0.56) put(img, cls, x, y, 48 + n, 38 + n, 34 + n, OTHER); /* fireplace column */
                    else if (fx < 0.12 && fy > 0.22) put(img, cls, x, y, 40 + 2 * n, 30 + n, 25 + n, OTHER); /* bookcase */
                    else if (fy > 0.44 && ((fx > 0.03 && fx < 0.38) || (fx > 0.6 && fx < 0.97)))
                        put(img, cls, x, y, 70 + n, 24 + n, 26 + n, OTHER); /* sofas */
                    else put(img, cls, x, y, 190 * f + n, 140 * f + n, 60 * f + n, 1);
                }
            } else { /* floors */
                if (kind == BRIGHT_WALL) {
                    double f = plank(x, y, 10, 96);
                    put(img, cls, x, y, 72 * f, 46 * f, 30 * f, 0);
                } else if (kind == DARK_STUDY) {
                    if (fy > 0.8 && fx > 0.2 && fx < 0.8) put(img, cls, x, y, 128 + n, 32 + n, 34 + n, OTHER); /* rug */
                    else {
                        double f = plank(x, y, 10, 96);
                        put(img, cls, x, y, 128 * f, 86 * f, 54 * f, 0);
                    }
                } else if (kind == WHITE_BATHROOM) {
                    if (x % 32 < 2 || y % 16 < 1) put(img, cls, x, y, 110 + n, 110 + n, 114 + n, 0);
                    else put(img, cls, x, y, 150 + n, 150 + n, 154 + n, 0);
                } else {
                    double f = plank(x, y, 10, 96);
                    put(img, cls, x, y, 160 * f, 112 * f, 70 * f, 0);
                }
            }
        }
}

/* ---- a run and its picks ---- */

typedef struct pick {
    char material[96], scored_by[16];
    lch swatch, render;
    int has_render;
} pick;

/* The first structure_choice event of each class in out/log.jsonl. */
static void read_picks(const char *out, pick picks[3])
{
    char path[800], line[8192];
    snprintf(path, sizeof path, "%s/log.jsonl", out);
    FILE *f = fopen(path, "r");
    if (!f) fail_msg("%s: cannot open", path);
    int have[3] = { 0, 0, 0 };
    while (fgets(line, sizeof line, f)) {
        cJSON *e = cJSON_Parse(line);
        const cJSON *ev = cJSON_GetObjectItem(e, "event");
        if (cJSON_IsString(ev) && !strcmp(ev->valuestring, "structure_choice")) {
            const char *cls = cJSON_GetObjectItem(e, "class")->valuestring;
            for (int r = 0; r < 3; r++) {
                if (strcmp(cls, class_names[r]) || have[r]) continue;
                const cJSON *s = cJSON_GetObjectItem(e, "swatch_lch"), *rl = cJSON_GetObjectItem(e, "render_lch");
                if (cJSON_GetArraySize(s) != 3) fail_msg("%s: the %s pick has no swatch_lch", path, cls);
                snprintf(picks[r].material, sizeof picks[r].material, "%s", cJSON_GetObjectItem(e, "material")->valuestring);
                snprintf(picks[r].scored_by, sizeof picks[r].scored_by, "%s", cJSON_GetObjectItem(e, "scored_by")->valuestring);
                picks[r].swatch = (lch){ cJSON_GetArrayItem(s, 0)->valuedouble, cJSON_GetArrayItem(s, 1)->valuedouble,
                                         cJSON_GetArrayItem(s, 2)->valuedouble };
                picks[r].has_render = cJSON_GetArraySize(rl) == 3;
                if (picks[r].has_render)
                    picks[r].render = (lch){ cJSON_GetArrayItem(rl, 0)->valuedouble, cJSON_GetArrayItem(rl, 1)->valuedouble,
                                             cJSON_GetArrayItem(rl, 2)->valuedouble };
                have[r] = 1;
            }
        }
        cJSON_Delete(e);
    }
    fclose(f);
    for (int r = 0; r < 3; r++)
        if (!have[r]) fail_msg("%s: no structure_choice for the %s", path, class_names[r]);
}

/* Run stage 1 on the demo against target (img: its pixels, cls: its labels) and check the picks. */
static int check_target(const char *name, const char *target, const t2s_image *img, const uint8_t *cls)
{
    char out[700], args[2048], err[4096];
    snprintf(out, sizeof out, "%s/run_%s", tmp, name);
    for (char *p = out + strlen(tmp); *p; p++)
        if (*p == ' ' || *p == ',') *p = '_';
    snprintf(args, sizeof args, "stylize %s --target %s --style x --preset tiny --stages structure --out %s", demo, target, out);
    int rc = tu_run_tool(NULL, args, err, sizeof err);
    if (rc != 0) fail_msg("stylize against %s failed (%d): %s", name, rc, err);
    pick picks[3];
    read_picks(out, picks);
    int bad = 0;
    for (int r = 2; r >= 0; r--) {
        lch t = region_lch(img, cls, r);
        double dh;
        const lch p = picks[r].has_render ? picks[r].render : picks[r].swatch;
        int ok = lch_match(t, p, &dh);
        printf("| %s | %s | %.0f / %.0f° (C* %.0f) | %s%s | %.0f / %.0f° (C* %.0f)%s | %s |\n", name, class_names[r], t.l, t.h, t.c,
               picks[r].material, strcmp(picks[r].scored_by, "band") ? "" : " (scored against its band)", p.l, p.h, p.c,
               picks[r].has_render ? "" : " swatch", ok ? "yes" : "**no**");
        if (strstr(picks[r].material, "(default)")) fail_msg("%s: the %s kept the default material", name, class_names[r]);
        bad += !ok;
    }
    return bad;
}

static void test_shared_photographs(void **state)
{
    cJSON *labels = tu_read_json(T2S_SOURCE_DIR "/tests/data", "structure_labels.json");
    static const char *names[] = { "studio_small_02", "lebombo" };
    int bad = 0, ran = 0;
    for (int i = 0; i < 2; i++) {
        char rel[256], path[1024];
        snprintf(rel, sizeof rel, "images/%s/%s.png", names[i], names[i]);
        if (!tu_shared_data(rel, path, sizeof path)) continue;
        t2s_image img;
        if (t2s_image_load(path, &img) != T2S_OK) fail_msg("%s: cannot load", path);
        uint8_t *cls = malloc((size_t)img.w * img.h);
        label_map(labels, names[i], &img, cls);
        bad += check_target(names[i], path, &img, cls);
        ran++;
        free(cls);
        t2s_image_free(&img);
    }
    cJSON_Delete(labels);
    if (!ran) tu_skip_note(1, "the shared photographs are absent");
    if (bad) fail_msg("%d surfaces of the shared photographs miss the labelled L* or hue", bad);
}

static void test_synthetic_rooms(void **state)
{
    int bad = 0;
    for (synth k = BRIGHT_WALL; k <= CLUTTERED; k++) {
        t2s_image img;
        uint8_t *cls = malloc((size_t)W * H);
        make_synthetic(k, &img, cls);
        char path[700];
        snprintf(path, sizeof path, "%s/synthetic_%d.png", tmp, (int)k);
        if (t2s_image_write_png(path, &img, 0) != T2S_OK) fail_msg("%s: cannot write", path);
        bad += check_target(synth_names[k], path, &img, cls);
        free(cls);
        t2s_image_free(&img);
    }
    if (bad) fail_msg("%d surfaces of the synthetic rooms miss the labelled L* or hue", bad);
}

int main(void)
{
    if (!tu_tool()) return tu_exit(0);
    tu_tmpdir(tmp, sizeof tmp);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shared_photographs),
        cmocka_unit_test(test_synthetic_rooms),
    };
    int failed = tu_run_tests(tests, NULL, NULL);
    if (!failed) tu_rmtree(tmp); /* kept for a look when something failed */
    return tu_exit(failed);
}
