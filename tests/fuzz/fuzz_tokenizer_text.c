/* CLIP tokenizer text: normalisation (ftfy subset, HTML entities, NFC, lower-casing), the
 * PCRE2 pre-split, BPE, truncation to the context, and decoding back, on a small generated
 * vocabulary (harness_fixtures.c) so the run does not depend on downloaded files. */
#include <stdlib.h>
#include <string.h>

#include "harness_fixtures.h"
#include "harness_util.h"
#include "nn/clip_tokenizer.h"

static clip_tokenizer *tok;

static void free_tok(void) { clip_tokenizer_free(tok); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!tok) {
        if (fuzz_load_tiny_tokenizer(fuzz_dir(), &tok)) abort();
        atexit(free_tok);
    }
    char *text = malloc(size + 1);
    if (!text) return 0;
    memcpy(text, data, size);
    text[size] = 0;
    char *norm;
    if (clip_normalize_text(text, &norm) == T2S_OK) free(norm);
    int32_t *ids;
    int n;
    if (clip_encode(tok, text, &ids, &n) == T2S_OK) {
        char *back;
        if (clip_detokenize(tok, ids, n, 0, &back) == T2S_OK) free(back);
        free(ids);
    }
    int32_t ctx[8];
    int truncated;
    if (clip_tokenize_ctx(tok, text, 8, ctx, &n, &truncated) == T2S_OK) {
        char *back;
        if (clip_detokenize(tok, ctx, 8, CLIP_DECODE_SKIP_SPECIAL, &back) == T2S_OK) free(back);
    }
    free(text);
    return 0;
}
