/* The CLIP byte-level BPE tokenizer, exactly as OpenAI's SimpleTokenizer (clip/simple_tokenizer.py)
 * encodes text for openai/clip-vit-base-patch32 (49,408 tokens, 48,894 merges, context 77).
 *
 * Text normalisation, in OpenAI's order (basic_clean, whitespace_clean, lower):
 *   1. the parts of ftfy.fix_text that apply to clean UTF-8 input: terminal escapes removed,
 *      C1 controls read as Windows-1252, Latin ligatures split (fi -> f i), full-width forms made
 *      half-width, curly quotes straightened, control characters removed, HTML entities unescaped
 *      (only when the text has no '<', as ftfy's "auto"), NFC normalisation (utf8proc).
 *      Not done: ftfy's mojibake repair (re-decoding text that was mis-decoded as Latin-1/cp1252).
 *   2. html.unescape twice (named entities of HTML 4 plus &apos;, numeric &#..; / &#x..; with
 *      Python's rules for invalid code points), strip.
 *   3. runs of Unicode whitespace -> one space, strip; full Unicode lower-casing (utf8proc, plus
 *      Python's special cases: U+0130 and final sigma).
 * Pre-split with the CLIP pattern (PCRE2, UTF + UCP, caseless):
 *   <\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d|[\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+
 * (the two special-token literals are part of OpenAI's pattern: typed literally they give the
 * special ids). Each piece: UTF-8 bytes -> byte-to-unicode symbols, "</w>" on the last symbol,
 * merges applied lowest rank first, each merge applied left to right to every occurrence.
 * Sequence: <|startoftext|> tokens... <|endoftext|>; longer than the context: cut to context
 * length with the end token kept last (the caller is told, and says so); the rest of ids[] is 0 (as OpenAI's
 * clip.tokenize pads). The text tower finds the end token as the argmax of the ids.
 *
 * Thread safety: a loaded tokenizer is read-only; clip_tokenize may run from several threads. */
#ifndef T2S_NN_CLIP_TOKENIZER_H
#define T2S_NN_CLIP_TOKENIZER_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "nn/clip_normalize.h" /* steps 1-3 */

#define CLIP_CONTEXT_LENGTH 77
#define CLIP_SOT_TOKEN 49406 /* <|startoftext|> in the CLIP vocabulary */
#define CLIP_EOT_TOKEN 49407 /* <|endoftext|> */

typedef struct clip_tokenizer clip_tokenizer;

/* path: a folder holding vocab.json + merges.txt (Hugging Face), or a folder holding
 * bpe_simple_vocab_16e6.txt.gz, or either file itself (vocab.json: merges.txt is taken from the
 * same folder; a .txt.gz file: the OpenAI merges list, vocabulary built from it as OpenAI does).
 * Errors name the file and the problem (bad JSON, a merge whose parts are not in the vocabulary,
 * a missing special token, ...). */
t2s_status clip_tokenizer_load(const char *path, clip_tokenizer **out);
void clip_tokenizer_free(clip_tokenizer *tok);

int clip_tokenizer_vocab_size(const clip_tokenizer *tok);
int clip_tokenizer_merge_count(const clip_tokenizer *tok);
int clip_tokenizer_sot(const clip_tokenizer *tok); /* id of <|startoftext|> */
int clip_tokenizer_eot(const clip_tokenizer *tok); /* id of <|endoftext|> */
/* The vocabulary string of a token as it appears in vocab.json (byte-to-unicode form, "</w>"
 * suffix), NUL-terminated; NULL when id is out of range. */
const char *clip_tokenizer_token_text(const clip_tokenizer *tok, int id);
/* Id of a vocabulary string (vocab.json form), or -1. */
int clip_tokenizer_token_id(const clip_tokenizer *tok, const char *text);
/* Rank (line index, 0-based) of the merge "a b", or -1. */
int clip_tokenizer_merge_rank(const clip_tokenizer *tok, const char *a, const char *b);

/* BPE ids of text without start/end tokens and without truncation. *ids is malloc'd (may be
 * NULL when *n is 0). */
t2s_status clip_encode(const clip_tokenizer *tok, const char *text, int32_t **ids, int *n);

/* ids[0..context) = <|startoftext|> tokens <|endoftext|>, zero padded; *n = used length (with the
 * two special tokens). context 0 means CLIP_CONTEXT_LENGTH; at least 2. *truncated (may be NULL):
 * 0, or when the text was cut its whole length in tokens (with the two special tokens, so more
 * than context). Nothing is printed: the app tells the user (app_warn_clip_cut). */
t2s_status clip_tokenize_ctx(const clip_tokenizer *tok, const char *text, int context, int32_t *ids,
                             int *n, int *truncated);
/* clip.cpp-style shorthand for the 77-token context. */
t2s_status clip_tokenize(const clip_tokenizer *tok, const char *text, int32_t ids[CLIP_CONTEXT_LENGTH],
                         int *n);

enum {
    CLIP_DECODE_SKIP_SPECIAL = 1 /* leave out <|startoftext|>, <|endoftext|> and padding zeros after it */
};
/* Text of ids as OpenAI's decode: token strings joined, mapped back to bytes, "</w>" -> " ",
 * UTF-8 decoded with invalid sequences replaced by U+FFFD. *out malloc'd, NUL-terminated.
 * T2S_E_INPUT for an id outside the vocabulary. */
t2s_status clip_detokenize(const clip_tokenizer *tok, const int32_t *ids, int n, int flags, char **out);

#endif
