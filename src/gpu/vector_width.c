/* llvmpipe's vector width, chosen for the host CPU before the process's first Vulkan instance
 * (llvmpipe reads LP_NATIVE_VECTOR_WIDTH once, when it first builds a screen). Its own default is
 * 256 bits on any AVX CPU. On Zen 5 (AVX-512 on a 512-bit FP datapath) 512 bits ran the detail
 * step at the paper preset 0.82-0.92 of the 256-bit time and the colour-only demo level
 * (docs/performance.md, "The vector width"), so there the tool asks for 512. Where that was not
 * measured (Intel's AVX-512 cores, Zen 4's split 512-bit operations) llvmpipe keeps its default.
 * LP_NATIVE_VECTOR_WIDTH set by the user always wins. Other Vulkan drivers ignore the variable. */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>

#include "core/cpu.h"
#include "gpu/gpu.h"

static char choice[200];
static pthread_once_t choice_once = PTHREAD_ONCE_INIT;

static void choose(void)
{
    const char *set = getenv("LP_NATIVE_VECTOR_WIDTH");
    const t2s_cpu *c = t2s_cpu_get();
    if (set && *set) {
        snprintf(choice, sizeof choice, "%s bits (LP_NATIVE_VECTOR_WIDTH)", set);
    } else if (c->zen && c->avx512f && c->fp_datapath >= 512) {
        setenv("LP_NATIVE_VECTOR_WIDTH", "512", 0);
        snprintf(choice, sizeof choice,
                 "512 bits (chosen: AVX-512 on a 512-bit FP datapath, AMD family 0x%x; LP_NATIVE_VECTOR_WIDTH=256 for "
                 "llvmpipe's default)", c->family);
    } else {
        snprintf(choice, sizeof choice, "llvmpipe's default (%s)",
                 c->avx512f ? "AVX-512, but 512 bits is measured ahead only on Zen 5; LP_NATIVE_VECTOR_WIDTH=512 to try it"
                            : "no AVX-512");
    }
}

const char *gpu_choose_vector_width(void)
{
    pthread_once(&choice_once, choose);
    return choice;
}
