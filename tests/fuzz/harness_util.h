/* Shared helpers of the fuzz harnesses (tests/fuzz/fuzz_*.c). Each harness defines
 * LLVMFuzzerTestOneInput; it is linked either with libFuzzer (-fsanitize=fuzzer, build-fuzz/)
 * or with replay_main.c (a plain executable that runs saved inputs once, under ctest). */
#ifndef T2S_FUZZ_HARNESS_UTIL_H
#define T2S_FUZZ_HARNESS_UTIL_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* This process's scratch folder (created on first use under $T2S_FUZZ_TMPDIR, else /dev/shm,
 * else $TMPDIR or /tmp; removed at exit); the parsers read files, so most harnesses write the
 * input there first. Quietens the library's warnings. */
const char *fuzz_dir(void);
/* Write data to fuzz_dir()/name; the full path is written into out and returned. Aborts when the file cannot be written, since a
 * harness that silently tests nothing would hide bugs. */
const char *fuzz_write(const char *name, const void *data, size_t size, char *out, size_t out_size);

#endif
