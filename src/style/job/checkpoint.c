#define _POSIX_C_SOURCE 200809L
#include "style/job/checkpoint.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/fs.h"
#include "core/hash.h"
#include "style/job/fault.h"

/* The last byte is the format version: 2 since entries are hashed with XXH3 (1: FNV-1a). */
static const char MAGIC[8] = {'T', '2', 'S', 'C', 'K', 'P', 'T', '2'};

void t2s_ckpt_init(t2s_ckpt *c) { memset(c, 0, sizeof *c); }

void t2s_ckpt_free(t2s_ckpt *c)
{
    for (uint32_t i = 0; i < c->count; i++) free(c->entries[i].data);
    free(c->entries);
    memset(c, 0, sizeof *c);
}

const t2s_ckpt_entry *t2s_ckpt_get(const t2s_ckpt *c, const char *name)
{
    for (uint32_t i = 0; i < c->count; i++)
        if (!strcmp(c->entries[i].name, name)) return &c->entries[i];
    return NULL;
}

t2s_status t2s_ckpt_put(t2s_ckpt *c, const char *name, const void *data, uint64_t size)
{
    if (strlen(name) >= 64) return t2s_fail(T2S_E_USAGE, "checkpoint entry name too long: %s", name);
    unsigned char *copy = malloc(size ? size : 1);
    if (!copy) return t2s_fail(T2S_E_RUNTIME, "out of memory: checkpoint entry %s (%s:%d)", name, __FILE__, __LINE__);
    if (size) memcpy(copy, data, size);
    for (uint32_t i = 0; i < c->count; i++)
        if (!strcmp(c->entries[i].name, name)) {
            free(c->entries[i].data);
            c->entries[i].data = copy;
            c->entries[i].size = size;
            return T2S_OK;
        }
    if (c->count == c->cap) {
        uint32_t cap = c->cap ? 2 * c->cap : 16;
        t2s_ckpt_entry *grown = realloc(c->entries, cap * sizeof *grown);
        if (!grown) {
            free(copy);
            return t2s_fail(T2S_E_RUNTIME, "out of memory: checkpoint entry %s (%s:%d)", name, __FILE__, __LINE__);
        }
        c->entries = grown;
        c->cap = cap;
    }
    t2s_ckpt_entry *e = &c->entries[c->count++];
    memset(e, 0, sizeof *e);
    snprintf(e->name, sizeof e->name, "%s", name);
    e->size = size;
    e->data = copy;
    return T2S_OK;
}

t2s_status t2s_ckpt_put_u64(t2s_ckpt *c, const char *name, uint64_t v) { return t2s_ckpt_put(c, name, &v, sizeof v); }

t2s_status t2s_ckpt_read_exact(const t2s_ckpt *c, const char *name, void *out, uint64_t size, const char *what)
{
    const t2s_ckpt_entry *e = t2s_ckpt_get(c, name);
    if (!e) return t2s_fail(T2S_E_INPUT, "%s: checkpoint has no entry '%s'", what, name);
    if (e->size != size)
        return t2s_fail(T2S_E_INPUT, "%s: checkpoint entry '%s' has %llu bytes, expected %llu", what, name,
                        (unsigned long long)e->size, (unsigned long long)size);
    memcpy(out, e->data, size);
    return T2S_OK;
}

t2s_status t2s_ckpt_get_u64(const t2s_ckpt *c, const char *name, uint64_t *v, const char *what)
{
    return t2s_ckpt_read_exact(c, name, v, sizeof *v, what);
}

/* Temp file + fsync + rename, as t2s_write_file_atomic, written in two halves with the fault
 * point "ckpt_write" between them: the tests kill a run in the middle of writing a checkpoint.
 * On any failure the temporary goes and the previous checkpoint stays as it was. */
static t2s_status write_atomic(const char *path, const unsigned char *data, uint64_t size)
{
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) return t2s_fail(T2S_E_RUNTIME, "%s: cannot write the checkpoint: %s", tmp, strerror(errno));
    const size_t half = (size_t)(size / 2);
    int ok = fwrite(data, 1, half, f) == half;
    if (ok) fflush(f);
    stz_fault_count("ckpt_write");
    ok = ok && fwrite(data + half, 1, (size_t)size - half, f) == (size_t)size - half;
    int e = ok ? 0 : errno;
    if (fflush(f) != 0 && ok) ok = 0, e = errno;
    if (ok && fsync(fileno(f)) != 0) ok = 0, e = errno;
    if (fclose(f) != 0 && ok) ok = 0, e = errno;
    if (ok && rename(tmp, path) != 0) ok = 0, e = errno;
    if (!ok) {
        unlink(tmp);
        return t2s_fail(T2S_E_RUNTIME, "%s: writing the checkpoint failed: %s (the previous checkpoint is kept)", path,
                        strerror(e ? e : EIO));
    }
    return T2S_OK;
}

