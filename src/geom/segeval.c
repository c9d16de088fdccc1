#define _POSIX_C_SOURCE 200809L
#include "geom/segeval.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"

typedef struct pairk { uint64_t key; double w; } pairk;
static int pairk_cmp(const void *x, const void *y)
{
    const pairk *p = x, *q = y;
    return p->key < q->key ? -1 : p->key > q->key;
}
static int u32_cmp(const void *x, const void *y)
{
    uint32_t a = *(const uint32_t *)x, b = *(const uint32_t *)y;
    return a < b ? -1 : a > b;
}

/* sum over groups of (group weight)^2 for a key array */
static double sum_sq(pairk *k, uint32_t n)
{
    qsort(k, n, sizeof(pairk), pairk_cmp);
    double s = 0, g = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (i && k[i].key != k[i - 1].key) { s += g * g; g = 0; }
        g += k[i].w;
    }
    return s + g * g;
}

t2s_status t2s_rand_index_error(const uint32_t *a, const uint32_t *b, uint32_t n, const double *w, double *err)
{
    if (n < 2) { *err = 0; return T2S_OK; }
    pairk *k = malloc(sizeof(pairk) * n);
    if (!k) return t2s_fail(T2S_E_RUNTIME, "rand index: out of memory");
    double W = 0, W2 = 0;
    for (uint32_t i = 0; i < n; i++) { double wi = w ? w[i] : 1.0; W += wi; W2 += wi * wi; }
    for (uint32_t i = 0; i < n; i++) k[i] = (pairk){ a[i], w ? w[i] : 1.0 };
    double sa = sum_sq(k, n);
    for (uint32_t i = 0; i < n; i++) k[i] = (pairk){ b[i], w ? w[i] : 1.0 };
    double sb = sum_sq(k, n);
    for (uint32_t i = 0; i < n; i++) k[i] = (pairk){ (uint64_t)a[i] << 32 | b[i], w ? w[i] : 1.0 };
    double sab = sum_sq(k, n);
    free(k);
    /* pairs i<j: same-in-a = (sa - W2)/2 etc.; disagreements = same in exactly one */
    double pairs = (W * W - W2) / 2;
    double same_a = (sa - W2) / 2, same_b = (sb - W2) / 2, same_ab = (sab - W2) / 2;
    double disagree = same_a + same_b - 2 * same_ab;
    *err = pairs > 0 ? disagree / pairs : 0;
    return T2S_OK;
}

t2s_status t2s_read_labels(const char *path, uint32_t n, uint32_t **labels)
{
    char *data = NULL;
    size_t size = 0;
    T2S_TRY(t2s_read_file(path, &data, &size));
    uint32_t *l = malloc(sizeof(uint32_t) * (n ? n : 1));
    if (!l) { free(data); return T2S_NOMEM("allocation"); }
    char *p = data;
    uint32_t i = 0;
    int line = 1;
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') { if (*p == '\n') line++; p++; }
        if (!*p) break;
        char *end;
        errno = 0;
        long long v = strtoll(p, &end, 10);
        if (end == p || v < 0 || v > 0xfffffffell || errno) {
            free(l); free(data);
            return t2s_fail(T2S_E_INPUT, "%s:%d: expected a non-negative segment id", path, line);
        }
        if (i == n) {
            free(l); free(data);
            return t2s_fail(T2S_E_INPUT, "%s:%d: more than %u labels (the mesh has %u faces)", path, line, n, n);
        }
        l[i++] = (uint32_t)v;
        p = end;
    }
    free(data);
    if (i != n) {
        free(l);
        return t2s_fail(T2S_E_INPUT, "%s: %u labels but the mesh has %u faces", path, i, n);
    }
    *labels = l;
    return T2S_OK;
}

