/* The CLIP tokenizer's private parts, shared by its files (public API: clip_tokenizer.h):
 *   text side:  clip_normalize.c (steps 1-3), clip_tokenizer_presplit.c (the pre-split pattern)
 *   BPE side:   clip_tokenizer_vocab.c (token strings <-> ids, merge pairs, byte symbols),
 *               clip_tokenizer.c (loading the vocabulary and merges files),
 *               clip_tokenizer_bpe.c (encoding the pieces, the context, decoding) */
#ifndef T2S_NN_CLIP_TOKENIZER_INTERNAL_H
#define T2S_NN_CLIP_TOKENIZER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "core/hmap.h"
#include "core/status.h"
#include "nn/clip_tokenizer.h"

/* ------------------------------------------------------------------------------------------ */
/* The pre-split (clip_tokenizer_presplit.c)                                                   */

typedef struct clip_presplit clip_presplit; /* the compiled pattern; read-only once made */

t2s_status clip_presplit_new(clip_presplit **out);
void clip_presplit_free(clip_presplit *p);
/* Calls piece(ctx, start, length) for each match of the pattern in text[0..len), in order;
 * stops at the first status other than T2S_OK and returns it. */
typedef t2s_status (*clip_piece_fn)(void *ctx, const char *piece, size_t n);
t2s_status clip_presplit_each(const clip_presplit *p, const char *text, size_t len, clip_piece_fn piece, void *ctx);

/* ------------------------------------------------------------------------------------------ */
/* The tables (clip_tokenizer_vocab.c)                                                         */

typedef struct clip_pair {
    int32_t rank, merged; /* merge rank (line index), id of the merged token */
} clip_pair;

struct clip_tokenizer {
    int n_vocab, n_merges;
    char *strings;       /* all token strings, NUL-separated */
    size_t strings_size, strings_cap;
    size_t *offset;      /* offset[id] into strings */
    t2s_hmap ids;        /* token string -> id */
    t2s_hmap pair_ids;   /* (a, b) symbol ids -> index in pairs */
    clip_pair *pairs;
    size_t n_pairs;
    int32_t byte_id[256], byte_eow_id[256]; /* the initial symbols of every byte */
    int sot, eot;
    clip_presplit *presplit;
};

/* GPT-2/CLIP bytes_to_unicode: printable Latin-1 bytes map to themselves, the rest to 256+n.
 * order[i] is the byte of the i-th table entry (the order of the OpenAI base vocabulary). */
void clip_byte_unicode_table(int32_t enc[256], uint8_t order[256]);

/* n vocabulary entries, ids 0..n-1 (strings set by clip_vocab_add). 0 when out of memory. */
int clip_vocab_alloc(clip_tokenizer *t, int n);
/* Set the string of id (ids are assigned by the caller; the last definition of a string wins
 * the string -> id map, as a Python dict built from the same list would). 0 when out of memory. */
int clip_vocab_add(clip_tokenizer *t, int32_t id, const char *s, size_t n);
/* Id of the string s[0..n), or -1. */
int32_t clip_vocab_find(const clip_tokenizer *t, const char *s, size_t n);
/* The special tokens and every byte's initial symbols (with and without "</w>"), which the
 * vocabulary must hold; errors name path. */
t2s_status clip_vocab_find_specials(clip_tokenizer *t, const char *path);

/* A merges line "a b": split at the single space; 0 when the line is not one. */
int clip_split_merge(const char *line, size_t n, size_t *sp);
/* Register the merges lines[0..count) (line numbers from first_line_no, for errors naming
 * path); their parts and the merged token must be in the vocabulary. */
t2s_status clip_vocab_add_merges(clip_tokenizer *t, const char *path, char **lines, size_t *lens, int count,
                                 int first_line_no);
/* The merge of symbols (a, b), or NULL. */
const clip_pair *clip_pair_get(const clip_tokenizer *t, int32_t a, int32_t b);

#endif
