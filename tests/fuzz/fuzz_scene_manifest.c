/* Scene manifest (JSON): t2s_scene_load on scene.json in a folder that also holds small mesh
 * files it can name (cube.obj, cube.off, cube.glb, written once by harness_fixtures.c), so the
 * mesh loading after validation runs too. */
#include <stdlib.h>

#include "harness_fixtures.h"
#include "harness_util.h"
#include "io/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready;
    if (!ready) {
        if (fuzz_write_meshes(fuzz_dir())) abort();
        ready = 1;
    }
    char path[4200];
    fuzz_write("scene.json", data, size, path, sizeof path);
    t2s_scene s;
    t2s_scene_load(path, NULL, &s); /* *s is left empty on failure */
    t2s_scene_free(&s);
    return 0;
}
