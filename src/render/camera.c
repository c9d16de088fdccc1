/* Object and scene camera poses (see camera.h). */
#include <cglm/cglm.h>
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "render/camera.h"

#define PI_F 3.14159265358979f

const char *t2s_view_label_name(t2s_view_label l)
{
    switch (l) {
    case T2S_VIEW_FRONT: return "front";
    case T2S_VIEW_SIDE: return "side";
    case T2S_VIEW_BACK: return "back";
    default: return "";
    }
}

void t2s_object_view_opts_default(t2s_object_view_opts *o)
{
    memset(o, 0, sizeof *o);
    o->radius = 2.0f;
    o->elev_min = 10.0f * PI_F / 180.0f;
    o->elev_max = 80.0f * PI_F / 180.0f;
    o->azim_sigma = PI_F / 4.0f;
    o->front[2] = 1.0f;
    o->fov_y = PI_F / 3.0f;
}

static float wrap_pi(float a)
{
    a = fmodf(a + PI_F, 2.0f * PI_F);
    if (a < 0) a += 2.0f * PI_F;
    return a - PI_F;
}

static void place_object_camera(const t2s_object_view_opts *o, float az, float el, float front_az, t2s_camera *c)
{
    memset(c, 0, sizeof *c);
    c->azimuth = az;
    c->elevation = el;
    c->fov_y = o->fov_y;
    c->eye[0] = o->center[0] + o->radius * cosf(el) * sinf(az);
    c->eye[1] = o->center[1] + o->radius * sinf(el);
    c->eye[2] = o->center[2] + o->radius * cosf(el) * cosf(az);
    memcpy(c->target, o->center, sizeof c->target);
    c->up[1] = 1.0f;
    float d = fabsf(wrap_pi(az - front_az));
    c->label = d <= PI_F / 4 ? T2S_VIEW_FRONT : d >= 3 * PI_F / 4 ? T2S_VIEW_BACK : T2S_VIEW_SIDE;
}

void t2s_cameras_object(uint64_t key, uint32_t n, const t2s_object_view_opts *o, t2s_camera *out)
{
    float front_az = atan2f(o->front[0], o->front[2]);
    for (uint32_t i = 0; i < n; i++) {
        /* one generator per view index: view i is the same whatever n is */
        t2s_rng r;
        t2s_rng_init(&r, t2s_rng_key(key, 0x43414d, i));
        float el = o->elev_min + (o->elev_max - o->elev_min) * t2s_rng_uniform(&r);
        float az = o->azim_uniform ? 2.0f * PI_F * t2s_rng_uniform(&r) : front_az + o->azim_sigma * t2s_rng_normal(&r);
        place_object_camera(o, wrap_pi(az), el, front_az, &out[i]);
    }
}

void t2s_cameras_object_ring(uint32_t n, float elevation, const t2s_object_view_opts *o, t2s_camera *out)
{
    float front_az = atan2f(o->front[0], o->front[2]);
    for (uint32_t i = 0; i < n; i++)
        place_object_camera(o, wrap_pi(front_az + 2.0f * PI_F * i / n), elevation, front_az, &out[i]);
}

/* Exit of a ray from inside the box: distance and face id (0..5: -x,+x,-y,+y,-z,+z). */
static float box_exit(const float lo[3], const float hi[3], const float o[3], const float d[3], int *face)
{
    float best = INFINITY;
    *face = -1;
    for (int a = 0; a < 3; a++) {
        if (fabsf(d[a]) < 1e-9f) continue;
        float t = d[a] > 0 ? (hi[a] - o[a]) / d[a] : (lo[a] - o[a]) / d[a];
        if (t >= 0 && t < best) { best = t; *face = 2 * a + (d[a] > 0); }
    }
    return best;
}

