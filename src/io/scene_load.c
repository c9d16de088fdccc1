/* Scene loading: the dispatch by file type to the JSON manifest reader (scene_manifest.c) or
 * the labeled glTF reader (scene_gltf.c). See scene.h and docs/scene-format.md. */
#include "io/scene.h"

#include <string.h>

#include "core/fs.h"

t2s_status t2s_scene_load(const char *path, const t2s_scene_opts *opts, t2s_scene *out)
{
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "glb") || !strcmp(ext, "gltf")) return t2s_scene_load_labeled_gltf(path, opts, out);
    if (!strcmp(ext, "json")) return t2s_scene_load_manifest(path, opts, out);
    memset(out, 0, sizeof *out);
    return t2s_fail(T2S_E_INPUT, "%s: not a scene (expected a .json manifest or a labeled .glb/.gltf)", path);
}
