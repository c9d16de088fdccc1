/* Checkpoint files: a small tagged container of named binary blobs, written atomically
 * (temp file + rename) so a crash or kill -9 leaves either the old or the new checkpoint.
 * Layout (little-endian): "T2SCKPT2", u32 count, then per entry: char name[64], u64 size,
 * u64 XXH3-64 hash of the data (core/hash.h), data bytes (padded to 8). A file that fails any check is
 * rejected with a message naming the file and entry. Documented in docs/checkpoint-format.md. */
#ifndef T2S_STYLE_JOB_CHECKPOINT_H
#define T2S_STYLE_JOB_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

typedef struct t2s_ckpt_entry {
    char name[64];
    uint64_t size;
    unsigned char *data; /* owned */
} t2s_ckpt_entry;

typedef struct t2s_ckpt {
    t2s_ckpt_entry *entries;
    uint32_t count, cap;
} t2s_ckpt;

void t2s_ckpt_init(t2s_ckpt *c);
void t2s_ckpt_free(t2s_ckpt *c);
/* Add (or replace) an entry with a copy of data. */
t2s_status t2s_ckpt_put(t2s_ckpt *c, const char *name, const void *data, uint64_t size);
t2s_status t2s_ckpt_put_u64(t2s_ckpt *c, const char *name, uint64_t v);
/* Find an entry; NULL when absent. */
/* Drop every entry whose name starts with prefix (state that is finished with). */
void t2s_ckpt_remove_prefix(t2s_ckpt *c, const char *prefix);
const t2s_ckpt_entry *t2s_ckpt_get(const t2s_ckpt *c, const char *name);
/* Copy an entry of exactly `size` bytes into out; error naming the file/entry otherwise. */
t2s_status t2s_ckpt_read_exact(const t2s_ckpt *c, const char *name, void *out, uint64_t size, const char *what);
t2s_status t2s_ckpt_get_u64(const t2s_ckpt *c, const char *name, uint64_t *v, const char *what);
t2s_status t2s_ckpt_save(const t2s_ckpt *c, const char *path);
t2s_status t2s_ckpt_load(t2s_ckpt *c, const char *path);

#endif
