/* CLIP reference: see clip_ref.h. Rows are tokens; every matrix is row-major.
 * Loop order: a linear layer walks each weight row once and applies it to all tokens (the
 * weights are the big operand: 2.4-9.4 MB per matrix at ViT-B/32 size, the activations of
 * 50 tokens fit in cache). */
#include "nn/clip_ref.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>


/* ------------------------------------------------------------------------------------------ */
/* Building blocks                                                                             */

/* sum_i w[i] x_r[i] for R rows at once, in double, each split over 4 interleaved partial sums
 * (independent chains the compiler can vectorise; the order differs from a plain loop only at
 * double rounding level). */
static inline void dot_rows(const float *w, const float *const *x, int R, int in, double *out)
{
    double s[4][4] = {{0}};
    int i = 0;
    if (R == 4) {
        for (; i + 4 <= in; i += 4)
            for (int r = 0; r < 4; r++)
                for (int l = 0; l < 4; l++) s[r][l] += (double)w[i + l] * x[r][i + l];
    } else {
        for (; i + 4 <= in; i += 4)
            for (int r = 0; r < R; r++)
                for (int l = 0; l < 4; l++) s[r][l] += (double)w[i + l] * x[r][i + l];
    }
    for (int r = 0; r < R; r++) {
        double tail = 0;
        for (int k = i; k < in; k++) tail += (double)w[k] * x[r][k];
        out[r] = ((s[r][0] + s[r][1]) + (s[r][2] + s[r][3])) + tail;
    }
}

/* y[t][o] = b[o] + sum_i W[o][i] x[t][i] for t < T; W is [out][in]; b may be NULL. */
static void linear(const float *W, const float *b, const float *x, int T, int in, int out, float *y)
{
    for (int o = 0; o < out; o++) {
        const float *w = W + (size_t)o * in;
        double bias = b ? b[o] : 0.0;
        for (int t = 0; t < T; t += 4) { /* four tokens share each weight load */
            int R = T - t < 4 ? T - t : 4;
            const float *xr[4];
            double acc[4];
            for (int r = 0; r < R; r++) xr[r] = x + (size_t)(t + r) * in;
            dot_rows(w, xr, R, in, acc);
            for (int r = 0; r < R; r++) y[(size_t)(t + r) * out + o] = (float)(acc[r] + bias);
        }
    }
}

/* dx[t][i] = sum_o dy[t][o] W[o][i] (the input gradient of a linear layer; weights frozen).
 * acc: T*in doubles of scratch. Four weight rows at a time, so each pass over an accumulator
 * row does four multiply-adds per element instead of one. */
static void linear_backward(const float *W, const float *dy, int T, int in, int out, float *dx, double *acc)
{
    memset(acc, 0, (size_t)T * in * sizeof *acc);
    int o = 0;
    for (; o + 4 <= out; o += 4) {
        const float *w0 = W + (size_t)o * in, *w1 = w0 + in, *w2 = w1 + in, *w3 = w2 + in;
        for (int t = 0; t < T; t++) {
            const float *g = dy + (size_t)t * out + o;
            double g0 = g[0], g1 = g[1], g2 = g[2], g3 = g[3];
            if (g0 == 0 && g1 == 0 && g2 == 0 && g3 == 0) continue;
            double *a = acc + (size_t)t * in;
            for (int i = 0; i < in; i++) a[i] += (g0 * w0[i] + g1 * w1[i]) + (g2 * w2[i] + g3 * w3[i]);
        }
    }
    for (; o < out; o++) {
        const float *w = W + (size_t)o * in;
        for (int t = 0; t < T; t++) {
            double g = dy[(size_t)t * out + o];
            double *a = acc + (size_t)t * in;
            for (int i = 0; i < in; i++) a[i] += g * w[i];
        }
    }
    for (size_t k = 0; k < (size_t)T * in; k++) dx[k] = (float)acc[k];
}

/* Layer norm of each row: y = xhat * g + b, xhat = (x - mean) * rstd. xhat/rstd (may be NULL)
 * are kept for the backward. */
static void layer_norm(const float *x, int T, int w, const float *g, const float *b, float eps, float *y, float *xhat,
                       float *rstd)
{
    for (int t = 0; t < T; t++) {
        const float *xt = x + (size_t)t * w;
        double mean = 0, var = 0;
        for (int i = 0; i < w; i++) mean += xt[i];
        mean /= w;
        for (int i = 0; i < w; i++) var += (xt[i] - mean) * (xt[i] - mean);
        var /= w;
        double r = 1.0 / sqrt(var + (double)eps);
        for (int i = 0; i < w; i++) {
            double h = (xt[i] - mean) * r;
            if (xhat) xhat[(size_t)t * w + i] = (float)h;
            y[(size_t)t * w + i] = (float)(h * g[i] + b[i]);
        }
        if (rstd) rstd[t] = (float)r;
    }
}

