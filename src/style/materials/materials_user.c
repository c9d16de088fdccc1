/* The user's texture folder for the material library (Material library: see
 * src/style/materials/materials.h): every image file in it, sorted by name so indices are stable,
 * centre-cropped to square, resampled to T2S_MAT_USER_SIZE^2 in linear light and packed as
 * RGBA8 sRGB (8-bit sRGB keeps the file's own precision at a quarter of float's memory); the
 * surfaces and room types each image suits, from the sidecar materials.json or the file name; the hash of
 * all of it for --resume. It returns what it read (t2s_mat_user) for materials.c to merge and
 * calls only the family table below it (materials_families.c), never materials.c. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "core/fs.h"
#include "core/hash.h"
#include "io/image.h"
#include "io/room_type.h"
#include "style/materials/materials_internal.h"

int t2s_mat_is_texture_name(const char *name)
{
    static const char *ext[] = { "png", "jpg", "jpeg", "tif", "tiff", "bmp", "tga", "exr" };
    char buf[16];
    const char *e = t2s_path_ext(name, buf, sizeof buf);
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; i++)
        if (!strcmp(e, ext[i])) return 1;
    return 0;
}

/* "oak_1.5m.jpg" -> stem "oak_1.5m", 1.5 m; no "_<x>m" suffix -> 1 m. */
static float size_from_name(const char *stem)
{
    const char *u = strrchr(stem, '_');
    size_t l = strlen(stem);
    if (!u || l < 3 || stem[l - 1] != 'm') return 1.0f;
    char *end;
    float v = strtof(u + 1, &end);
    return (end == stem + l - 1 && v > 0.01f && v < 100.0f) ? v : 1.0f;
}

t2s_status t2s_mat_load_square(const char *path, int colour, uint32_t *w, uint32_t *h, t2s_image *out)
{
    t2s_image img = { 0 }, sq = { 0 };
    *out = (t2s_image){ 0 };
    T2S_TRY(t2s_image_load(path, &img));
    uint32_t side = img.w < img.h ? img.w : img.h, x0 = (img.w - side) / 2, y0 = (img.h - side) / 2;
    *w = img.w, *h = img.h;
    t2s_status s = side < 4 ? t2s_fail(T2S_E_INPUT, "%s: image too small for a texture (%ux%u)", path, img.w, img.h)
                            : t2s_image_alloc(&sq, side, side, img.srgb);
    if (s == T2S_OK) {
        for (uint32_t y = 0; y < side; y++)
            memcpy(sq.px + (size_t)4 * y * side, img.px + 4 * ((size_t)(y + y0) * img.w + x0), sizeof(float) * 4 * side);
        if (colour) t2s_image_to_linear(&sq);
        s = t2s_image_resize(&sq, T2S_MAT_USER_SIZE, T2S_MAT_USER_SIZE, out);
    }
    t2s_image_free(&img);
    t2s_image_free(&sq);
    return s;
}

static t2s_status load_one(const char *path, uint32_t *texels, uint32_t *w, uint32_t *h)
{
    t2s_image rs;
    T2S_TRY(t2s_mat_load_square(path, 1, w, h, &rs));
    t2s_image_to_srgb(&rs);
    for (size_t i = 0; i < (size_t)T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE; i++) {
        uint32_t v = 0;
        for (int c = 0; c < 3; c++) {
            float f = rs.px[4 * i + c];
            f = f < 0 ? 0 : (f > 1 ? 1 : f);
            v |= (uint32_t)(f * 255.0f + 0.5f) << (8 * c);
        }
        texels[i] = v | 0xFF000000u;
    }
    t2s_image_free(&rs);
    return T2S_OK;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

typedef struct { char **name; uint32_t n; } file_list;

static void list_free(file_list *l)
{
    for (uint32_t i = 0; i < l->n; i++) free(l->name[i]);
    free(l->name);
    l->name = NULL, l->n = 0;
}

/* The texture images of dir (regular files with an image extension, no dot files), sorted. */
static t2s_status list_textures(const char *dir, file_list *out)
{
    *out = (file_list){ 0 };
    DIR *d = opendir(dir);
    if (!d) return t2s_fail(T2S_E_INPUT, "%s: cannot open the materials folder", dir);
    uint32_t cap = 0;
    t2s_status s = T2S_OK;
    struct dirent *e;
    while (s == T2S_OK && (e = readdir(d))) {
        if (e->d_name[0] == '.' || !t2s_mat_is_texture_name(e->d_name)) continue;
        char path[4096];
        struct stat st;
        t2s_path_join(path, sizeof path, dir, e->d_name);
        if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) continue;
        if (out->n == cap) {
            cap = cap ? 2 * cap : 16;
            char **nf = realloc(out->name, cap * sizeof *nf);
            if (!nf) { s = T2S_NOMEM("allocation"); break; }
            out->name = nf;
        }
        if (!(out->name[out->n] = strdup(e->d_name))) { s = T2S_NOMEM("allocation"); break; }
        out->n++;
    }
    closedir(d);
    if (s != T2S_OK) { list_free(out); return s; }
    if (out->n) qsort(out->name, out->n, sizeof *out->name, cmp_str);
    return T2S_OK;
}

