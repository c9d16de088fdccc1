// HistoGAN RGB-uv histogram constants and the per-pixel colour transform, shared by the
// histogram-loss shaders (src/style/loss/hist.h documents the formula). Must match src/style/loss/hist_ref.c.
#define HIST_BINS 64
#define HIST_CHUNK_PX 1024u           // pixels per partial histogram (src/style/loss/hist.c HIST_CHUNK)
#define HIST_EPS 1e-6
#define HIST_LO (-3.0)
#define HIST_STEP (6.0 / 63.0)          // bin centres c_i = -3 + i*6/63, i = 0..63 (ends included)
#define HIST_INV_SIGMA2 2500.0          // sigma = 0.02

float hist_centre(int i) { return float(HIST_LO) + float(i) * float(HIST_STEP); }
// Inverse-quadratic kernel k(d) = 1/(1+(d/sigma)^2).
float hist_k(float d) { return 1.0 / (1.0 + d * d * float(HIST_INV_SIGMA2)); }

// Log-chroma coordinates of a pixel (already clamped to [0,1]): uv[c] = (u_c, v_c) with
// R: (lR-lG, lR-lB), G: (lG-lR, lG-lB), B: (lB-lR, lB-lG), l* = log(x + eps).
void hist_uv(vec3 rgb, out vec2 uv[3])
{
    vec3 l = log(rgb + vec3(HIST_EPS));
    uv[0] = vec2(l.r - l.g, l.r - l.b);
    uv[1] = vec2(l.g - l.r, l.g - l.b);
    uv[2] = vec2(l.b - l.r, l.b - l.g);
}
