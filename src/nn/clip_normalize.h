/* CLIP's text normalisation (clip_normalize.c), the steps before the BPE pre-split: ftfy's
 * fix_text, html.unescape twice, whitespace collapsed and stripped, lower case. */
#ifndef T2S_NN_CLIP_NORMALIZE_H
#define T2S_NN_CLIP_NORMALIZE_H

#include "core/status.h"

/* The normalised text (steps 1-3 of clip_tokenizer.h) the pre-split sees; malloc'd,
 * NUL-terminated. T2S_E_INPUT when text is not valid UTF-8. */
t2s_status clip_normalize_text(const char *text, char **out);

#endif
