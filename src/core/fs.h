/* Small filesystem helpers: whole-file reads, atomic writes (temp file + rename, so a crash
 * never leaves a half-written file under the final name), directories, the cache directory. */
#ifndef T2S_CORE_FS_H
#define T2S_CORE_FS_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

/* Read a whole file; *data is malloc'd and NUL-terminated (size excludes the NUL). */
t2s_status t2s_read_file(const char *path, char **data, size_t *size);
/* Write atomically: path.tmp.<pid> then rename. */
t2s_status t2s_write_file_atomic(const char *path, const void *data, size_t size);
/* mkdir -p */
t2s_status t2s_mkdir_p(const char *path);
/* Remove dir and everything below it (symlinks removed, not followed). 0 when dir is gone (also
 * when it never existed), -1 when something could not be removed. */
int t2s_remove_tree(const char *dir);
/* $XDG_CACHE_HOME/text2scene/<sub> (else ~/.cache/text2scene/<sub>), created; returns 0 on
 * failure (no usable cache: callers just recompute). */
int t2s_cache_dir(const char *sub, char *out, size_t out_size);
/* Join dir and a relative path (an absolute rel is returned as is). */
void t2s_path_join(char *out, size_t out_size, const char *dir, const char *rel);
/* Directory part of a path ("." when none). */
void t2s_path_dirname(char *out, size_t out_size, const char *path);
/* Lower-case extension without the dot ("" when none), e.g. "glb". */
const char *t2s_path_ext(const char *path, char *buf, size_t buf_size);
/* The file name without directory and extension ("a/b.obj" -> "b", ".hidden" stays whole),
 * malloc'd; NULL when out of memory. */
char *t2s_path_stem(const char *path);
/* The folder holding the tool's own files, laid out as in the source tree (assets/demo,
 * tools/torch_baseline.py; viewer/ in a bundle): the source tree in an ordinary build; in a
 * relocatable build (T2S_BUNDLE, tools/bundle.sh) <folder of the executable>/../share/text2scene,
 * so a bundle works wherever it is unpacked. Never NULL; no trailing slash. */
const char *t2s_data_dir(void);
#endif
