/* What the host CPU is, as far as lavapipe's code generation cares: llvmpipe compiles every shader
 * for this CPU, so its vector width and FP pipes bound what a kernel reaches (bench's ceiling row)
 * and which width llvmpipe is run at (gpu/vector_width.c). */
#ifndef T2S_CORE_CPU_H
#define T2S_CORE_CPU_H

typedef struct t2s_cpu {
    char vendor[16]; /* cpuid's vendor string ("AuthenticAMD", "GenuineIntel"); "" off x86-64 */
    int family;      /* x86 family, the extended family included (Zen 5: 0x1a); -1 off x86-64 */
    int avx512f;     /* the CPU has AVX-512F and the OS saves its registers */
    int fp_datapath; /* bits a core's FP pipe takes in one operation: 512 on Zen 5 and AVX-512 Intel,
                      * 256 on Zen 2-4 (Zen 4 splits 512-bit operations) and other AVX cores */
    int zen;         /* AMD family 0x17 or later: two FP multiply and two FP add pipes of their own */
} t2s_cpu;

/* The host CPU, read once (cpuid). */
const t2s_cpu *t2s_cpu_get(void);

#endif
