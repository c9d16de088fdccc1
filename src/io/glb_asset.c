/* asset.extras of a glTF file (.glb or .gltf), read without loading the geometry: what `info FILE`
 * and `eval` show of a scene's provenance. */
#include <cjson/cJSON.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/fs.h"
#include "io/glb_asset.h"

static uint32_t le32(const unsigned char *p) { return p[0] | p[1] << 8 | p[2] << 16 | (uint32_t)p[3] << 24; }

t2s_status t2s_glb_asset_extras(const char *path, char **json)
{
    *json = NULL;
    char *data;
    size_t n;
    T2S_TRY(t2s_read_file(path, &data, &n));
    cJSON *root = NULL;
    const unsigned char *u = (const unsigned char *)data;
    if (n >= 12 && !memcmp(data, "glTF", 4)) {
        uint32_t len = n >= 20 ? le32(u + 12) : 0;
        if (n < 20 || le32(u + 16) != 0x4E4F534Au || len > n - 20) {
            free(data);
            return t2s_fail(T2S_E_INPUT, "%s: truncated or malformed glb (no JSON chunk)", path);
        }
        root = cJSON_ParseWithLength(data + 20, len);
    } else {
        root = cJSON_ParseWithLength(data, n);
    }
    free(data);
    if (!root) return t2s_fail(T2S_E_INPUT, "%s: not a glTF file (its JSON does not parse)", path);
    const cJSON *asset = cJSON_GetObjectItemCaseSensitive(root, "asset");
    if (!cJSON_IsObject(asset)) {
        cJSON_Delete(root);
        return t2s_fail(T2S_E_INPUT, "%s: not a glTF file (no asset object)", path);
    }
    const cJSON *ex = cJSON_GetObjectItemCaseSensitive(asset, "extras");
    if (ex && !(*json = cJSON_PrintUnformatted(ex))) {
        cJSON_Delete(root);
        return T2S_NOMEM("cJSON_PrintUnformatted");
    }
    cJSON_Delete(root);
    return T2S_OK;
}