/* Surfaces named by the stem's tokens ("floor_oak_1.5m" -> floor); 0 when it names none. */
static uint32_t surfaces_from_name(const char *stem)
{
    static const struct { const char *word; uint32_t bit; } words[] = {
        { "floor", T2S_SURF_FLOOR }, { "floors", T2S_SURF_FLOOR }, { "wall", T2S_SURF_WALL },
        { "walls", T2S_SURF_WALL }, { "ceiling", T2S_SURF_CEILING }, { "ceilings", T2S_SURF_CEILING },
    };
    uint32_t m = 0;
    for (const char *p = stem; *p;) {
        size_t len = strcspn(p, "_-. ");
        for (size_t k = 0; k < sizeof words / sizeof words[0]; k++)
            if (len == strlen(words[k].word) && !strncasecmp(p, words[k].word, len)) m |= words[k].bit;
        p += len;
        if (*p) p++;
    }
    return m;
}

/* "surfaces": ["floor", "wall"] of sidecar entry `key` -> bits. */
static t2s_status sidecar_surfaces(const char *path, const char *key, const cJSON *v, uint32_t *out)
{
    int n = cJSON_IsArray(v) ? cJSON_GetArraySize(v) : 0;
    if (n == 0)
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"surfaces\" must be a non-empty array of \"floor\", \"wall\", \"ceiling\"",
                        path, key);
    *out = 0;
    for (int i = 0; i < n; i++) {
        const cJSON *w = cJSON_GetArrayItem(v, i);
        uint32_t bit = 0;
        for (uint32_t b = 1; b <= T2S_SURF_CEILING && cJSON_IsString(w); b <<= 1)
            if (!strcasecmp(w->valuestring, t2s_mat_surface_name(b))) bit = b;
        if (!bit)
            return t2s_fail(T2S_E_INPUT, "%s: \"%s\": surfaces[%d]: must be \"floor\", \"wall\" or \"ceiling\"%s%s%s", path,
                            key, i, cJSON_IsString(w) ? ", not \"" : "", cJSON_IsString(w) ? w->valuestring : "",
                            cJSON_IsString(w) ? "\"" : "");
        *out |= bit;
    }
    return T2S_OK;
}

/* Index of file `name` in the sorted list, or -1. */
static int find_file(const file_list *l, const char *name)
{
    for (uint32_t i = 0; i < l->n; i++)
        if (!strcmp(l->name[i], name)) return (int)i;
    return -1;
}

/* "rooms": ["kitchen", "bathroom"] of sidecar entry `key` -> a room mask (io/room_type.h). */
static t2s_status sidecar_rooms(const char *path, const char *key, const cJSON *v, uint32_t *out)
{
    char known[256];
    t2s_room_type_list(known, sizeof known, "\", \"");
    int n = cJSON_IsArray(v) ? cJSON_GetArraySize(v) : 0;
    if (n == 0)
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": \"rooms\" must be a non-empty array of room types (\"%s\")", path, key,
                        known);
    *out = 0;
    for (int i = 0; i < n; i++) {
        const cJSON *w = cJSON_GetArrayItem(v, i);
        int room = cJSON_IsString(w) ? t2s_room_type_parse(w->valuestring) : T2S_ROOM_UNKNOWN;
        if (room == T2S_ROOM_UNKNOWN)
            return t2s_fail(T2S_E_INPUT, "%s: \"%s\": rooms[%d]: must be one of \"%s\"%s%s%s", path, key, i, known,
                            cJSON_IsString(w) ? ", not \"" : "", cJSON_IsString(w) ? w->valuestring : "",
                            cJSON_IsString(w) ? "\"" : "");
        *out |= 1u << room;
    }
    return T2S_OK;
}

/* Entry e's shape, before anything is applied: a texture of the folder, an object, known keys,
 * at least one of them. */
static t2s_status sidecar_entry_check(const char *path, const cJSON *e, const file_list *l)
{
    const char *key = e->string;
    if (find_file(l, key) < 0) return t2s_fail(T2S_E_INPUT, "%s: \"%s\": no such texture image in the folder", path, key);
    if (!cJSON_IsObject(e))
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": must be an object such as {\"surfaces\": [\"floor\"]}", path, key);
    for (const cJSON *k = e->child; k; k = k->next)
        if (strcmp(k->string, "surfaces") && strcmp(k->string, "rooms") && !t2s_mat_user_map_key(k->string))
            return t2s_fail(T2S_E_INPUT, "%s: \"%s\": unknown key \"%s\" (expected \"surfaces\", \"rooms\", \"normal\", "
                            "\"normal_format\", \"roughness\", \"metallic\" or \"metallic_roughness\")", path, key, k->string);
    if (!e->child)
        return t2s_fail(T2S_E_INPUT, "%s: \"%s\": missing \"surfaces\" (or \"rooms\", or a map such as \"normal\")", path, key);
    return T2S_OK;
}

