/* CLIP tokenizer files through clip_tokenizer_load. The first byte picks the format:
 *   0: Hugging Face: the rest up to the first NUL byte is vocab.json, after it merges.txt;
 *   1: OpenAI: the rest, gzip-compressed here, is bpe_simple_vocab_16e6.txt.gz (the text);
 *   2: the rest is the .txt.gz file as it is (the gzip layer itself).
 * A tokenizer that loads also encodes a fixed text, since the merges drive the BPE. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

#include "harness_util.h"
#include "nn/clip_tokenizer.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    int mode = data[0] % 3;
    data++, size--;
    char path[4200], other[4200];
    if (mode == 0) {
        snprintf(path, sizeof path, "%s/hf", fuzz_dir());
        mkdir(path, 0700);
        const uint8_t *nul = memchr(data, 0, size);
        size_t nv = nul ? (size_t)(nul - data) : size;
        fuzz_write("hf/vocab.json", data, nv, other, sizeof other);
        fuzz_write("hf/merges.txt", nul ? nul + 1 : data, nul ? size - nv - 1 : 0, other, sizeof other);
    } else if (mode == 1) {
        snprintf(path, sizeof path, "%s/merges.txt.gz", fuzz_dir());
        gzFile f = gzopen(path, "wb1");
        if (!f || (size && gzwrite(f, data, (unsigned)size) != (int)size) || gzclose(f) != Z_OK) abort();
    } else {
        fuzz_write("raw.txt.gz", data, size, path, sizeof path);
    }
    clip_tokenizer *tok;
    if (clip_tokenizer_load(path, &tok) == T2S_OK) {
        int32_t ids[CLIP_CONTEXT_LENGTH];
        int n;
        clip_tokenize(tok, "a photo of a cat's bed, 3 <|endoftext|>", ids, &n);
        clip_tokenizer_free(tok);
    }
    return 0;
}
