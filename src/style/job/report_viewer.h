/* The 3D view of report.html: puts the three.js viewer bundle (t2s-viewer.js, built from
 * web/viewer.js by esbuild at build time) and the scene as a classic script (scene.glb.js:
 * the glb's bytes as base64) into <out>/viewer/, because Chromium refuses ES modules and
 * fetch() on file:// pages. The bundle is looked for in $T2S_VIEWER_DIR, else in the folder
 * fixed at build time (<build>/viewer), or in a relocatable build (tools/bundle.sh) in
 * share/text2scene/viewer beside the executable's folder. */
#ifndef T2S_STYLE_JOB_REPORT_VIEWER_H
#define T2S_STYLE_JOB_REPORT_VIEWER_H

#include "core/status.h"

typedef struct t2s_report_viewer {
    int available;        /* 1: <out>/viewer/t2s-viewer.js and scene.glb.js are written */
    char note[512];       /* available == 0: one line for the report saying why */
} t2s_report_viewer;

/* The folder holding t2s-viewer.js: $T2S_VIEWER_DIR when set, else the default above. */
const char *t2s_report_viewer_dir(void);

/* Copy the bundle and write scene.glb.js from <out_dir>/<glb_rel>. A missing bundle is not an
 * error (v->available = 0 and the note says so; stale viewer files are removed); failing to
 * read the glb or to write the files is. */
t2s_status t2s_report_viewer_install(const char *out_dir, const char *glb_rel, t2s_report_viewer *v);

#endif