t2s_status t2s_write_labels(const char *path, const uint32_t *labels, uint32_t n)
{
    char *buf = malloc((size_t)n * 11 + 1);
    if (!buf) return T2S_NOMEM("allocation");
    size_t k = 0;
    for (uint32_t i = 0; i < n; i++) k += (size_t)sprintf(buf + k, "%u\n", labels[i]);
    t2s_status st = t2s_write_file_atomic(path, buf, k);
    free(buf);
    return st;
}

static int str_cmp(const void *x, const void *y) { return strcmp(*(char *const *)x, *(char *const *)y); }

void t2s_seg_list_free(char **names, size_t count)
{
    for (size_t i = 0; i < count; i++) free(names[i]);
    free(names);
}

t2s_status t2s_seg_list_dir(const char *dir, char ***names_out, size_t *count)
{
    *names_out = NULL;
    *count = 0;
    DIR *dp = opendir(dir);
    if (!dp) return t2s_fail(T2S_E_INPUT, "%s: cannot open the human segmentation folder", dir);
    char **names = NULL;
    size_t nn = 0, cap = 0;
    struct dirent *de;
    while ((de = readdir(dp))) {
        size_t l = strlen(de->d_name);
        if (l < 5 || strcmp(de->d_name + l - 4, ".seg")) continue;
        if (nn == cap) {
            cap = cap ? 2 * cap : 16;
            char **nn2 = realloc(names, sizeof(char *) * cap);
            if (!nn2) { closedir(dp); t2s_seg_list_free(names, nn); return T2S_NOMEM("allocation"); }
            names = nn2;
        }
        if (!(names[nn] = strdup(de->d_name))) {
            closedir(dp); t2s_seg_list_free(names, nn);
            return T2S_NOMEM("allocation");
        }
        nn++;
    }
    closedir(dp);
    if (!nn) { free(names); return t2s_fail(T2S_E_INPUT, "%s: no .seg files", dir); }
    qsort(names, nn, sizeof(char *), str_cmp);
    *names_out = names;
    *count = nn;
    return T2S_OK;
}

t2s_status t2s_segeval_dir(const uint32_t *labels, uint32_t n, const double *w, const char *dir,
                           t2s_segeval_result *out)
{
    memset(out, 0, sizeof *out);
    char **names;
    size_t nn;
    T2S_TRY(t2s_seg_list_dir(dir, &names, &nn));
    t2s_status st = T2S_OK;
    double sum = 0;
    out->min_error = 1e300;
    for (size_t i = 0; i < nn && st == T2S_OK; i++) {
        char path[4096];
        t2s_path_join(path, sizeof path, dir, names[i]);
        uint32_t *h = NULL;
        double e;
        if ((st = t2s_read_labels(path, n, &h)) == T2S_OK && (st = t2s_rand_index_error(labels, h, n, w, &e)) == T2S_OK) {
            sum += e;
            if (e < out->min_error) out->min_error = e;
            if (e > out->max_error) out->max_error = e;
            out->n_human++;
        }
        free(h);
    }
    t2s_seg_list_free(names, nn);
    if (st != T2S_OK) return st;
    out->mean_error = sum / out->n_human;
    return T2S_OK;
}

static uint32_t count_labels(const uint32_t *labels, uint32_t n, int *ok)
{
    uint32_t *copy = malloc(sizeof(uint32_t) * (n ? n : 1)), c = 0;
    *ok = copy != NULL;
    if (!copy) return 0;
    memcpy(copy, labels, sizeof(uint32_t) * n);
    qsort(copy, n, sizeof(uint32_t), u32_cmp);
    for (uint32_t i = 0; i < n; i++) if (!i || copy[i] != copy[i - 1]) c++;
    free(copy);
    return c;
}

