#define _POSIX_C_SOURCE 200809L
#include "style/job/report_viewer.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/fs.h"
#include "io/base64.h"

const char *t2s_report_viewer_dir(void)
{
    const char *e = getenv("T2S_VIEWER_DIR");
    if (e && *e) return e;
#ifdef T2S_VIEWER_BUILD_DIR
    return T2S_VIEWER_BUILD_DIR; /* the build's viewer/ folder (web/CMakeLists.txt) */
#else
    /* a relocatable build: the bundle's share/text2scene/viewer (tools/bundle.sh), or nothing
     * when the build made no viewer */
    static char dir[4200];
    snprintf(dir, sizeof dir, "%s/viewer", t2s_data_dir());
    return dir;
#endif
}

static void remove_stale(const char *out_dir)
{
    char p[1200];
    snprintf(p, sizeof p, "%s/viewer/scene.glb.js", out_dir);
    unlink(p);
    snprintf(p, sizeof p, "%s/viewer/t2s-viewer.js", out_dir);
    unlink(p);
}

t2s_status t2s_report_viewer_install(const char *out_dir, const char *glb_rel, t2s_report_viewer *v)
{
    memset(v, 0, sizeof *v);
    const char *dir = t2s_report_viewer_dir();
    char src[4300], dst[1200];
    struct stat st;
    snprintf(src, sizeof src, "%s/t2s-viewer.js", dir);
    if (!*dir || stat(src, &st) != 0 || !S_ISREG(st.st_mode)) {
        snprintf(v->note, sizeof v->note,
                 "3D view not available: no three.js viewer bundle at %.300s (tools/bootstrap.sh installs three.js and "
                 "builds it; T2S_VIEWER_DIR names another folder); the still images below show the scene.",
                 *dir ? src : "t2s-viewer.js");
        remove_stale(out_dir);
        return T2S_OK;
    }
    char *bundle = NULL, *glb = NULL, *b64 = NULL;
    size_t n_bundle, n_glb, n_b64;
    snprintf(dst, sizeof dst, "%s/viewer", out_dir);
    t2s_status s = t2s_mkdir_p(dst);
    if (s == T2S_OK) s = t2s_read_file(src, &bundle, &n_bundle);
    if (s == T2S_OK) {
        snprintf(dst, sizeof dst, "%s/viewer/t2s-viewer.js", out_dir);
        s = t2s_write_file_atomic(dst, bundle, n_bundle);
    }
    char glb_path[1200];
    snprintf(glb_path, sizeof glb_path, "%s/%s", out_dir, glb_rel);
    if (s == T2S_OK) s = t2s_read_file(glb_path, &glb, &n_glb);
    if (s == T2S_OK) s = t2s_base64_encode(glb, n_glb, &b64, &n_b64);
    if (s == T2S_OK) {
        static const char head[] = "window.T2S_SCENE_GLB=\"", tail[] = "\";\n";
        char *js = malloc(sizeof head + n_b64 + sizeof tail);
        if (!js) s = t2s_fail(T2S_E_RUNTIME, "%s/viewer/scene.glb.js: out of memory", out_dir);
        else {
            size_t n = 0;
            memcpy(js, head, sizeof head - 1), n += sizeof head - 1;
            memcpy(js + n, b64, n_b64), n += n_b64;
            memcpy(js + n, tail, sizeof tail - 1), n += sizeof tail - 1;
            snprintf(dst, sizeof dst, "%s/viewer/scene.glb.js", out_dir);
            s = t2s_write_file_atomic(dst, js, n);
            free(js);
        }
    }
    free(bundle), free(glb), free(b64);
    if (s == T2S_OK) v->available = 1;
    return s;
}