/* dx = rstd * (dxhat - mean(dxhat) - xhat * mean(dxhat * xhat)), dxhat = dy * g; dx += that
 * when accumulate. */
static void layer_norm_backward(const float *dy, const float *xhat, const float *rstd, const float *g, int T, int w,
                                float *dx, int accumulate)
{
    for (int t = 0; t < T; t++) {
        const float *d = dy + (size_t)t * w, *h = xhat + (size_t)t * w;
        double m1 = 0, m2 = 0;
        for (int i = 0; i < w; i++) {
            double dh = (double)d[i] * g[i];
            m1 += dh;
            m2 += dh * h[i];
        }
        m1 /= w;
        m2 /= w;
        for (int i = 0; i < w; i++) {
            double v = rstd[t] * ((double)d[i] * g[i] - m1 - h[i] * m2);
            float *o = dx + (size_t)t * w + i;
            *o = accumulate ? (float)(*o + v) : (float)v;
        }
    }
}

static double act_f(clip_act a, double x)
{
    if (a == CLIP_ACT_GELU) return 0.5 * x * (1.0 + erf(x * 0.70710678118654752440));
    return x / (1.0 + exp(-1.702 * x)); /* QuickGELU: x * sigmoid(1.702 x) */
}

static double act_df(clip_act a, double x)
{
    if (a == CLIP_ACT_GELU) return 0.5 * (1.0 + erf(x * 0.70710678118654752440)) + x * exp(-0.5 * x * x) * 0.3989422804014327;
    double s = 1.0 / (1.0 + exp(-1.702 * x));
    return s + 1.702 * x * s * (1.0 - s);
}

/* Multi-head attention core on packed qkv rows ([T][3w]: q | k | v): o[t][h*d..] = softmax_j
 * (q_t . k_j / sqrt d) v_j over j <= t when causal, else all j. p: [heads][T][T] probabilities
 * (may be NULL). */
static void attention(const float *qkv, int T, int w, int heads, int causal, float *p, float *o, double *scores)
{
    int d = w / heads;
    double scale = 1.0 / sqrt((double)d);
    for (int h = 0; h < heads; h++) {
        for (int i = 0; i < T; i++) {
            const float *q = qkv + (size_t)i * 3 * w + h * d;
            int n = causal ? i + 1 : T;
            double mx = -INFINITY;
            for (int j = 0; j < n; j++) {
                const float *k = qkv + (size_t)j * 3 * w + w + h * d;
                double s = 0;
                for (int c = 0; c < d; c++) s += (double)q[c] * k[c];
                scores[j] = s * scale;
                if (scores[j] > mx) mx = scores[j];
            }
            double sum = 0;
            for (int j = 0; j < n; j++) {
                scores[j] = exp(scores[j] - mx);
                sum += scores[j];
            }
            double acc[1024]; /* d <= 1024: checked by check_heads */
            for (int c = 0; c < d; c++) acc[c] = 0;
            for (int j = 0; j < n; j++) {
                double pj = scores[j] / sum;
                if (p) p[((size_t)h * T + i) * T + j] = (float)pj;
                const float *v = qkv + (size_t)j * 3 * w + 2 * w + h * d;
                for (int c = 0; c < d; c++) acc[c] += pj * v[c];
            }
            if (p)
                for (int j = n; j < T; j++) p[((size_t)h * T + i) * T + j] = 0;
            for (int c = 0; c < d; c++) o[(size_t)i * w + h * d + c] = (float)acc[c];
        }
    }
}

