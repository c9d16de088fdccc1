/* Scene transforms: the manifest's "transform" forms, the up-axis conversion, placing a mesh
 * and its front direction in the world. */
#define _POSIX_C_SOURCE 200809L
#include "io/scene.h"

#include <cglm/cglm.h>
#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <fnmatch.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/fs.h"
#include "core/log.h"
#include "io/gltf.h"
#include "io/obj.h"
#include "io/scene_internal.h"

/* ------------------------------------------------------------------------------------------ */
/* transforms                                                                                  */

/* Read exactly n finite numbers from a JSON array. Returns NULL or a problem description. */
static _Thread_local char read_numbers_buf[128];
const char *scene_read_numbers(const cJSON *a, int n, float *out)
{
    char *buf = read_numbers_buf;
    const size_t bufsize = sizeof read_numbers_buf;
    if (!cJSON_IsArray(a)) {
        snprintf(buf, bufsize, "must be an array of %d numbers", n);
        return buf;
    }
    if (cJSON_GetArraySize(a) != n) {
        snprintf(buf, bufsize, "must have %d numbers, not %d", n, cJSON_GetArraySize(a));
        return buf;
    }
    int i = 0;
    const cJSON *e;
    cJSON_ArrayForEach(e, a) {
        if (!cJSON_IsNumber(e)) {
            snprintf(buf, bufsize, "element %d is not a number", i);
            return buf;
        }
        if (!isfinite(e->valuedouble) || !isfinite((float)e->valuedouble)) {
            snprintf(buf, bufsize, "element %d is not a finite number", i);
            return buf;
        }
        out[i++] = (float)e->valuedouble;
    }
    return NULL;
}

#define TFAIL(...) do { char m_[MSG_MAX]; snprintf(m_, sizeof m_, __VA_ARGS__); \
        return t2s_fail(T2S_E_INPUT, "%s: transform: %s", what, m_); } while (0)

t2s_status t2s_scene_parse_transform(const struct cJSON *json, const char *what, float out[16])
{
    const cJSON *t = json;
    mat4 M;
    glm_mat4_identity(M);
    if (!t || cJSON_IsNull(t)) { memcpy(out, M, sizeof M); return T2S_OK; }
    if (!cJSON_IsObject(t)) TFAIL("must be an object");

    const cJSON *e;
    cJSON_ArrayForEach(e, t) {
        const char *k = e->string;
        if (strcmp(k, "matrix") && strcmp(k, "translation") && strcmp(k, "rotation_deg") &&
            strcmp(k, "rotation_quat") && strcmp(k, "scale"))
            TFAIL("unknown key '%s' (expected matrix, or translation, rotation_deg|rotation_quat, scale)", k);
    }
    const cJSON *jm = cJSON_GetObjectItemCaseSensitive(t, "matrix");
    const cJSON *jt = cJSON_GetObjectItemCaseSensitive(t, "translation");
    const cJSON *jr = cJSON_GetObjectItemCaseSensitive(t, "rotation_deg");
    const cJSON *jq = cJSON_GetObjectItemCaseSensitive(t, "rotation_quat");
    const cJSON *js = cJSON_GetObjectItemCaseSensitive(t, "scale");
    const char *p;
    if (jm) {
        if (jt || jr || jq || js) TFAIL("'matrix' cannot be combined with translation/rotation/scale");
        float v[16];
        if ((p = scene_read_numbers(jm, 16, v))) TFAIL("matrix %s", p);
        memcpy(M, v, sizeof v); /* column-major, as cglm */
        if (fabsf(M[0][3]) > 1e-6f || fabsf(M[1][3]) > 1e-6f || fabsf(M[2][3]) > 1e-6f ||
            fabsf(M[3][3] - 1.0f) > 1e-6f)
            TFAIL("matrix is not affine (its last row must be 0 0 0 1; elements 3, 7, 11, 15 "
                  "in column-major order are %g %g %g %g)", M[0][3], M[1][3], M[2][3], M[3][3]);
        M[0][3] = M[1][3] = M[2][3] = 0.0f;
        M[3][3] = 1.0f;
    } else {
        if (jr && jq) TFAIL("give either rotation_deg or rotation_quat, not both");
        vec3 tr = {0, 0, 0}, sc = {1, 1, 1};
        mat4 R;
        glm_mat4_identity(R);
        if (jt && (p = scene_read_numbers(jt, 3, tr))) TFAIL("translation %s", p);
        if (jr) {
            vec3 deg;
            if ((p = scene_read_numbers(jr, 3, deg))) TFAIL("rotation_deg %s", p);
            /* XYZ Euler: rotate about X first, then Y, then Z (fixed axes): R = Rz·Ry·Rx. */
            mat4 Rx, Ry, Rz;
            glm_rotate_make(Rx, glm_rad(deg[0]), (vec3){1, 0, 0});
            glm_rotate_make(Ry, glm_rad(deg[1]), (vec3){0, 1, 0});
            glm_rotate_make(Rz, glm_rad(deg[2]), (vec3){0, 0, 1});
            glm_mat4_mul(Ry, Rx, R);
            glm_mat4_mul(Rz, R, R);
        }
        if (jq) {
            float q[4];
            if ((p = scene_read_numbers(jq, 4, q))) TFAIL("rotation_quat %s", p);
            double n = sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] + (double)q[3] * q[3]);
            if (!(n > 1e-8)) TFAIL("rotation_quat [x, y, z, w] has zero length");
            if (fabs(n - 1.0) > 1e-3)
                T2S_WARN("%s: transform: rotation_quat has length %.4g; normalised", what, n);
            versor v = {(float)(q[0] / n), (float)(q[1] / n), (float)(q[2] / n), (float)(q[3] / n)};
            glm_quat_mat4(v, R);
        }
        if (js) {
            if (cJSON_IsNumber(js)) {
                if (!isfinite(js->valuedouble) || !isfinite((float)js->valuedouble)) TFAIL("scale is not a finite number");
                sc[0] = sc[1] = sc[2] = (float)js->valuedouble;
            } else if ((p = scene_read_numbers(js, 3, sc))) {
                TFAIL("scale must be a number or an array of 3 numbers (%s)", p);
            }
            for (int k = 0; k < 3; k++)
                if (sc[k] == 0.0f) TFAIL("scale has a zero component");
        }
        /* M = T · R · S */
        mat4 S;
        glm_scale_make(S, sc);
        glm_translate_make(M, tr);
        glm_mat4_mul(M, R, M);
        glm_mat4_mul(M, S, M);
    }
    mat3 L;
    glm_mat4_pick3(M, L);
    float det = glm_mat3_det(L);
    if (!isfinite(det) || fabsf(det) < 1e-12f) TFAIL("matrix is singular (determinant %g)", det);
    for (int i = 0; i < 16; i++)
        if (!isfinite(((float *)M)[i])) TFAIL("result is not finite");
    memcpy(out, M, sizeof M);
    return T2S_OK;
}