/* 1 when the pose sees mostly one wall (see camera.h). */
static int mostly_one_wall(const float lo[3], const float hi[3], const t2s_camera *c)
{
    vec3 fwd, right, up;
    glm_vec3_sub((float *)c->target, (float *)c->eye, fwd);
    glm_vec3_normalize(fwd);
    glm_vec3_cross(fwd, (vec3){0, 1, 0}, right);
    glm_vec3_normalize(right);
    glm_vec3_cross(right, fwd, up);
    float ty = tanf(c->fov_y * 0.5f), tx = ty; /* square images */
    float diag = sqrtf((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    int faces[5];
    for (int k = 0; k < 5; k++) {
        float sx = k == 0 ? 0 : (k & 1 ? -tx : tx), sy = k == 0 ? 0 : (k < 3 ? -ty : ty);
        float d[3];
        for (int a = 0; a < 3; a++) d[a] = fwd[a] + sx * right[a] + sy * up[a];
        float t = box_exit(lo, hi, c->eye, d, &faces[k]);
        if (k == 0 && t * sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) < 0.35f * diag) return 1;
    }
    for (int k = 1; k < 5; k++)
        if (faces[k] != faces[0]) return 0;
    return 1;
}

t2s_status t2s_cameras_scene(uint64_t key, const float lo[3], const float hi[3], uint32_t n, float fov_y,
                             t2s_camera *out)
{
    for (int a = 0; a < 3; a++)
        if (!(hi[a] - lo[a] > 1e-3f))
            return t2s_fail(T2S_E_INPUT, "scene cameras: the room bounds are empty or flat along axis %d", a);
    float room_h = hi[1] - lo[1];
    for (uint32_t i = 0; i < n; i++) {
        t2s_camera best;
        int found = 0;
        for (uint32_t attempt = 0; attempt < 64 && !found; attempt++) {
            t2s_rng r;
            t2s_rng_init(&r, t2s_rng_key(key, 0x5343454e + (uint64_t)attempt * 0x10000, i));
            /* stratified yaw: pose i looks into sector i of n, so the set covers the room */
            float yaw = 2.0f * PI_F * (i + t2s_rng_uniform(&r)) / n;
            float pitch = -(5.0f + 20.0f * t2s_rng_uniform(&r)) * PI_F / 180.0f;
            float dir[3] = {sinf(yaw) * cosf(pitch), sinf(pitch), cosf(yaw) * cosf(pitch)};
            t2s_camera c;
            memset(&c, 0, sizeof c);
            /* stand on the side opposite to the look direction, so the view spans the room */
            for (int a = 0; a < 3; a += 2) {
                float m = 0.15f * (hi[a] - lo[a]);
                float mid = 0.5f * (lo[a] + hi[a]), half = 0.5f * (hi[a] - lo[a]) - m;
                float u = 2.0f * t2s_rng_uniform(&r) - 1.0f;
                float p = mid - 0.5f * half * dir[a] / (fabsf(dir[0]) + fabsf(dir[2]) + 1e-6f) + 0.5f * half * u;
                c.eye[a] = fminf(fmaxf(p, lo[a] + m), hi[a] - m);
            }
            c.eye[1] = lo[1] + room_h * (0.45f + 0.25f * t2s_rng_uniform(&r));
            for (int a = 0; a < 3; a++) c.target[a] = c.eye[a] + dir[a];
            c.up[1] = 1.0f;
            c.fov_y = fov_y;
            c.azimuth = yaw;
            c.elevation = pitch;
            c.label = T2S_VIEW_NONE;
            if (attempt == 0) best = c;
            if (!mostly_one_wall(lo, hi, &c)) { best = c; found = 1; }
        }
        out[i] = best; /* every draw failed (a corridor-like room): keep the first */
    }
    return T2S_OK;
}

void t2s_camera_matrices(const t2s_camera *c, float aspect, float near, float far, float view[16], float mvp[16])
{
    mat4 V, P, PV;
    glm_lookat((float *)c->eye, (float *)c->target, (float *)c->up, V);
    glm_perspective(c->fov_y, aspect, near, far, P);
    glm_mat4_mul(P, V, PV);
    memcpy(view, V, 64);
    memcpy(mvp, PV, 64);
}

void t2s_render_view_from_camera(const t2s_camera *c, float aspect, float near, float far, t2s_render_view *v)
{
    memset(v, 0, sizeof *v);
    t2s_camera_matrices(c, aspect, near, far, v->view, v->mvp);
    t2s_render_view_bg_solid(v, 1, 1, 1);
}

void t2s_unit_box_transform(const float lo[3], const float hi[3], float center[3], float *scale)
{
    float ext = 0;
    for (int a = 0; a < 3; a++) {
        center[a] = 0.5f * (lo[a] + hi[a]);
        if (hi[a] - lo[a] > ext) ext = hi[a] - lo[a];
    }
    *scale = ext > 0 ? 1.0f / ext : 1.0f;
}