/* Adds the scores of labels against human h to out (sums; the caller divides). */
static t2s_status score_one(const t2s_mesh *in, const t2s_clean *cl, const uint32_t *labels, const double *w,
                            const uint32_t *h, const t2s_oracle_opts *o, t2s_seg_scores *out)
{
    const uint32_t n = in->nf;
    uint32_t np = 0;
    double e, asa, br, rec;
    T2S_TRY(t2s_rand_index_error(labels, h, n, w, &e));
    T2S_TRY(t2s_seg_asa(labels, h, n, w, &asa));
    T2S_TRY(t2s_seg_boundary_recall(cl, labels, h, &br));
    T2S_TRY(t2s_oracle_merge(in, cl, labels, h, o, NULL, &np, &rec));
    out->rand_error += e;
    if (e < out->rand_min) out->rand_min = e;
    if (e > out->rand_max) out->rand_max = e;
    out->asa += asa;
    out->boundary_recall += br;
    out->oracle_recovery += rec;
    out->oracle_parts += np;
    out->n_human++;
    return T2S_OK;
}

static void scores_mean(t2s_seg_scores *out)
{
    double k = out->n_human ? out->n_human : 1;
    out->rand_error /= k; out->asa /= k; out->boundary_recall /= k; out->oracle_recovery /= k; out->oracle_parts /= k;
}

/* every human labelling of dir, read for n faces */
static t2s_status read_humans(const char *dir, uint32_t n, uint32_t ***humans, size_t *count)
{
    char **names;
    size_t nn;
    *humans = NULL;
    *count = 0;
    T2S_TRY(t2s_seg_list_dir(dir, &names, &nn));
    uint32_t **h = calloc(nn, sizeof(uint32_t *));
    t2s_status st = h ? T2S_OK : T2S_NOMEM("allocation");
    for (size_t i = 0; i < nn && st == T2S_OK; i++) {
        char path[4096];
        t2s_path_join(path, sizeof path, dir, names[i]);
        st = t2s_read_labels(path, n, &h[i]);
    }
    t2s_seg_list_free(names, nn);
    if (st != T2S_OK) {
        for (size_t i = 0; h && i < nn; i++) free(h[i]);
        free(h);
        return st;
    }
    *humans = h;
    *count = nn;
    return T2S_OK;
}

static void free_humans(uint32_t **h, size_t count)
{
    for (size_t i = 0; i < count; i++) free(h[i]);
    free(h);
}

t2s_status t2s_seg_score_dir(const t2s_mesh *in, const t2s_clean *cl, const uint32_t *labels, const double *w,
                             const char *dir, const t2s_oracle_opts *o, t2s_seg_scores *out)
{
    memset(out, 0, sizeof *out);
    int ok;
    out->segments = count_labels(labels, in->nf, &ok);
    if (!ok) return T2S_NOMEM("allocation");
    uint32_t **h;
    size_t nh;
    T2S_TRY(read_humans(dir, in->nf, &h, &nh));
    t2s_status st = T2S_OK;
    out->rand_min = 1e300;
    for (size_t i = 0; i < nh && st == T2S_OK; i++) st = score_one(in, cl, labels, w, h[i], o, out);
    free_humans(h, nh);
    scores_mean(out);
    return st;
}

t2s_status t2s_seg_score_humans(const t2s_mesh *in, const t2s_clean *cl, const char *dir, const t2s_oracle_opts *o,
                                t2s_seg_scores *out)
{
    memset(out, 0, sizeof *out);
    uint32_t **h;
    size_t nh;
    T2S_TRY(read_humans(dir, in->nf, &h, &nh));
    if (nh < 2) { free_humans(h, nh); return t2s_fail(T2S_E_INPUT, "%s: fewer than two human segmentations", dir); }
    t2s_status st = T2S_OK;
    double segs = 0;
    out->rand_min = 1e300;
    for (size_t i = 0; i < nh && st == T2S_OK; i++) {
        int ok;
        segs += count_labels(h[i], in->nf, &ok);
        if (!ok) st = T2S_NOMEM("allocation");
        for (size_t j = 0; j < nh && st == T2S_OK; j++)
            if (j != i) st = score_one(in, cl, h[i], NULL, h[j], o, out);
    }
    free_humans(h, nh);
    scores_mean(out);
    out->segments = (uint32_t)(segs / nh + 0.5);
    return st;
}
