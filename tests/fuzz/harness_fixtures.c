/* Generated fixtures for the fuzz harnesses and seeds (see harness_fixtures.h). */
#define _XOPEN_SOURCE 700
#include "harness_fixtures.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "io/export.h"
#include "io/off.h"

static const float cube_pos[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
static const uint32_t cube_tri[] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                    2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3};

static int write_text(const char *dir, const char *name, const char *text)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputs(text, f);
    return fclose(f) ? -1 : 0;
}

int fuzz_write_meshes(const char *dir)
{
    t2s_mesh m = {.nv = 8, .nf = 12, .pos = (float *)cube_pos, .tri = (uint32_t *)cube_tri};
    char path[4200];
    snprintf(path, sizeof path, "%s/cube.off", dir);
    if (t2s_off_write(path, &m)) return -1;
    snprintf(path, sizeof path, "%s/cube.glb", dir);
    if (t2s_export_mesh_glb(path, &m, "cube", NULL)) return -1;
    /* OBJ groups named like the demo room's, so manifests can pick them with "node" */
    static const char *const groups[] = {"Floor", "Ceiling", "Wall_1", "Wall_2", "Wall_3", "Wall_4"};
    char obj[2048] = "";
    for (int v = 0; v < 8; v++)
        snprintf(obj + strlen(obj), sizeof obj - strlen(obj), "v %g %g %g\n", cube_pos[3 * v], cube_pos[3 * v + 1], cube_pos[3 * v + 2]);
    for (int f = 0; f < 12; f++) {
        if (f % 2 == 0) snprintf(obj + strlen(obj), sizeof obj - strlen(obj), "g %s\n", groups[f / 2]);
        snprintf(obj + strlen(obj), sizeof obj - strlen(obj), "f %u %u %u\n", cube_tri[3 * f] + 1, cube_tri[3 * f + 1] + 1, cube_tri[3 * f + 2] + 1);
    }
    if (write_text(dir, "cube.obj", obj)) return -1;
    return 0;
}

void fuzz_tiny_clip_config(clip_config *c)
{
    clip_config_vit_b32(c);
    c->text = c->vision = (clip_tower_config){.width = 8, .layers = 1, .heads = 2, .mlp = 16, .act = CLIP_ACT_QUICK_GELU, .ln_eps = 1e-5f};
    c->vision.act = CLIP_ACT_GELU;
    c->vocab_size = 16;
    c->context = 4;
    c->image_size = 4;
    c->patch_size = 2;
    c->proj_dim = 4;
}

int fuzz_write_tiny_clip_config(const char *dir)
{
    clip_config c;
    fuzz_tiny_clip_config(&c);
    char *json = clip_config_to_json(&c);
    if (!json || t2s_mkdir_p(dir)) { free(json); return -1; }
    int r = write_text(dir, "config.json", json);
    free(json);
    return r;
}

const char *const fuzz_tiny_merges[] = {"a a", "aa a</w>", "b c</w>", "a b", "ab c</w>", "t h", "th e</w>",
                                        "c a", "ca t</w>", "p h", "ph o", "pho t", "phot o</w>", "o f</w>"};
const int fuzz_tiny_merge_count = sizeof fuzz_tiny_merges / sizeof *fuzz_tiny_merges;

int fuzz_write_tiny_vocab(const char *dir)
{
    if (t2s_mkdir_p(dir)) return -1;
    /* GPT-2's bytes_to_unicode: printable Latin-1 bytes map to themselves, the rest to 256+k */
    int cs[256], k = 0;
    for (int b = 0; b < 256; b++) {
        int printable = (b >= '!' && b <= '~') || (b >= 0xA1 && b <= 0xAC) || (b >= 0xAE && b <= 0xFF);
        cs[b] = printable ? b : 256 + k++;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/vocab.json", dir);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    fputc('{', f);
    int id = 0;
    for (int pass = 0; pass < 2; pass++)
        for (int b = 0; b < 256; b++) {
            int c = cs[b];
            const char *w = pass ? "</w>" : "";
            if (c == '"' || c == '\\') fprintf(f, "\"\\%c%s\": %d, ", c, w, id++);
            else if (c < 0x80) fprintf(f, "\"%c%s\": %d, ", c, w, id++);
            else fprintf(f, "\"%c%c%s\": %d, ", 0xC0 | (c >> 6), 0x80 | (c & 0x3F), w, id++);
        }
    for (int i = 0; i < fuzz_tiny_merge_count; i++) {
        const char *m = fuzz_tiny_merges[i], *sp = strchr(m, ' ');
        fprintf(f, "\"%.*s%s\": %d, ", (int)(sp - m), m, sp + 1, id++);
    }
    fprintf(f, "\"<|startoftext|>\": %d, \"<|endoftext|>\": %d}", id, id + 1);
    if (fclose(f)) return -1;
    snprintf(path, sizeof path, "%s/merges.txt", dir);
    f = fopen(path, "w");
    if (!f) return -1;
    fputs("#version: 0.2\n", f);
    for (int i = 0; i < fuzz_tiny_merge_count; i++) fprintf(f, "%s\n", fuzz_tiny_merges[i]);
    return fclose(f) ? -1 : 0;
}

int fuzz_load_tiny_tokenizer(const char *dir, clip_tokenizer **out)
{
    char sub[4200];
    snprintf(sub, sizeof sub, "%s/tiny-vocab", dir);
    if (fuzz_write_tiny_vocab(sub)) return -1;
    if (clip_tokenizer_load(sub, out)) { fprintf(stderr, "%s\n", t2s_last_error()); return -1; }
    return 0;
}
