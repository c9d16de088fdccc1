/* The labeled-glb scene reader: t2s_scene_load_labeled_gltf (node extras t2s_class / t2s_text /
 * t2s_structure, and labels from node names, the option that reaches the most code). */
#include <string.h>

#include "harness_util.h"
#include "io/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[4200];
    int glb = size >= 4 && !memcmp(data, "glTF", 4);
    fuzz_write(glb ? "scene.glb" : "scene.gltf", data, size, path, sizeof path);
    t2s_scene_opts opts = {.label_from_names = 1};
    t2s_scene s;
    t2s_scene_load_labeled_gltf(path, &opts, &s);
    t2s_scene_free(&s);
    return 0;
}
