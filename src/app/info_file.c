/* `text2scene info FILE`: what text2scene wrote into a glb's asset.extras (style/job/provenance.c),
 * with the build, date and host from the summary.json of the run folder the file is in. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/app.h"
#include "app/info_file.h"
#include "core/fs.h"
#include "io/glb_asset.h"

/* The "build" record of <dir of path>/summary.json (or of its parent for objects/<id>.glb), or NULL. */
static cJSON *run_build(const char *path)
{
    char dir[1100], sum[1200];
    t2s_path_dirname(dir, sizeof dir, path);
    for (int up = 0; up < 2; up++) {
        snprintf(sum, sizeof sum, "%s/summary.json", dir);
        char *text;
        size_t n;
        if (t2s_read_file(sum, &text, &n) == T2S_OK) {
            cJSON *root = cJSON_ParseWithLength(text, n);
            free(text);
            cJSON *b = cJSON_DetachItemFromObjectCaseSensitive(root, "build");
            cJSON_Delete(root);
            return b;
        }
        t2s_clear_error();
        char parent[1100];
        t2s_path_dirname(parent, sizeof parent, dir);
        snprintf(dir, sizeof dir, "%s", parent);
    }
    return NULL;
}

int app_info_file(const char *path, int json)
{
    char *extras;
    t2s_status s = t2s_glb_asset_extras(path, &extras);
    if (s != T2S_OK) return app_fail("info", s);
    cJSON *prov = extras ? cJSON_Parse(extras) : NULL;
    free(extras);
    if (!cJSON_GetObjectItemCaseSensitive(prov, "t2s_provenance")) {
        cJSON_Delete(prov);
        fprintf(stderr, "text2scene info: %s: no text2scene provenance in asset.extras (not written by text2scene "
                        "stylize, or by a version before it recorded one)\n", path);
        return EXIT_FAIL;
    }
    cJSON *build = run_build(path);
    if (json) {
        cJSON *root = cJSON_CreateObject();
        cJSON_AddStringToObject(root, "file", path);
        cJSON_AddItemToObject(root, "provenance", prov);
        cJSON_AddItemToObject(root, "build", build ? build : cJSON_CreateNull());
        return app_json_print(root) == T2S_OK ? EXIT_OK : app_fail("info", T2S_E_NOMEM);
    }
    printf("%s\n", path);
    const cJSON *it;
    cJSON_ArrayForEach(it, prov) {
        if (cJSON_IsString(it)) printf("  %-16s %s\n", it->string, it->valuestring);
        else if (cJSON_IsNumber(it)) printf("  %-16s %g\n", it->string, it->valuedouble);
    }
    if (build) {
        cJSON_ArrayForEach(it, build)
            if (cJSON_IsString(it)) printf("  build.%-10s %s\n", it->string, it->valuestring);
    } else {
        printf("  build            (no summary.json next to the file)\n");
    }
    cJSON_Delete(prov);
    cJSON_Delete(build);
    return EXIT_OK;
}
