#define _POSIX_C_SOURCE 200809L
#include "geom/segbench.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "geom/clean.h"
#include "io/off.h"

static int id_cmp(const void *x, const void *y)
{
    const char *a = *(char *const *)x, *b = *(char *const *)y;
    long ia = strtol(a, NULL, 10), ib = strtol(b, NULL, 10);
    if (ia != ib) return ia < ib ? -1 : 1;
    return strcmp(a, b);
}

static t2s_status run_one(const char *dir, const char *name, const t2s_seg_opts *so, const t2s_oracle_opts *oo,
                          int with_humans, t2s_segbench_row *r)
{
    char offdir[4096], path[4096], segdir[4096], sub[4096];
    memset(r, 0, sizeof *r);
    size_t l = strlen(name) - 4;
    snprintf(r->id, sizeof r->id, "%.*s", (int)(l < 63 ? l : 63), name);
    t2s_path_join(offdir, sizeof offdir, dir, "off");
    t2s_path_join(path, sizeof path, offdir, name);
    t2s_path_join(segdir, sizeof segdir, dir, "seg");
    t2s_path_join(sub, sizeof sub, segdir, r->id);
    t2s_mesh m;
    T2S_TRY(t2s_off_load(path, &m));
    t2s_clean c;
    t2s_status st = t2s_geom_clean(&m, NULL, &c);
    if (st != T2S_OK) { t2s_mesh_free(&m); return st; }
    t2s_seg seg = { 0 };
    uint32_t *lab = malloc(sizeof(uint32_t) * m.nf);
    if (!lab) st = T2S_NOMEM("allocation");
    if (st == T2S_OK) st = t2s_segment(&c.mesh, so, &seg);
    if (st == T2S_OK) {
        r->faces = m.nf;
        r->seconds = seg.seconds;
        t2s_clean_labels_to_input(&c, &m, seg.label, 0, lab);
        st = t2s_seg_score_dir(&m, &c, lab, NULL, sub, oo, &r->s);
    }
    if (st == T2S_OK && with_humans) st = t2s_seg_score_humans(&m, &c, sub, oo, &r->humans);
    free(lab);
    if (seg.label) t2s_seg_free(&seg);
    t2s_clean_free(&c);
    t2s_mesh_free(&m);
    return st;
}

t2s_status t2s_segbench_run(const char *dir, const t2s_seg_opts *so, const t2s_oracle_opts *oo, int with_humans,
                            t2s_segbench_row **rows_out, uint32_t *nrows)
{
    *rows_out = NULL;
    *nrows = 0;
    char offdir[4096];
    t2s_path_join(offdir, sizeof offdir, dir, "off");
    DIR *dp = opendir(offdir);
    if (!dp) return t2s_fail(T2S_E_INPUT, "%s: cannot open the benchmark's mesh folder", offdir);
    char **names = NULL;
    size_t nn = 0, cap = 0;
    struct dirent *de;
    t2s_status st = T2S_OK;
    while ((de = readdir(dp))) {
        size_t l = strlen(de->d_name);
        if (l < 5 || strcmp(de->d_name + l - 4, ".off")) continue;
        if (nn == cap) {
            cap = cap ? 2 * cap : 32;
            char **n2 = realloc(names, sizeof(char *) * cap);
            if (!n2) { st = T2S_NOMEM("allocation"); break; }
            names = n2;
        }
        if (!(names[nn] = strdup(de->d_name))) { st = T2S_NOMEM("allocation"); break; }
        nn++;
    }
    closedir(dp);
    if (st == T2S_OK && !nn) st = t2s_fail(T2S_E_INPUT, "%s: no .off meshes", offdir);
    t2s_segbench_row *rows = NULL;
    if (st == T2S_OK) {
        qsort(names, nn, sizeof(char *), id_cmp);
        rows = calloc(nn, sizeof *rows);
        if (!rows) st = T2S_NOMEM("allocation");
    }
    for (size_t i = 0; st == T2S_OK && i < nn; i++) st = run_one(dir, names[i], so, oo, with_humans, &rows[i]);
    for (size_t i = 0; i < nn; i++) free(names[i]);
    free(names);
    if (st != T2S_OK) { free(rows); return st; }
    *rows_out = rows;
    *nrows = (uint32_t)nn;
    return T2S_OK;
}