t2s_status t2s_ckpt_save(const t2s_ckpt *c, const char *path)
{
    uint64_t total = 8 + 4;
    for (uint32_t i = 0; i < c->count; i++) total += 64 + 16 + (c->entries[i].size + 7) / 8 * 8;
    unsigned char *buf = calloc(1, total);
    if (!buf) return t2s_fail(T2S_E_RUNTIME, "%s: out of memory writing the checkpoint (%s:%d)", path, __FILE__, __LINE__);
    unsigned char *p = buf;
    memcpy(p, MAGIC, 8), p += 8;
    memcpy(p, &c->count, 4), p += 4;
    for (uint32_t i = 0; i < c->count; i++) {
        const t2s_ckpt_entry *e = &c->entries[i];
        uint64_t h = t2s_hash64(0, e->data, e->size);
        memcpy(p, e->name, 64), p += 64;
        memcpy(p, &e->size, 8), p += 8;
        memcpy(p, &h, 8), p += 8;
        memcpy(p, e->data, e->size), p += (e->size + 7) / 8 * 8;
    }
    t2s_status s = write_atomic(path, buf, total);
    free(buf);
    return s;
}

t2s_status t2s_ckpt_load(t2s_ckpt *c, const char *path)
{
    t2s_ckpt_init(c);
    char *data;
    size_t size;
    T2S_TRY(t2s_read_file(path, &data, &size));
    const unsigned char *p = (const unsigned char *)data, *end = p + size;
    t2s_status s = T2S_OK;
    uint32_t count;
    if (size >= 12 && memcmp(p, MAGIC, 7) == 0 && p[7] != (unsigned char)MAGIC[7]) {
        s = t2s_fail(T2S_E_INPUT, "%s: a checkpoint of another text2scene version (format %c, this one reads %c): "
                     "start the run again without --resume, in a new folder", path, p[7], MAGIC[7]);
        goto out;
    }
    if (size < 12 || memcmp(p, MAGIC, 8) != 0) {
        s = t2s_fail(T2S_E_INPUT, "%s: not a text2scene checkpoint", path);
        goto out;
    }
    memcpy(&count, p + 8, 4);
    p += 12;
    for (uint32_t i = 0; i < count; i++) {
        if ((uint64_t)(end - p) < 80) { s = t2s_fail(T2S_E_INPUT, "%s: truncated at entry %u", path, i); goto out; }
        char name[65] = {0};
        uint64_t n, h;
        if (!memchr(p, 0, 64)) { s = t2s_fail(T2S_E_INPUT, "%s: entry %u has no name (64 bytes without a NUL)", path, i); goto out; }
        memcpy(name, p, 64);
        memcpy(&n, p + 64, 8);
        memcpy(&h, p + 72, 8);
        p += 80;
        if (n > (uint64_t)(end - p)) { s = t2s_fail(T2S_E_INPUT, "%s: entry '%s' is truncated", path, name); goto out; }
        if (t2s_hash64(0, p, n) != h) { s = t2s_fail(T2S_E_INPUT, "%s: entry '%s' is corrupt (hash mismatch)", path, name); goto out; }
        if ((s = t2s_ckpt_put(c, name, p, n)) != T2S_OK) goto out;
        p += (n + 7) / 8 * 8 <= (uint64_t)(end - p) ? (n + 7) / 8 * 8 : n;
    }
out:
    free(data);
    if (s != T2S_OK) t2s_ckpt_free(c);
    return s;
}

void t2s_ckpt_remove_prefix(t2s_ckpt *c, const char *prefix)
{
    size_t n = strlen(prefix);
    uint32_t w = 0;
    for (uint32_t i = 0; i < c->count; i++) {
        if (!strncmp(c->entries[i].name, prefix, n)) free(c->entries[i].data);
        else c->entries[w++] = c->entries[i];
    }
    c->count = w;
}
