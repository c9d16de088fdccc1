/* t2s_mesh_load: one mesh from OFF, OBJ or glTF, chosen by file extension. */
#include <stdio.h>
#include <string.h>

#include "core/fs.h"
#include "io/gltf.h"
#include "io/mesh.h"
#include "io/obj.h"
#include "io/off.h"

t2s_status t2s_mesh_load(const char *path, t2s_mesh *out)
{
    memset(out, 0, sizeof *out);
    char ext[16];
    t2s_path_ext(path, ext, sizeof ext);
    t2s_status s;
    if (!strcmp(ext, "off")) {
        s = t2s_off_load(path, out);
    } else if (!strcmp(ext, "obj")) {
        s = t2s_obj_load(path, out);
    } else if (!strcmp(ext, "gltf") || !strcmp(ext, "glb")) {
        t2s_gltf_scene sc;
        s = t2s_gltf_load(path, &sc);
        if (s) return s;
        s = t2s_gltf_merge(&sc, out);
        t2s_gltf_free(&sc);
        if (s) {
            char msg[1024];
            snprintf(msg, sizeof msg, "%s", t2s_last_error());
            return t2s_fail(s, "%s: %s", path, msg);
        }
    } else {
        return t2s_fail(T2S_E_INPUT, "%s: unknown mesh format '.%s' (expected .off, .obj, .gltf or .glb)", path, ext);
    }
    if (s) return s;
    s = t2s_mesh_validate(out, path);
    if (s) t2s_mesh_free(out);
    return s;
}
