/* text2scene tokenize: CLIP BPE ids of one or more texts (what the text tower will see). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "app/app.h"
#include "app/clip_locate.h"
#include "app/progress.h"
#include "core/json_alloc.h"
#include "nn/clip_tokenizer.h"

static const char *usage_text =
    "usage: text2scene tokenize [--vocab PATH] [--json] [--tokens] TEXT...\n"
    "  Prints the CLIP token ids of each TEXT (one line each): <|startoftext|> ... <|endoftext|>,\n"
    "  at most 77 ids (longer texts are cut, keeping the end token, with a warning).\n"
    "  --vocab PATH  a folder with vocab.json + merges.txt (e.g. the CLIP model folder), a folder\n"
    "                with bpe_simple_vocab_16e6.txt.gz, or that .txt.gz file; default: $T2S_CLIP, else the\n"
    "                CLIP folder tools/get-clip.sh fills (~/.local/share/text2scene/clip-vit-base-patch32)\n"
    "  --tokens      also print the token strings (vocab.json spelling, </w> ends a word)\n"
    "  --json        one JSON object: {\"texts\": [{\"text\", \"ids\", \"tokens\", \"truncated\"}, ...]}\n";

int cmd_tokenize(int argc, char **argv)
{
    const char *vocab = NULL;
    int json = 0, tokens = 0;
    app_opt opts[] = {{"vocab", 1, &vocab, NULL}, {"json", 0, NULL, &json}, {"tokens", 0, NULL, &tokens}};
    enum { MAX_TEXTS = 1024 };
    static const char *texts[MAX_TEXTS];
    int n_texts;
    int rc = app_parse("tokenize", argc, argv, opts, 3, texts, &n_texts, MAX_TEXTS, usage_text);
    if (rc) return rc < 0 ? EXIT_OK : rc;
    app_clip_location loc;
    app_clip_locate(vocab, &loc);
    if (loc.source == APP_CLIP_NONE)
        return app_usage_error("tokenize", "no vocabulary: give --vocab PATH, set T2S_CLIP or run tools/get-clip.sh");
    vocab = loc.dir;
    if (n_texts == 0) return app_usage_error("tokenize", "no TEXT given");

    clip_tokenizer *tok;
    t2s_status s = clip_tokenizer_load(vocab, &tok);
    if (s != T2S_OK) return app_fail("tokenize", s);
    /* tokenize everything first: a bad text fails before anything is printed */
    int32_t(*ids)[CLIP_CONTEXT_LENGTH] = malloc((size_t)n_texts * sizeof *ids);
    int *lens = malloc((size_t)n_texts * sizeof *lens), *cut = malloc((size_t)n_texts * sizeof *cut);
    if (!ids || !lens || !cut) {
        fprintf(stderr, "text2scene tokenize: out of memory\n");
        rc = EXIT_FAIL;
        goto done;
    }
    for (int i = 0; i < n_texts; i++) {
        s = clip_tokenize_ctx(tok, texts[i], CLIP_CONTEXT_LENGTH, ids[i], &lens[i], &cut[i]);
        if (s != T2S_OK) {
            fprintf(stderr, "text2scene tokenize: text %d: %s\n", i + 1, t2s_last_error());
            rc = EXIT_FAIL;
            goto done;
        }
        int again = 0; /* once per distinct text */
        for (int j = 0; cut[i] && j < i && !again; j++) again = !strcmp(texts[j], texts[i]);
        if (cut[i] && !again) app_warn_clip_cut(NULL, texts[i], cut[i], lens[i]);
    }
    if (json) {
        cJSON *root = cJSON_CreateObject(), *list = cJSON_AddArrayToObject(root, "texts");
        for (int i = 0; i < n_texts; i++) {
            cJSON *t = t2s_json_append(list, cJSON_CreateObject());
            cJSON_AddStringToObject(t, "text", texts[i]);
            cJSON *jids = cJSON_AddArrayToObject(t, "ids");
            for (int k = 0; k < lens[i]; k++) t2s_json_append(jids, cJSON_CreateNumber(ids[i][k]));
            if (tokens) {
                cJSON *jt = cJSON_AddArrayToObject(t, "tokens");
                for (int k = 0; k < lens[i]; k++)
                    t2s_json_append(jt, cJSON_CreateString(clip_tokenizer_token_text(tok, ids[i][k])));
            }
            cJSON_AddBoolToObject(t, "truncated", cut[i] != 0);
        }
        s = app_json_print(root);
        if (s != T2S_OK) {
            rc = app_fail("tokenize", s);
            goto done;
        }
    }
    for (int i = 0; i < n_texts && !json; i++) {
        for (int k = 0; k < lens[i]; k++) printf("%s%d", k ? " " : "", (int)ids[i][k]);
        printf("\n");
        if (tokens) {
            for (int k = 0; k < lens[i]; k++) printf("%s%s", k ? " " : "", clip_tokenizer_token_text(tok, ids[i][k]));
            printf("\n");
        }
    }
    rc = fflush(stdout) == 0 ? EXIT_OK : EXIT_FAIL;
done:
    free(ids);
    free(lens);
    free(cut);
    clip_tokenizer_free(tok);
    return rc;
}
