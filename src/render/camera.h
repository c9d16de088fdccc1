/* Cameras for the renders CLIP sees.
 *  - Object views: on a hemisphere around a unit-box-normalised object (radius 2), elevation
 *    uniform in [10, 80] degrees, azimuth Gaussian (sigma pi/4) around the object's front or
 *    uniform, each with a prompt label front/side/back.
 *  - Scene views: n poses (20 by default) inside the room looking inwards, yaw stratified so
 *    together they cover the room; poses that would see mostly one wall are redrawn.
 * All random numbers come from core/rng.h with the caller's key (one per stage and step). */
#ifndef T2S_RENDER_CAMERA_H
#define T2S_RENDER_CAMERA_H

#include <stdint.h>

#include "core/status.h"
#include "render/render.h"

typedef enum t2s_view_label { T2S_VIEW_FRONT = 0, T2S_VIEW_SIDE, T2S_VIEW_BACK, T2S_VIEW_NONE } t2s_view_label;
const char *t2s_view_label_name(t2s_view_label l); /* "front", "side", "back", "" */

typedef struct t2s_camera {
    float eye[3], target[3], up[3];
    float fov_y;            /* radians */
    float azimuth;          /* radians, around +y, relative to +z (object views) / world (scene) */
    float elevation;        /* radians above the horizontal */
    t2s_view_label label;
} t2s_camera;

typedef struct t2s_object_view_opts {
    float radius;           /* default 2 */
    float elev_min, elev_max; /* radians, default 10 and 80 degrees */
    float azim_sigma;       /* radians, default pi/4 */
    int azim_uniform;       /* 1: azimuth uniform in [0, 2 pi) */
    float front[3];         /* world direction a viewer stands in to see the front; default +z */
    float center[3];        /* look-at point, default origin */
    float fov_y;            /* radians, default pi/3 (Text2Mesh) */
} t2s_object_view_opts;
void t2s_object_view_opts_default(t2s_object_view_opts *o);

/* n object views from key. Label: |azimuth - front| <= 45 deg front, >= 135 deg back, else side. */
void t2s_cameras_object(uint64_t key, uint32_t n, const t2s_object_view_opts *o, t2s_camera *out);
/* Evenly spaced azimuths (for `render`): elevation fixed, azimuth = front + 2 pi k / n. */
void t2s_cameras_object_ring(uint32_t n, float elevation, const t2s_object_view_opts *o, t2s_camera *out);

/* n scene views inside the room box [lo, hi] (+y up; the structure's bounds), fov_y radians.
 * Eye height 45-70% of the room height, 15% margin from the walls, pitch -5..-25 degrees; a
 * pose is redrawn (up to 64 times) when its centre ray hits a wall closer than 35% of the
 * room's horizontal diagonal or all five probe rays (centre + frustum corners) end on the same
 * wall, i.e. the view would be mostly one wall. */
t2s_status t2s_cameras_scene(uint64_t key, const float lo[3], const float hi[3], uint32_t n, float fov_y,
                             t2s_camera *out);

/* view (world -> camera) and mvp (world -> clip) column-major, near/far for the projection. */
void t2s_camera_matrices(const t2s_camera *c, float aspect, float near, float far, float view[16], float mvp[16]);
/* A view record with a white background. */
void t2s_render_view_from_camera(const t2s_camera *c, float aspect, float near, float far, t2s_render_view *v);

/* Similarity placing a mesh with bounds [lo, hi] in the unit box centred at the origin
 * (longest side 1): p' = (p - center) * scale. */
void t2s_unit_box_transform(const float lo[3], const float hi[3], float center[3], float *scale);

#endif