/* One sidecar entry's "surfaces" and "rooms" over the file-name ones (texture i of the list). */
static t2s_status sidecar_entry(const char *path, const cJSON *e, uint32_t *surface, uint32_t *room)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(e, "surfaces"), *r = cJSON_GetObjectItemCaseSensitive(e, "rooms");
    if (v) T2S_TRY(sidecar_surfaces(path, e->string, v, surface));
    if (r) T2S_TRY(sidecar_rooms(path, e->string, r, room));
    return T2S_OK;
}

/* dir/materials.json parsed into *root (NULL when there is none); its path into path. */
static t2s_status read_sidecar(const char *dir, char *path, size_t path_size, cJSON **root)
{
    *root = NULL;
    t2s_path_join(path, path_size, dir, T2S_MAT_SIDECAR);
    struct stat st;
    if (stat(path, &st) != 0 && errno == ENOENT) return T2S_OK;
    char *text;
    size_t size;
    T2S_TRY(t2s_read_file(path, &text, &size));
    const char *err_at = NULL;
    cJSON *r = cJSON_ParseWithOpts(text, &err_at, 1);
    int line = 1;
    for (const char *p = text; r == NULL && err_at && p < err_at && *p; p++) line += *p == '\n';
    free(text);
    if (!r) return t2s_fail(T2S_E_INPUT, "%s: invalid JSON near line %d", path, line);
    t2s_status s = cJSON_IsObject(r) ? T2S_OK
                                     : t2s_fail(T2S_E_INPUT, "%s: must be a JSON object keyed by texture file name", path);
    for (const cJSON *e = r->child; s == T2S_OK && e; e = e->next) {
        for (const cJSON *p = r->child; p != e && s == T2S_OK; p = p->next)
            if (!strcmp(p->string, e->string)) s = t2s_fail(T2S_E_INPUT, "%s: \"%s\": given twice", path, e->string);
    }
    if (s != T2S_OK) cJSON_Delete(r);
    else *root = r;
    return s;
}

/* The sidecar's map specs (spec: one per image of l) and the images they name taken out of l,
 * which keeps the colour textures (spec compacted alike). */
static t2s_status sidecar_maps(const char *dir, const char *path, const cJSON *root, file_list *l, t2s_mat_user_map_spec *spec)
{
    int *owner = malloc(sizeof(int) * (l->n ? l->n : 1)); /* per image: the texture it is a map of, or -1 */
    if (!owner) return T2S_NOMEM("malloc(map owners)");
    for (uint32_t i = 0; i < l->n; i++) owner[i] = -1, spec[i] = (t2s_mat_user_map_spec){ .roughness = -1, .metallic = -1 };
    t2s_status s = T2S_OK;
    for (const cJSON *e = root ? root->child : NULL; s == T2S_OK && e; e = e->next) {
        if ((s = sidecar_entry_check(path, e, l)) != T2S_OK) break;
        int i = find_file(l, e->string);
        if ((s = t2s_mat_user_map_parse(path, e->string, e, &spec[i])) != T2S_OK) break;
        const char *files[3];
        for (uint32_t k = 0, n = t2s_mat_user_map_files(&spec[i], files); k < n && s == T2S_OK; k++) {
            int m = find_file(l, files[k]);
            char mp[4096];
            struct stat st;
            t2s_path_join(mp, sizeof mp, dir, files[k]);
            if (m < 0)
                s = t2s_fail(T2S_E_INPUT, "%s: \"%s\": no such file \"%s\" in the folder%s", path, e->string, files[k],
                             stat(mp, &st) == 0 ? " (not a regular file)" : "");
            else owner[m] = i;
        }
    }
    for (const cJSON *e = root ? root->child : NULL; s == T2S_OK && e; e = e->next) {
        int i = find_file(l, e->string);
        if (owner[i] >= 0)
            s = t2s_fail(T2S_E_INPUT, "%s: \"%s\": is a map of \"%s\", so it is no texture with an entry of its own", path,
                         e->string, l->name[owner[i]]);
    }
    uint32_t n = 0;
    for (uint32_t i = 0; i < l->n; i++) {
        if (s == T2S_OK && owner[i] >= 0) { free(l->name[i]); continue; }
        l->name[n] = l->name[i], spec[n] = spec[i], n++;
    }
    if (s == T2S_OK) l->n = n;
    free(owner);
    return s;
}

