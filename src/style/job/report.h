/* report.html: one self-contained page per run (images by relative path inside the output
 * directory, loss curves as inline SVG) with an interactive 3D view of the scene (three.js,
 * style/job/report_viewer.h; a one-line note instead when the bundle is not installed),
 * before/after renders, the target, the chosen structure materials, part discovery per
 * object, loss curves and the settings. Works from file:// and from a web server, offline. */
#ifndef T2S_STYLE_JOB_REPORT_H
#define T2S_STYLE_JOB_REPORT_H

#include "core/status.h"
#include "style/job/runlog.h"

/* score: L_struct of the pick; region_loss: its L_region (NAN: not measured); band_scored: no
 * scoring pose saw it, so the score is its colour distance to its band of the target */
typedef struct t2s_report_material {
    char element[64];
    char material[96];
    char image[256];
    float score, region_loss;
    int band_scored;
} t2s_report_material;
typedef struct t2s_report_parts { char object[64]; char image[256]; int rounds; int counts[8]; } t2s_report_parts;
typedef struct t2s_report_stage { char name[32]; double seconds; char detail[128]; } t2s_report_stage;

typedef struct t2s_report {
    char scene_name[128];
    char style[256];
    char device[256];
    char target_image[256];      /* relative to the report */
    const char **before, **after; /* relative paths, n_renders each */
    int n_renders;
    const t2s_report_material *materials;
    int n_materials;
    const t2s_report_parts *parts;
    int n_parts;
    const t2s_report_stage *stages;
    int n_stages;
    const char *settings_json;
    int clip_enabled;
    const char *note;            /* a paragraph under the title (plain text; an edit's summary), or NULL */
    const t2s_runlog *log;       /* loss curves */
    const char *scene_glb;       /* relative to the report: the 3D view's scene; NULL: no 3D view */
} t2s_report;

t2s_status t2s_report_write(const char *path, const t2s_report *r);

#endif
