/* CLIP's pre-split of the normalised text into pieces, OpenAI's pattern through PCRE2 (UTF + UCP,
 * caseless; the pattern is in clip_tokenizer.h). */
#define _POSIX_C_SOURCE 200809L
#define PCRE2_CODE_UNIT_WIDTH 8
#include <pcre2.h>
#include <stdlib.h>

#include "nn/clip_tokenizer_internal.h"

struct clip_presplit {
    pcre2_code *re;
};

t2s_status clip_presplit_new(clip_presplit **out)
{
    static const char pattern[] =
        "<\\|startoftext\\|>|<\\|endoftext\\|>|'s|'t|'re|'ve|'m|'ll|'d|[\\p{L}]+|[\\p{N}]|[^\\s\\p{L}\\p{N}]+";
    *out = NULL;
    clip_presplit *p = calloc(1, sizeof *p);
    if (!p) return T2S_NOMEM("calloc(clip_presplit)");
    int err;
    PCRE2_SIZE off;
    p->re = pcre2_compile((PCRE2_SPTR)pattern, PCRE2_ZERO_TERMINATED, PCRE2_UTF | PCRE2_UCP | PCRE2_CASELESS, &err,
                          &off, NULL);
    if (!p->re) {
        free(p);
        return t2s_fail(T2S_E_RUNTIME, "clip tokenizer: cannot compile the pre-split pattern (PCRE2 error %d)", err);
    }
    pcre2_jit_compile(p->re, PCRE2_JIT_COMPLETE); /* optional speed-up; falls back to the interpreter */
    *out = p;
    return T2S_OK;
}

void clip_presplit_free(clip_presplit *p)
{
    if (!p) return;
    pcre2_code_free(p->re);
    free(p);
}

t2s_status clip_presplit_each(const clip_presplit *p, const char *text, size_t len, clip_piece_fn piece, void *ctx)
{
    /* match data per call: the compiled pattern stays read-only, so encoders can run in parallel */
    pcre2_match_data *md = pcre2_match_data_create_from_pattern(p->re, NULL);
    if (!md) return t2s_fail(T2S_E_RUNTIME, "clip tokenizer: out of memory");
    t2s_status st = T2S_OK;
    PCRE2_SIZE pos = 0;
    while (st == T2S_OK && pos < len) {
        int rc = pcre2_match(p->re, (PCRE2_SPTR)text, len, pos, 0, md, NULL);
        if (rc == PCRE2_ERROR_NOMATCH) break; /* only whitespace is left */
        if (rc < 0) { st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: PCRE2 match error %d", rc); break; }
        PCRE2_SIZE *ov = pcre2_get_ovector_pointer(md);
        size_t a = ov[0], b = ov[1];
        if (b <= a) { st = t2s_fail(T2S_E_RUNTIME, "clip tokenizer: empty pre-split match"); break; }
        st = piece(ctx, text + a, b - a);
        pos = b;
    }
    pcre2_match_data_free(md);
    return st;
}
