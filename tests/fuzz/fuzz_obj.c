/* Wavefront OBJ through t2s_mesh_load (tinyobjloader adapter, then validation). */
#include "harness_util.h"
#include "io/mesh.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    fuzz_write("in.obj", data, size, path, sizeof path);
    t2s_mesh m;
    if (t2s_mesh_load(path, &m) == T2S_OK) t2s_mesh_free(&m);
    return 0;
}