/* Backward of attention (no mask) given its probabilities: dqkv [T][3w] from do [T][w]. */
static void attention_backward(const float *qkv, const float *p, const float *dout, int T, int w, int heads, float *dqkv,
                               double *dp, double *acc)
{
    int d = w / heads;
    double scale = 1.0 / sqrt((double)d);
    /* acc: [T][3w] doubles */
    memset(acc, 0, (size_t)T * 3 * w * sizeof *acc);
    for (int h = 0; h < heads; h++) {
        for (int i = 0; i < T; i++) {
            const float *pi = p + ((size_t)h * T + i) * T;
            const float *doi = dout + (size_t)i * w + h * d;
            double dot = 0;
            for (int j = 0; j < T; j++) {
                const float *v = qkv + (size_t)j * 3 * w + 2 * w + h * d;
                double s = 0;
                for (int c = 0; c < d; c++) s += (double)doi[c] * v[c];
                dp[j] = s;
                dot += pi[j] * s;
                double *dv = acc + (size_t)j * 3 * w + 2 * w + h * d;
                for (int c = 0; c < d; c++) dv[c] += (double)pi[j] * doi[c];
            }
            const float *qi = qkv + (size_t)i * 3 * w + h * d;
            double *dqi = acc + (size_t)i * 3 * w + h * d;
            for (int j = 0; j < T; j++) {
                double ds = pi[j] * (dp[j] - dot) * scale;
                if (ds == 0) continue;
                const float *kj = qkv + (size_t)j * 3 * w + w + h * d;
                double *dkj = acc + (size_t)j * 3 * w + w + h * d;
                for (int c = 0; c < d; c++) {
                    dqi[c] += ds * kj[c];
                    dkj[c] += ds * qi[c];
                }
            }
        }
    }
    for (size_t k = 0; k < (size_t)T * 3 * w; k++) dqkv[k] = (float)acc[k];
}

/* ------------------------------------------------------------------------------------------ */
/* One transformer layer                                                                       */

typedef struct layer_tape {
    float *x;          /* [T][w] input residual stream */
    float *xhat1, *rstd1;
    float *qkv;        /* [T][3w] */
    float *p;          /* [heads][T][T] */
    float *xhat2, *rstd2;
    float *pre;        /* [T][mlp] fc1 output before the activation */
} layer_tape;

typedef struct scratch {
    float *a, *b, *qkv, *hid; /* [T][w], [T][w], [T][3w], [T][mlp] */
    double *scores;           /* [T] */
    double *acc;              /* [T][max(3w, mlp)] */
} scratch;

/* x (T x w) in place through one pre-LN block; tape (may be NULL) keeps what backward needs. */
static void layer_forward(const clip_layer *L, const clip_tower_config *c, int T, int causal, float *x, scratch *s,
                          layer_tape *tp)
{
    int w = c->width, f = c->mlp;
    float *qkv = tp ? tp->qkv : s->qkv;
    if (tp) memcpy(tp->x, x, (size_t)T * w * sizeof *x);
    layer_norm(x, T, w, L->ln1_w, L->ln1_b, c->ln_eps, s->a, tp ? tp->xhat1 : NULL, tp ? tp->rstd1 : NULL);
    linear(L->qkv_w, L->qkv_b, s->a, T, w, 3 * w, qkv);
    attention(qkv, T, w, c->heads, causal, tp ? tp->p : NULL, s->b, s->scores);
    linear(L->out_w, L->out_b, s->b, T, w, w, s->a);
    for (size_t k = 0; k < (size_t)T * w; k++) x[k] += s->a[k];
    layer_norm(x, T, w, L->ln2_w, L->ln2_b, c->ln_eps, s->a, tp ? tp->xhat2 : NULL, tp ? tp->rstd2 : NULL);
    float *pre = tp ? tp->pre : s->hid;
    linear(L->fc1_w, L->fc1_b, s->a, T, w, f, pre);
    for (size_t k = 0; k < (size_t)T * f; k++) s->hid[k] = (float)act_f(c->act, pre[k]);
    linear(L->fc2_w, L->fc2_b, s->hid, T, f, w, s->a);
    for (size_t k = 0; k < (size_t)T * w; k++) x[k] += s->a[k];
}

/* dx (T x w) in place: gradient at the layer output -> at its input. */
static void layer_backward(const clip_layer *L, const clip_tower_config *c, int T, const layer_tape *tp, float *dx,
                           scratch *s)
{
    int w = c->width, f = c->mlp;
    /* MLP branch: dx += LN2'(fc1'(act'(fc2'(dx)))) */
    linear_backward(L->fc2_w, dx, T, f, w, s->hid, s->acc);
    for (size_t k = 0; k < (size_t)T * f; k++) s->hid[k] = (float)(s->hid[k] * act_df(c->act, tp->pre[k]));
    linear_backward(L->fc1_w, s->hid, T, w, f, s->a, s->acc);
    layer_norm_backward(s->a, tp->xhat2, tp->rstd2, L->ln2_w, T, w, dx, 1);
    /* attention branch */
    linear_backward(L->out_w, dx, T, w, w, s->b, s->acc);
    attention_backward(tp->qkv, tp->p, s->b, T, w, c->heads, s->qkv, s->scores, s->acc);
    linear_backward(L->qkv_w, s->qkv, T, w, 3 * w, s->a, s->acc);
    layer_norm_backward(s->a, tp->xhat1, tp->rstd1, L->ln1_w, T, w, dx, 1);
}

