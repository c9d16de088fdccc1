/* The out-of-memory policy (core/status.h) on the scene manifest reader: t2s_scene_load of a
 * manifest with a structure entry (an OBJ) and two objects (an OFF and a glb, one transformed),
 * with its k-th allocation failing, for every k (support/alloc_fail.h says how and what counts as
 * passing). A failed realloc of the manifest's source list once left an entry pointing at
 * source -1 (read as m->srcs[-1]); the sweep keeps it fixed. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc_fail.h"
#include "core/hash.h"
#include "core/status.h"
#include "geom/shapes.h"
#include "io/export.h"
#include "io/scene.h"


static t2s_status scene_manifest(uint64_t *digest)
{
    t2s_scene sc;
    T2S_TRY(t2s_scene_load(ta_path("scene.json"), NULL, &sc));
    uint64_t h = t2s_hash64(0, &sc.n_objects, sizeof sc.n_objects);
    h = t2s_hash64(h, &sc.n_structure, sizeof sc.n_structure);
    for (uint32_t i = 0; i < sc.n_objects; i++) {
        const t2s_mesh *m = &sc.objects[i].mesh;
        h = t2s_hash64(h, sc.objects[i].id, strlen(sc.objects[i].id));
        h = t2s_hash64(h, m->pos, sizeof(float) * 3 * m->nv);
        h = t2s_hash64(h, m->tri, sizeof(uint32_t) * 3 * m->nf);
    }
    *digest = h;
    t2s_scene_free(&sc);
    return T2S_OK;
}

static void test_scene_manifest(void **state)
{
    (void)state;
    ta_sweep("scene manifest", scene_manifest);
}

static int setup(void **state)
{
    (void)state;
    tu_tmpdir(ta_dir, sizeof ta_dir);
    tu_write_text(ta_path("tetra.off"), "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
    tu_write_text(ta_path("room.obj"), "v -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv -1 2 -1\nv 1 2 -1\n"
                                  "g Floor\nf 1 4 3\nf 1 3 2\ng Wall_1\nf 1 2 6\nf 1 6 5\n");
    t2s_mesh box;
    const float lo[3] = {0, 0, 0}, hi[3] = {1, 0.5f, 2};
    if (t2s_shape_box(lo, hi, 2, &box) != T2S_OK) return -1;
    t2s_status s = t2s_export_mesh_glb(ta_path("box.glb"), &box, "box", NULL);
    t2s_mesh_free(&box);
    if (s != T2S_OK) return -1;
    tu_write_text(ta_path("scene.json"),
                  "{\"name\": \"oom\", \"structure\": [{\"mesh\": \"room.obj\", \"node\": \"Floor\", \"class\": \"floor\"},"
                  " {\"mesh\": \"room.obj\", \"node\": \"Wall_*\", \"class\": \"wall\"}],"
                  " \"objects\": [{\"id\": \"a\", \"mesh\": \"tetra.off\", \"class\": \"box\", \"text\": \"a red box\"},"
                  " {\"id\": \"b\", \"mesh\": \"box.glb\", \"class\": \"box\","
                  "  \"transform\": {\"translation\": [2, 0, 0], \"rotation_deg\": [0, 90, 0]}}]}");
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    return tu_rmtree(ta_dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_scene_manifest)};
    return tu_exit(tu_run_tests(tests, setup, teardown));
}