t2s_status t2s_mat_user_hash(const char *dir, uint64_t *h)
{
    file_list l;
    T2S_TRY(list_textures(dir, &l));
    char path[4096];
    uint64_t x = t2s_hash64(*h, "materials", 9);
    t2s_status s = T2S_OK;
    /* the sidecar last, under its own name, so "absent" and "empty" differ too */
    for (uint32_t i = 0; i <= l.n && s == T2S_OK; i++) {
        const char *name = i < l.n ? l.name[i] : T2S_MAT_SIDECAR;
        t2s_path_join(path, sizeof path, dir, name);
        struct stat st;
        if (i == l.n && stat(path, &st) != 0) break;
        char *data;
        size_t n;
        if ((s = t2s_read_file(path, &data, &n)) != T2S_OK) break;
        uint64_t len = n;
        x = t2s_hash64(x, name, strlen(name) + 1); /* names with their NUL: "ab"+"c" != "a"+"bc" */
        x = t2s_hash64(x, &len, sizeof len);
        x = t2s_hash64(x, data, n);
        free(data);
    }
    list_free(&l);
    if (s == T2S_OK) *h = x;
    return s;
}

void t2s_mat_user_free(t2s_mat_user *u)
{
    for (uint32_t i = 0; u->maps && i < u->n; i++) t2s_mat_user_maps_free(&u->maps[i]);
    free(u->names), free(u->tile_m), free(u->surfaces), free(u->rooms), free(u->texels), free(u->maps);
    memset(u, 0, sizeof *u);
}

static t2s_status user_alloc(t2s_mat_user *u, uint32_t n)
{
    u->n = n;
    u->names = calloc(n, sizeof *u->names);
    u->tile_m = calloc(n, sizeof *u->tile_m);
    u->surfaces = calloc(n, sizeof *u->surfaces);
    u->rooms = calloc(n, sizeof *u->rooms);
    u->maps = calloc(n, sizeof *u->maps);
    u->texels = malloc(sizeof(uint32_t) * T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE * n);
    if (!u->names || !u->tile_m || !u->surfaces || !u->rooms || !u->maps || !u->texels) return T2S_NOMEM("allocation");
    return T2S_OK;
}

t2s_status t2s_mat_load_user(const char *dir, t2s_mat_user *u)
{
    memset(u, 0, sizeof *u);
    file_list l;
    T2S_TRY(list_textures(dir, &l));
    char path[4096];
    cJSON *root = NULL;
    t2s_mat_user_map_spec *spec = calloc(l.n ? l.n : 1, sizeof *spec);
    /* the sidecar is checked before any image is decoded: its mistakes are found at once */
    t2s_status s = spec ? read_sidecar(dir, path, sizeof path, &root) : T2S_NOMEM("calloc(map specs)");
    if (s == T2S_OK) s = sidecar_maps(dir, path, root, &l, spec);
    if (s == T2S_OK && l.n == 0) s = t2s_fail(T2S_E_INPUT, "%s: no texture images (png, jpg, tif, bmp, tga, exr)", dir);
    if (s == T2S_OK && l.n > T2S_MAT_MAX_USER)
        s = t2s_fail(T2S_E_INPUT, "%s: %u texture images, at most %d are supported", dir, l.n, T2S_MAT_MAX_USER);
    if (s == T2S_OK) s = user_alloc(u, l.n);
    for (uint32_t i = 0; s == T2S_OK && i < l.n; i++) {
        snprintf(u->names[i], sizeof u->names[i], "%s", l.name[i]);
        char *dot = strrchr(u->names[i], '.');
        if (dot) *dot = 0;
        u->tile_m[i] = size_from_name(u->names[i]);
        uint32_t named = surfaces_from_name(u->names[i]);
        u->surfaces[i] = named ? named : T2S_SURF_ALL;
        u->rooms[i] = T2S_ROOMS_ALL;
    }
    for (const cJSON *e = root ? root->child : NULL; s == T2S_OK && e; e = e->next) {
        int i = find_file(&l, e->string);
        s = sidecar_entry(path, e, &u->surfaces[i], &u->rooms[i]);
    }
    for (uint32_t i = 0; s == T2S_OK && i < l.n; i++) {
        char file[4096];
        uint32_t w, h;
        t2s_path_join(file, sizeof file, dir, l.name[i]);
        s = load_one(file, u->texels + (size_t)i * T2S_MAT_USER_SIZE * T2S_MAT_USER_SIZE, &w, &h);
        if (s == T2S_OK) s = t2s_mat_user_maps_load(dir, &spec[i], l.name[i], w, h, &u->maps[i]);
    }
    cJSON_Delete(root);
    free(spec);
    list_free(&l);
    if (s != T2S_OK) t2s_mat_user_free(u);
    return s;
}
