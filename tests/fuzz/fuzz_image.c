/* Image files through the image adapter (OpenImageIO, from memory): t2s_image_load_memory,
 * then the CLIP preprocessing every target image goes through. */
#include "harness_util.h"
#include "io/image.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_dir(); /* quiet log */
    t2s_image img;
    if (t2s_image_load_memory(data, size, "fuzz-input", &img) == T2S_OK) {
        t2s_image small;
        if (t2s_image_clip_preprocess(&img, 8, &small) == T2S_OK) t2s_image_free(&small);
        t2s_image_free(&img);
    }
    return 0;
}