/* +z up → +y up: rotate -90° about x: (x, y, z) → (x, z, -y). */
void scene_up_matrix(int up_z, mat4 U)
{
    glm_mat4_identity(U);
    if (up_z) glm_rotate_make(U, glm_rad(-90.0f), (vec3){1, 0, 0});
    /* make it exact (cos(90°) is not 0 in float) */
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) U[c][r] = roundf(U[c][r]);
}

/* Apply an affine matrix to a mesh in place: positions, normals (inverse transpose,
 * renormalised), and reverse the winding when it mirrors so faces keep facing outwards. */
void scene_mesh_apply(t2s_mesh *m, mat4 M)
{
    int identity = 1;
    mat4 I;
    glm_mat4_identity(I);
    for (int i = 0; i < 16; i++) identity &= ((float *)M)[i] == ((float *)I)[i];
    if (identity) return;
    for (uint32_t i = 0; i < m->nv; i++) {
        vec3 p = {m->pos[3 * i], m->pos[3 * i + 1], m->pos[3 * i + 2]}, q;
        glm_mat4_mulv3(M, p, 1.0f, q);
        memcpy(m->pos + 3 * i, q, sizeof q);
    }
    mat3 L, N;
    glm_mat4_pick3(M, L);
    if (m->nrm) {
        glm_mat3_inv(L, N);
        glm_mat3_transpose(N);
        for (uint32_t i = 0; i < m->nv; i++) {
            vec3 n = {m->nrm[3 * i], m->nrm[3 * i + 1], m->nrm[3 * i + 2]}, q;
            glm_mat3_mulv(N, n, q);
            float len = glm_vec3_norm(q);
            if (len > 0) glm_vec3_scale(q, 1.0f / len, q);
            memcpy(m->nrm + 3 * i, q, sizeof q);
        }
    }
    if (glm_mat3_det(L) < 0) {
        for (uint32_t f = 0; f < m->nf; f++) {
            uint32_t t = m->tri[3 * f + 1];
            m->tri[3 * f + 1] = m->tri[3 * f + 2];
            m->tri[3 * f + 2] = t;
        }
    }
}

void scene_front_apply(const float local_front[3], mat4 M, float out[3])
{
    mat3 L;
    glm_mat4_pick3(M, L);
    vec3 f = {local_front[0], local_front[1], local_front[2]}, q;
    glm_mat3_mulv(L, f, q);
    float n = glm_vec3_norm(q);
    if (!(n > 0)) { q[0] = 0; q[1] = 0; q[2] = 1; n = 1; }
    for (int k = 0; k < 3; k++) out[k] = q[k] / n;
}
