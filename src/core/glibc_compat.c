/* Bundle builds only (T2S_BUNDLE, tools/bundle.cmake): Debian 12's static libstdc++ reaches
 * arc4random (glibc 2.36) from std::random_device, which nothing here calls; this definition,
 * which the link asks for first (-Wl,--undefined=arc4random), keeps a bundle runnable on
 * glibc 2.34 and 2.35 (RHEL 9, Ubuntu 22.04). */
#if defined(T2S_BUNDLE)
#include <stdint.h>
#include <sys/random.h>

uint32_t arc4random(void)
{
    uint32_t v;
    while (getrandom(&v, sizeof v, 0) != (ssize_t)sizeof v) {
    }
    return v;
}
#else
typedef int t2s_glibc_compat_unused; /* (an empty file is not ISO C) */
#endif