static int scratch_alloc(scratch *s, int T, int w, int f)
{
    int wide = 3 * w > f ? 3 * w : f;
    s->a = malloc((size_t)T * w * sizeof(float));
    s->b = malloc((size_t)T * w * sizeof(float));
    s->qkv = malloc((size_t)T * 3 * w * sizeof(float));
    s->hid = malloc((size_t)T * f * sizeof(float));
    s->scores = malloc((size_t)T * sizeof(double));
    s->acc = malloc((size_t)T * wide * sizeof(double));
    return s->a && s->b && s->qkv && s->hid && s->scores && s->acc;
}

static void scratch_free(scratch *s)
{
    free(s->a);
    free(s->b);
    free(s->qkv);
    free(s->hid);
    free(s->scores);
    free(s->acc);
}

static t2s_status check_heads(const clip_tower_config *c)
{
    if (c->width / c->heads > 1024) return t2s_fail(T2S_E_INPUT, "CLIP reference: head width %d > 1024", c->width / c->heads);
    return T2S_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Text tower                                                                                  */

t2s_status clip_ref_text(const clip_model *m, const int32_t *ids, int n, float *emb)
{
    const clip_config *g = &m->cfg;
    const clip_tower_config *c = &g->text;
    if (n < 1 || n > g->context) return t2s_fail(T2S_E_USAGE, "CLIP text: %d ids, the model takes 1..%d", n, g->context);
    int eot = 0;
    for (int t = 0; t < n; t++) {
        if (ids[t] < 0 || ids[t] >= g->vocab_size)
            return t2s_fail(T2S_E_INPUT, "CLIP text: token id %d at position %d is outside the vocabulary (%d)", (int)ids[t], t, g->vocab_size);
        if (ids[t] > ids[eot]) eot = t;
    }
    T2S_TRY(check_heads(c));
    int T = eot + 1, w = c->width;
    float *x = malloc((size_t)T * w * sizeof *x);
    scratch s;
    int ok = x && scratch_alloc(&s, T, w, c->mlp);
    if (!ok) {
        free(x);
        if (x) scratch_free(&s);
        return t2s_fail(T2S_E_RUNTIME, "CLIP text: out of memory");
    }
    for (int t = 0; t < T; t++)
        for (int i = 0; i < w; i++)
            x[(size_t)t * w + i] = m->token_embedding[(size_t)ids[t] * w + i] + m->text_pos_embedding[(size_t)t * w + i];
    for (int l = 0; l < c->layers; l++) layer_forward(&m->text_layers[l], c, T, 1, x, &s, NULL);
    layer_norm(x + (size_t)eot * w, 1, w, m->final_ln_w, m->final_ln_b, c->ln_eps, s.a, NULL, NULL);
    linear(m->text_projection, NULL, s.a, 1, w, g->proj_dim, emb);
    free(x);
    scratch_free(&s);
    return T2S_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* Image tower                                                                                 */

struct clip_ref_tape {
    int T, w, layers;
    float *mem;         /* everything below */
    float *xhat0, *rstd0;         /* pre-LN */
    layer_tape *lt;               /* [layers] */
    float *x_final;               /* [T][w] output of the last layer */
    float *xhat_post, *rstd_post; /* post-LN of token 0 */
    float *post;                  /* [w] post-LN output of token 0 */
};

void clip_ref_tape_free(clip_ref_tape *t)
{
    if (!t) return;
    free(t->mem);
    free(t->lt);
    free(t);
}

static clip_ref_tape *tape_alloc(const clip_config *g, int T)
{
    const clip_tower_config *c = &g->vision;
    int w = c->width, f = c->mlp, H = c->heads, L = c->layers;
    size_t per_layer = (size_t)T * w * 3 + 2 * (size_t)T + (size_t)T * 3 * w + (size_t)H * T * T + (size_t)T * f;
    size_t n = (size_t)T * w + T + (size_t)L * per_layer + (size_t)T * w + 3 * (size_t)w + 1;
    clip_ref_tape *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    t->mem = malloc(n * sizeof(float));
    t->lt = calloc((size_t)L, sizeof *t->lt);
    if (!t->mem || !t->lt) { clip_ref_tape_free(t); return NULL; }
    t->T = T;
    t->w = w;
    t->layers = L;
    float *q = t->mem;
#define TAKE(p, count) do { (p) = q; q += (count); } while (0)
    TAKE(t->xhat0, (size_t)T * w);
    TAKE(t->rstd0, T);
    for (int l = 0; l < L; l++) {
        layer_tape *lt = &t->lt[l];
        TAKE(lt->x, (size_t)T * w);
        TAKE(lt->xhat1, (size_t)T * w);
        TAKE(lt->rstd1, T);
        TAKE(lt->qkv, (size_t)T * 3 * w);
        TAKE(lt->p, (size_t)H * T * T);
        TAKE(lt->xhat2, (size_t)T * w);
        TAKE(lt->rstd2, T);
        TAKE(lt->pre, (size_t)T * f);
    }
    TAKE(t->x_final, (size_t)T * w);
    TAKE(t->xhat_post, w);
    TAKE(t->post, w);
    TAKE(t->rstd_post, 1);
#undef TAKE
    (void)n;
    return t;
}

const float *clip_ref_tape_hidden(const clip_ref_tape *t, int l)
{
    if (!t || l < 0 || l > t->layers) return NULL;
    return l == t->layers ? t->x_final : t->lt[l].x;
}

int clip_ref_tape_tokens(const clip_ref_tape *t) { return t ? t->T : 0; }

/* Patch i of the normalised image as a [3][p][p] vector. */
static void extract_patch(const float *pixels, int S, int p, int i, float *out)
{
    int gx = S / p, py0 = (i / gx) * p, px0 = (i % gx) * p;
    for (int ch = 0; ch < 3; ch++)
        for (int y = 0; y < p; y++)
            for (int x = 0; x < p; x++) {
                float v = pixels[((size_t)ch * S + py0 + y) * S + px0 + x];
                out[((size_t)ch * p + y) * p + x] = (v - CLIP_PIXEL_MEAN[ch]) / CLIP_PIXEL_STD[ch];
            }
}

t2s_status clip_ref_image(const clip_model *m, const float *pixels, float *emb, clip_ref_tape **tape_out)
{
    if (tape_out) *tape_out = NULL;
    const clip_config *g = &m->cfg;
    const clip_tower_config *c = &g->vision;
    T2S_TRY(check_heads(c));
    int S = g->image_size, p = g->patch_size, np = clip_config_patches(g), T = np + 1, w = c->width, K = 3 * p * p;
    float *x = malloc((size_t)T * w * sizeof *x), *patches = malloc((size_t)np * K * sizeof *patches);
    scratch s;
    int have_s = scratch_alloc(&s, T, w, c->mlp);
    clip_ref_tape *tp = tape_out ? tape_alloc(g, T) : NULL;
    if (!x || !patches || !have_s || (tape_out && !tp)) {
        free(x);
        free(patches);
        scratch_free(&s);
        clip_ref_tape_free(tp);
        return t2s_fail(T2S_E_RUNTIME, "CLIP image: out of memory");
    }
    /* patch embedding: a stride-p convolution without bias = one matmul over the patches */
    for (int i = 0; i < np; i++) extract_patch(pixels, S, p, i, patches + (size_t)i * K);
    linear(m->patch_embedding, NULL, patches, np, K, w, x + w);
    memcpy(x, m->class_embedding, (size_t)w * sizeof *x);
    for (size_t k = 0; k < (size_t)T * w; k++) x[k] += m->vision_pos_embedding[k];
    layer_norm(x, T, w, m->pre_ln_w, m->pre_ln_b, c->ln_eps, x, tp ? tp->xhat0 : NULL, tp ? tp->rstd0 : NULL);
    for (int l = 0; l < c->layers; l++) layer_forward(&m->vision_layers[l], c, T, 0, x, &s, tp ? &tp->lt[l] : NULL);
    float *post = tp ? tp->post : s.a;
    if (tp) memcpy(tp->x_final, x, (size_t)T * w * sizeof *x);
    layer_norm(x, 1, w, m->post_ln_w, m->post_ln_b, c->ln_eps, post, tp ? tp->xhat_post : NULL, tp ? tp->rstd_post : NULL);
    linear(m->visual_projection, NULL, post, 1, w, g->proj_dim, emb);
    free(x);
    free(patches);
    scratch_free(&s);
    if (tape_out) *tape_out = tp;
    return T2S_OK;
}

t2s_status clip_ref_image_backward(const clip_model *m, const clip_ref_tape *tp, const float *d_emb, float *d_pixels)
{
    const clip_config *g = &m->cfg;
    const clip_tower_config *c = &g->vision;
    int S = g->image_size, p = g->patch_size, np = clip_config_patches(g), T = np + 1, w = c->width, K = 3 * p * p;
    if (!tp || tp->T != T || tp->w != w) return t2s_fail(T2S_E_USAGE, "CLIP image backward: tape does not belong to this model");
    float *dx = calloc((size_t)T * w, sizeof *dx), *dpost = malloc((size_t)w * sizeof *dpost);
    float *dpatch = malloc((size_t)np * K * sizeof *dpatch);
    double *acc = malloc((size_t)(np * K > T * w ? np * K : T * w) * sizeof *acc);
    scratch s;
    int have_s = scratch_alloc(&s, T, w, c->mlp);
    if (!dx || !dpost || !dpatch || !acc || !have_s) {
        free(dx);
        free(dpost);
        free(dpatch);
        free(acc);
        scratch_free(&s);
        return t2s_fail(T2S_E_RUNTIME, "CLIP image backward: out of memory");
    }
    /* projection, post-LN (token 0 only: the other tokens get no gradient from the output) */
    linear_backward(m->visual_projection, d_emb, 1, w, g->proj_dim, dpost, acc);
    layer_norm_backward(dpost, tp->xhat_post, tp->rstd_post, m->post_ln_w, 1, w, dx, 0);
    for (int l = c->layers - 1; l >= 0; l--) layer_backward(&m->vision_layers[l], c, T, &tp->lt[l], dx, &s);
    /* pre-LN; position and class embeddings are weights (frozen); patches are rows 1.. */
    layer_norm_backward(dx, tp->xhat0, tp->rstd0, m->pre_ln_w, T, w, s.a, 0);
    linear_backward(m->patch_embedding, s.a + w, np, K, w, dpatch, acc);
    int gx = S / p;
    for (int i = 0; i < np; i++) {
        int py0 = (i / gx) * p, px0 = (i % gx) * p;
        for (int ch = 0; ch < 3; ch++)
            for (int y = 0; y < p; y++)
                for (int x = 0; x < p; x++)
                    d_pixels[((size_t)ch * S + py0 + y) * S + px0 + x] =
                        dpatch[(size_t)i * K + ((size_t)ch * p + y) * p + x] / CLIP_PIXEL_STD[ch];
    }
    free(dx);
    free(dpost);
    free(dpatch);
    free(acc);
    scratch_free(&s);
    return T2S_OK;
}

double clip_ref_cosine_loss(const float *a, const float *b, int n, float *d_a)
{
    double ab = 0, aa = 0, bb = 0;
    for (int i = 0; i < n; i++) {
        ab += (double)a[i] * b[i];
        aa += (double)a[i] * a[i];
        bb += (double)b[i] * b[i];
    }
    double na = sqrt(aa), nb = sqrt(bb);
    if (na < 1e-30 || nb < 1e-30) {
        if (d_a) memset(d_a, 0, (size_t)n * sizeof *d_a);
        return 1.0;
    }
    double cosv = ab / (na * nb);
    /* d cos / d a = b / (|a||b|) - cos * a / |a|^2 */
    if (d_a)
        for (int i = 0; i < n; i++) d_a[i] = (float)-(b[i] / (na * nb) - cosv * a[i] / aa);
    return 1.0 - cosv;
}

t2s_status clip_ref_image_loss_grad(const clip_model *m, const float *pixels, const float *text_emb, double *loss,
                                    float *emb, float *d_pixels)
{
    int P = m->cfg.proj_dim;
    float *e = malloc((size_t)P * sizeof *e), *de = malloc((size_t)P * sizeof *de);
    if (!e || !de) {
        free(e);
        free(de);
        return t2s_fail(T2S_E_RUNTIME, "CLIP image: out of memory");
    }
    clip_ref_tape *tp = NULL;
    t2s_status st = clip_ref_image(m, pixels, e, d_pixels ? &tp : NULL);
    if (st == T2S_OK) {
        double l = clip_ref_cosine_loss(e, text_emb, P, de);
        if (loss) *loss = l;
        if (emb) memcpy(emb, e, (size_t)P * sizeof *e);
        if (d_pixels) st = clip_ref_image_backward(m, tp, de, d_pixels);
    }
    clip_ref_tape_free(tp);
    free(e);
    free(de);
    return st;
}
