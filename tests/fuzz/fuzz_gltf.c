/* glTF 2.0 / GLB: t2s_gltf_load on the input (.glb when it starts with the binary magic,
 * else .gltf), then t2s_gltf_merge as t2s_mesh_load does. */
#include <string.h>

#include "harness_util.h"
#include "io/gltf.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    int glb = size >= 4 && !memcmp(data, "glTF", 4);
    fuzz_write(glb ? "in.glb" : "in.gltf", data, size, path, sizeof path);
    t2s_gltf_scene sc;
    if (t2s_gltf_load(path, &sc) == T2S_OK) {
        t2s_mesh merged;
        if (t2s_gltf_merge(&sc, &merged) == T2S_OK) t2s_mesh_free(&merged);
        t2s_gltf_free(&sc);
    }
    return 0;
}
