#include "style/job/report.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "core/fs.h"
#include "style/job/report_viewer.h"

typedef struct sbuf { char *p; size_t n, cap; int oom; } sbuf;

static void put(sbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void put(sbuf *b, const char *fmt, ...)
{
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int k = vsnprintf(b->p ? b->p + b->n : NULL, b->p ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (k < 0) { b->oom = 1; return; }
        if (b->p && b->n + (size_t)k < b->cap) { b->n += (size_t)k; return; }
        size_t cap = b->cap ? b->cap * 2 : 65536;
        while (cap < b->n + (size_t)k + 1) cap *= 2;
        char *np = realloc(b->p, cap);
        if (!np) { b->oom = 1; return; }
        b->p = np;
        b->cap = cap;
    }
}

static void put_escaped(sbuf *b, const char *s)
{
    for (; s && *s; s++) {
        switch (*s) {
        case '<': put(b, "&lt;"); break;
        case '>': put(b, "&gt;"); break;
        case '&': put(b, "&amp;"); break;
        case '"': put(b, "&quot;"); break;
        default: put(b, "%c", *s);
        }
    }
}

/* One SVG line plot of a curve, y from its own min..max. */
/* The settings as a two-column table: the JSON is one unbroken line, which a <pre> cannot wrap. */
static void put_settings(sbuf *b, const char *json)
{
    cJSON *root = json ? cJSON_Parse(json) : NULL;
    if (!cJSON_IsObject(root)) {
        put(b, "<pre>");
        put_escaped(b, json ? json : "");
        put(b, "</pre>\n");
        cJSON_Delete(root);
        return;
    }
    put(b, "<table class=\"settings\"><tr><th>setting</th><th>value</th></tr>\n");
    for (const cJSON *it = root->child; it; it = it->next) {
        put(b, "<tr><td>");
        put_escaped(b, it->string ? it->string : "");
        put(b, "</td><td>");
        if (cJSON_IsString(it)) {
            put_escaped(b, it->valuestring);
        } else if (cJSON_IsNumber(it)) {
            const double v = it->valuedouble; /* integers as they are (a seed), floats at float precision:
                                                 0.2, not 0.200000000298023224 */
            if (v == floor(v) && fabs(v) < 9007199254740992.0) put(b, "%.0f", v);
            else put(b, "%.7g", v);
        } else {
            char *value = cJSON_PrintUnformatted(it);
            put_escaped(b, value ? value : "?");
            free(value);
        }
        put(b, "</td></tr>\n");
    }
    put(b, "</table>\n");
    cJSON_Delete(root);
}

static void put_plot(sbuf *b, const t2s_curve *c)
{
    const int w = 420, h = 160, pad = 34;
    float lo = INFINITY, hi = -INFINITY;
    int i0 = c->n ? c->iters[0] : 0, i1 = c->n ? c->iters[c->n - 1] : 1;
    for (int i = 0; i < c->n; i++) {
        if (c->values[i] < lo) lo = c->values[i];
        if (c->values[i] > hi) hi = c->values[i];
    }
    if (!(hi > lo)) { hi = lo + 1e-6f; }
    if (i1 == i0) i1 = i0 + 1;
    put(b, "<figure class=\"plot\"><svg width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\" role=\"img\">", w, h, w, h);
    put(b, "<rect x=\"%d\" y=\"6\" width=\"%d\" height=\"%d\" fill=\"#fafafa\" stroke=\"#ccc\"/>", pad, w - pad - 6, h - pad - 6);
    put(b, "<polyline fill=\"none\" stroke=\"#2a6fb0\" stroke-width=\"1.5\" points=\"");
    for (int i = 0; i < c->n; i++) {
        double x = pad + (double)(c->iters[i] - i0) / (i1 - i0) * (w - pad - 6);
        double y = 6 + (1.0 - (c->values[i] - lo) / (hi - lo)) * (h - pad - 6);
        put(b, "%.1f,%.1f ", x, y);
    }
    put(b, "\"/>");
    put(b, "<text x=\"2\" y=\"14\" font-size=\"10\">%.4g</text><text x=\"2\" y=\"%d\" font-size=\"10\">%.4g</text>", hi,
        h - pad, lo);
    put(b, "<text x=\"%d\" y=\"%d\" font-size=\"10\">%d</text><text x=\"%d\" y=\"%d\" font-size=\"10\" "
           "text-anchor=\"end\">%d</text>",
        pad, h - 14, i0, w - 6, h - 14, i1);
    put(b, "</svg><figcaption>");
    put_escaped(b, c->name);
    put(b, "</figcaption></figure>\n");
}

/* Chromium logs every console level as INFO, so errors are marked for a headless test that
 * reads the log (tests/test_e2e_stylize_viewer.c): console.error, uncaught exceptions, failed
 * script or image loads and unhandled rejections each log one "T2S-ERROR ..." line. Installed
 * first, before any other script. */
static const char error_hook[] =
    "<script>(function(){function rec(m){console.log('T2S-ERROR '+m);}var ce=console.error;"
    "console.error=function(){rec(Array.prototype.map.call(arguments,String).join(' '));return ce.apply(console,arguments);};"
    "addEventListener('error',function(e){var t=e.target;rec(e.message||('failed to load '+(t&&(t.src||t.href)||'a resource')));},true);"
    "addEventListener('unhandledrejection',function(e){rec('unhandled rejection: '+(e.reason&&e.reason.message||e.reason));});"
    "})();</script>\n";

static void put_viewer(sbuf *b, const t2s_report_viewer *v)
{
    put(b, "<h2>3D view</h2>\n");
    if (!v->available) {
        put(b, "<p class=\"note\">");
        put_escaped(b, v->note);
        put(b, "</p>\n");
        return;
    }
    /* web/viewer.js starts every [data-t2s-viewer] element; report.html#before opens in the grey look */
    put(b, "<div class=\"viewer\" id=\"viewer\" data-t2s-viewer data-state=\"loading\"><canvas></canvas>"
           "<div class=\"bar\"><button type=\"button\" disabled>show before (grey)</button> "
           "<span class=\"t2s-status\">loading the scene&hellip;</span></div></div>\n"
           "<script src=\"viewer/scene.glb.js\"></script><script src=\"viewer/t2s-viewer.js\"></script>\n");
}

t2s_status t2s_report_write(const char *path, const t2s_report *r)
{
    t2s_report_viewer viewer = {0};
    if (r->scene_glb) {
        char dir[1024];
        t2s_path_dirname(dir, sizeof dir, path);
        T2S_TRY(t2s_report_viewer_install(dir, r->scene_glb, &viewer));
    }
    sbuf b = {0};
    put(&b, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>text2scene: ");
    put_escaped(&b, r->scene_name);
    put(&b, "</title>\n<style>body{font-family:sans-serif;margin:2em;max-width:1200px}img{max-width:100%%;"
            "border:1px solid #ddd}.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(220px,1fr));gap:10px}"
            "figure{margin:0}figcaption{font-size:12px;color:#555}table{border-collapse:collapse}td,th{border:1px solid "
            "#ccc;padding:3px 8px;font-size:13px}pre{background:#f4f4f4;padding:1em;white-space:pre-wrap;overflow-wrap:anywhere}"
            ".settings td{overflow-wrap:anywhere;font-family:monospace}"
            ".plot{display:inline-block;margin:4px}.viewer canvas{display:block;width:100%%;height:560px;background:#eee;"
            "touch-action:none}.viewer .bar{font-size:13px;color:#555;margin:4px 0}.note{color:#555}</style></head><body>\n");
    put(&b, "%s", error_hook);
    put(&b, "<h1>");
    put_escaped(&b, r->scene_name);
    put(&b, "</h1>\n<p>Style: <b>");
    put_escaped(&b, r->style);
    put(&b, "</b> &middot; device: ");
    put_escaped(&b, r->device);
    put(&b, " &middot; text guidance (CLIP): %s</p>\n", r->clip_enabled ? "on" : "off (colour terms only)");
    if (r->note) {
        put(&b, "<p id=\"note\">");
        put_escaped(&b, r->note);
        put(&b, "</p>\n");
    }

    if (r->scene_glb) put_viewer(&b, &viewer);

    put(&b, "<h2>Target image</h2><img id=\"target\" src=\"");
    put_escaped(&b, r->target_image);
    put(&b, "\" alt=\"target\" style=\"max-width:360px\">\n");

    put(&b, "<h2>Before and after</h2><table><tr><th>before</th><th>after</th></tr>\n");
    for (int i = 0; i < r->n_renders; i++) {
        put(&b, "<tr><td><img src=\"");
        put_escaped(&b, r->before[i]);
        put(&b, "\" alt=\"before %d\"></td><td><img src=\"", i);
        put_escaped(&b, r->after[i]);
        put(&b, "\" alt=\"after %d\"></td></tr>\n", i);
    }
    put(&b, "</table>\n");

    if (r->n_materials) {
        put(&b, "<h2>Structure materials</h2><div class=\"grid\">\n");
        for (int i = 0; i < r->n_materials; i++) {
            const t2s_report_material *m = &r->materials[i];
            put(&b, "<figure><img src=\"");
            put_escaped(&b, m->image);
            put(&b, "\" alt=\"");
            put_escaped(&b, m->material);
            put(&b, "\"><figcaption><b>");
            put_escaped(&b, m->element);
            put(&b, "</b>: ");
            put_escaped(&b, m->material);
            if (m->band_scored) put(&b, " (score %.4f against its band of the target alone: no scoring pose sees it)", m->score);
            else if (isfinite(m->region_loss)) put(&b, " (score %.4f, region %.4f)", m->score, m->region_loss);
            else put(&b, " (score %.4f)", m->score);
            put(&b, "</figcaption></figure>\n");
        }
        put(&b, "</div>\n");
    }
    if (r->n_parts) {
        put(&b, "<h2>Part discovery</h2><div class=\"grid\">\n");
        for (int i = 0; i < r->n_parts; i++) {
            const t2s_report_parts *p = &r->parts[i];
            put(&b, "<figure><img src=\"");
            put_escaped(&b, p->image);
            put(&b, "\" alt=\"parts of ");
            put_escaped(&b, p->object);
            put(&b, "\"><figcaption><b>");
            put_escaped(&b, p->object);
            put(&b, "</b>: segments per round");
            for (int k = 0; k < p->rounds && k < 8; k++) put(&b, "%s%d", k ? " &rarr; " : " ", p->counts[k]);
            put(&b, "</figcaption></figure>\n");
        }
        put(&b, "</div>\n");
    }
    put(&b, "<h2>Stages</h2><table><tr><th>stage</th><th>seconds</th><th></th></tr>\n");
    for (int i = 0; i < r->n_stages; i++) {
        put(&b, "<tr><td>");
        put_escaped(&b, r->stages[i].name);
        put(&b, "</td><td>%.1f</td><td>", r->stages[i].seconds);
        put_escaped(&b, r->stages[i].detail);
        put(&b, "</td></tr>\n");
    }
    put(&b, "</table>\n");
    if (r->log && r->log->n_curves) {
        put(&b, "<h2>Loss curves</h2>\n");
        for (int i = 0; i < r->log->n_curves; i++)
            if (r->log->curves[i].n > 1) put_plot(&b, &r->log->curves[i]);
    }
    put(&b, "<h2>Settings</h2>\n");
    put_settings(&b, r->settings_json);
    /* After load, record on <body> how many images decoded: lets a headless browser check the
     * page (tests/test_e2e_stylize.c) without a screenshot diff. */
    put(&b, "<script>window.addEventListener('load',function(){var i=Array.prototype.slice.call(document.images);"
            "document.body.setAttribute('data-images-loaded',i.filter(function(x){return x.complete&&x.naturalWidth>0;})"
            ".length+'/'+i.length);});</script>\n</body></html>\n");
    if (b.oom) { free(b.p); return t2s_fail(T2S_E_RUNTIME, "%s: out of memory", path); }
    t2s_status s = t2s_write_file_atomic(path, b.p, b.n);
    free(b.p);
    return s;
}
