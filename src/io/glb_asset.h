/* The asset.extras of a glTF file without loading its geometry (src/io/glb_asset.c). */
#ifndef T2S_IO_GLB_ASSET_H
#define T2S_IO_GLB_ASSET_H

#include "core/status.h"

/* *json: asset.extras as compact JSON (malloc'd), or NULL when the file has none. Errors: the
 * file cannot be read, is not glTF (.glb or .gltf JSON), or has no asset object. */
t2s_status t2s_glb_asset_extras(const char *path, char **json);

#endif
