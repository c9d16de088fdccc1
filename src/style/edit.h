/* `text2scene edit RUN_DIR ...`: rearrange or restyle a finished stylize run without running it
 * again. Every object carries its own results (parts, base colours, its detail field's mesh), so
 * moving, turning, copying or removing objects needs no training; --restyle retrains only that
 * object's detail stage (new text, the run's settings and seed). The result is a new finished
 * run folder (scene.glb, renders, report.html, checkpoint.t2s, log.jsonl, summary.json) that can
 * be edited again. Semantics and files: docs/edit.md. */
#ifndef T2S_STYLE_EDIT_H
#define T2S_STYLE_EDIT_H

#include "io/scene.h"
#include "style/stylize.h"

typedef enum t2s_edit_op {
    T2S_EDIT_MOVE,      /* id: anchor to xyz */
    T2S_EDIT_ROTATE,    /* id: yaw_deg about the vertical through its anchor */
    T2S_EDIT_REMOVE,    /* id */
    T2S_EDIT_DUPLICATE, /* id copied as new_id with its anchor at xyz */
    T2S_EDIT_RESTYLE    /* id: new text, detail stage retrained */
} t2s_edit_op;

typedef struct t2s_edit {
    t2s_edit_op op;
    char id[128];
    char new_id[128];
    float xyz[3];       /* in the scene file's frame (a "+z" manifest's own axes) */
    float yaw_deg;
    char text[512];
} t2s_edit;

/* "move", "rotate", ... */
const char *t2s_edit_op_name(t2s_edit_op op);
/* One edit as JSON ({"op": "move", "id": "bed", "to": [x, y, z]} ...) and back; the reader
 * checks every field (what names the file for messages). */
struct cJSON *t2s_edit_to_json(const t2s_edit *e);
t2s_status t2s_edit_from_json(const struct cJSON *j, const char *what, t2s_edit *e);
/* "bed" → ok; "" "a/b" ".x" (ids name output files) → a message. */
t2s_status t2s_edit_check_new_id(const char *id);

/* Apply one edit to a scene only (the stylize results are the caller's): unknown ids, ids
 * already taken and a bad new id are errors that change nothing. placement (may be NULL) gets
 * how the object moved (move/rotate/duplicate; the copy's for duplicate). */
struct t2s_placement;
t2s_status t2s_scene_apply_edit(t2s_scene *s, const t2s_edit *e, struct t2s_placement *placement);

/* What edit needs to know of a run before opening the device. */
typedef struct t2s_edit_run_info {
    int clip;           /* the run was made with CLIP */
    int clip_fp16;
} t2s_edit_run_info;
/* The run folder finished (summary.json), has its checkpoint and a start event. */
t2s_status t2s_edit_check_run(const char *run_dir, t2s_edit_run_info *info);

typedef struct t2s_edit_job {
    const char *run_dir;
    const char *out_dir;       /* NULL: <run_dir>-edit<N>, the first that does not exist */
    const t2s_edit *edits;
    uint32_t n_edits;
    int refit_base;            /* run stage 3 (base colours) again on the edited scene */
} t2s_edit_job;

/* out_used receives the folder written. Bad edits and bad runs fail before anything is
 * written; a failure later leaves no output folder. */
t2s_status t2s_edit_run(const t2s_shared *shared, const t2s_edit_job *job, t2s_job_result *result, char *out_used,
                        size_t out_size);

#endif
