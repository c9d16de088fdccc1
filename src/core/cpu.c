#include "core/cpu.h"

#include <pthread.h>
#include <string.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <cpuid.h>

static void read_cpu(t2s_cpu *c)
{
    unsigned a, b, cx, d;
    if (!__get_cpuid(0, &a, &b, &cx, &d)) return;
    memcpy(c->vendor, &b, 4), memcpy(c->vendor + 4, &d, 4), memcpy(c->vendor + 8, &cx, 4);
    c->vendor[12] = 0;
    if (__get_cpuid(1, &a, &b, &cx, &d)) {
        unsigned base = (a >> 8) & 0xf, ext = (a >> 20) & 0xff;
        c->family = (int)(base == 0xf ? base + ext : base);
    }
    __builtin_cpu_init();
    c->avx512f = __builtin_cpu_supports("avx512f") != 0; /* checks the OS's XSAVE state too */
    c->zen = !strcmp(c->vendor, "AuthenticAMD") && c->family >= 0x17;
    c->fp_datapath = c->zen ? (c->family >= 0x1a ? 512 : 256) : (c->avx512f ? 512 : 256);
}
#else
static void read_cpu(t2s_cpu *c) { (void)c; }
#endif

static t2s_cpu cpu = {.vendor = "", .family = -1, .avx512f = 0, .fp_datapath = 128, .zen = 0};
static pthread_once_t cpu_once = PTHREAD_ONCE_INIT;

static void read_once(void) { read_cpu(&cpu); }

const t2s_cpu *t2s_cpu_get(void)
{
    pthread_once(&cpu_once, read_once);
    return &cpu;
}
