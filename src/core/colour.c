#include "core/colour.h"

#include <math.h>

void t2s_linear_to_lab(const float rgb[3], float lab[3])
{
    double r = rgb[0] < 0 ? 0 : rgb[0], g = rgb[1] < 0 ? 0 : rgb[1], b = rgb[2] < 0 ? 0 : rgb[2];
    double X = 0.4124564 * r + 0.3575761 * g + 0.1804375 * b;
    double Y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
    double Z = 0.0193339 * r + 0.1191920 * g + 0.9503041 * b;
    double xyz[3] = {X / 0.95047, Y / 1.0, Z / 1.08883};
    double f[3];
    for (int i = 0; i < 3; i++) {
        double t = xyz[i];
        f[i] = t > 216.0 / 24389.0 ? cbrt(t) : (24389.0 / 27.0 * t + 16.0) / 116.0;
    }
    lab[0] = (float)(116.0 * f[1] - 16.0);
    lab[1] = (float)(500.0 * (f[0] - f[1]));
    lab[2] = (float)(200.0 * (f[1] - f[2]));
}

float t2s_delta_e76(const float a[3], const float b[3])
{
    float la[3], lb[3];
    t2s_linear_to_lab(a, la);
    t2s_linear_to_lab(b, lb);
    float d0 = la[0] - lb[0], d1 = la[1] - lb[1], d2 = la[2] - lb[2];
    return sqrtf(d0 * d0 + d1 * d1 + d2 * d2);
}

void t2s_distinct_colour(unsigned i, float rgb[3])
{
    double h = fmod(0.13 + i * 0.618033988749895, 1.0) * 6.0, s = 0.65, v = (i & 1) ? 0.95 : 0.75;
    int k = (int)h;
    double f = h - k, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
    double r, g, b;
    switch (k % 6) {
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
    }
    double c[3] = {r, g, b};
    for (int j = 0; j < 3; j++)
        rgb[j] = (float)(c[j] <= 0.04045 ? c[j] / 12.92 : pow((c[j] + 0.055) / 1.055, 2.4));
}
