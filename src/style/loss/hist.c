/* Device side of the histogram loss: plan (scratch sizing), recording, one-off helpers.
 *
 * Two formulations of the same sums:
 *  - direct (GPUs): hist_prep writes the per-pixel row weights, hist_accum accumulates 64x64
 *    partials per chunk with workgroup-uniform (broadcast) loads; hist_bwd is one lane per pixel.
 *  - matmul (CPU devices, llvmpipe): A_c = U · Vᵀ per chunk of HIST_CHUNK pixels, U = w k(u - c_i),
 *    V = k(v - c_j), as register tiles (hist_fwd_mm: nn matmul's tile forming U and V itself from
 *    each pixel's u, v, w, which hist_kprep uvw writes); backward S = G · V, S' = G · V' as register
 *    tiles in hist_bwd_mm, which forms V, V' of its own pixels and applies the per-pixel chain
 *    rule. llvmpipe does not turn uniform loads inside loops into broadcasts, so the direct kernels
 *    spend their time in loads; the register tiles do not. With t2s_hist_kv_in_tile = 0 (and for
 *    the forward on subgroups of other than 8 or 16 lanes) hist_kprep stores the 384 kernel values
 *    per pixel and nn_gemm / hist_bwd_mm read them: the same bits, about 3x the time on lavapipe,
 *    which stores lane by lane.
 * Both write per-chunk partials that hist_reduce sums in a fixed order: bit-identical runs.
 *
 * Device limits: the partials of a whole batch (48 KiB per image chunk) can exceed one binding
 * (20 images of 448x448 are 192 MiB; lavapipe binds 128 MiB). The partial buffer is then a window
 * of slots (one slot = one image chunk, image-major): passes fill the window in slot order and
 * hist_reduce folds each full window into the raw histograms, continuing each sum where the
 * previous window left it. The additions happen in the same order as with one window, so the
 * result is the same to the last bit. Scratch buffers are capped by the binding range too. */
#include "style/loss/hist.h"

#include "nn/ops.h"

#include <stdlib.h>
#include <string.h>

#define HIST_CHUNK 1024u          /* pixels per partial histogram (hist_accum.comp CHUNK) */
#define HIST_ROWS 16u             /* rows per accumulation workgroup (hist_accum.comp ROWS) */
#define ROW_BYTES (192u * 4u)     /* per pixel: 3 channels x 64 row weights */
#define SCRATCH_CAP (64u << 20)   /* row-weight scratch per pass: bounded, well under 128 MiB */
#define MM_PX_BYTES (384u * 4u)   /* matmul path, per pixel: 3 channels x (64 + 64) kernel values */
#define UVW_PX_BYTES (7u * 4u)    /* ... with the kernel values formed in the tiles: u_c, v_c, w */
#define SLOT_BYTES (T2S_HIST_SIZE * 4u) /* one partial histogram */
#define MM_CAP (4u << 20)         /* matmul path: kernel-value scratch per pass (2730 pixels; 149796 as
                                     u, v, w), small
                                     enough to stay in cache between hist_kprep and its readers
                                     (measured: 48 MiB passes 1.4x slower, 8-16 MiB a little) */

struct t2s_hist_plan {
    gpu_ctx *gpu;
    t2s_hist_desc d;
    uint32_t hw, n_hist, nchunk;
    int mm;                      /* 1: matmul formulation (CPU devices), 0: direct kernels */
    gpu_op fwd_mm;               /* matmul path: hist_fwd_mm(16) for the forward, or 0: hist_kprep fwd + nn_gemm */
    int bwd_in_tile;             /* matmul path: hist_bwd_mm forms V, V' itself (no hist_kprep bwd) */
    uint32_t pass_imgs, pass_px; /* a pass covers pass_imgs whole images, or pass_px of one */
    uint32_t win_slots;          /* partial histograms the part buffer holds (one binding) */
    uint32_t win0, win1;         /* recording: slots [win0, win1) are in the part buffer now */
    gpu_buf rows, vcol, part, raw, grad, loss;
    gpu_buf kv;                  /* matmul path: kernel values of one pass */
    uint64_t bytes;
};

int t2s_hist_kv_in_tile = 1;

int t2s_hist_kv_tiles(const t2s_hist_plan *p) { return (p->fwd_mm ? 1 : 0) | (p->bwd_in_tile ? 2 : 0); }
uint32_t t2s_hist_count(const t2s_hist_plan *p) { return p->n_hist; }
uint64_t t2s_hist_plan_bytes(const t2s_hist_plan *p) { return p->bytes; }

void t2s_hist_plan_destroy(t2s_hist_plan *p)
{
    if (!p) return;
    gpu_free(p->gpu, &p->rows);
    gpu_free(p->gpu, &p->vcol);
    gpu_free(p->gpu, &p->part);
    gpu_free(p->gpu, &p->raw);
    gpu_free(p->gpu, &p->grad);
    gpu_free(p->gpu, &p->loss);
    gpu_free(p->gpu, &p->kv);
    free(p);
}

t2s_status t2s_hist_plan_create(gpu_ctx *gpu, const t2s_hist_desc *d, t2s_hist_plan **out)
{
    *out = NULL;
    if (!d->batch || !d->width || !d->height)
        return t2s_fail(T2S_E_USAGE, "histogram loss: empty batch (%ux%ux%u)", d->batch, d->width, d->height);
    const gpu_profile *prof = gpu_get_profile(gpu);
    uint64_t hw = (uint64_t)d->width * d->height;
    uint32_t nchunk = (uint32_t)((hw + HIST_CHUNK - 1) / HIST_CHUNK);
    uint64_t range = prof->max_storage_range, img_bytes = (uint64_t)d->batch * 3 * hw * 4;
    if (hw > 0x7fffffffu || img_bytes > range)
        return t2s_fail(T2S_E_RUNTIME, "histogram loss: %u images of %ux%u (%llu MiB) do not fit the device's %llu MiB "
                        "storage binding (the caller's image buffer is bound whole)", d->batch, d->width, d->height,
                        (unsigned long long)(img_bytes >> 20), (unsigned long long)(range >> 20));
    uint64_t slots = (uint64_t)d->batch * nchunk, win = range / SLOT_BYTES;
    if (win > slots) win = slots;
    uint64_t part_bytes = win * SLOT_BYTES;
    t2s_hist_plan *p = calloc(1, sizeof *p);
    if (!p) return T2S_NOMEM("allocation");
    p->gpu = gpu;
    p->d = *d;
    p->hw = (uint32_t)hw;
    p->nchunk = nchunk;
    p->n_hist = d->pooled ? 1 : d->batch;
    if ((uint64_t)p->n_hist * SLOT_BYTES > range) {
        uint32_t n = p->n_hist;
        free(p);
        return t2s_fail(T2S_E_RUNTIME, "histogram loss: %u histograms (%llu MiB) do not fit the device's %llu MiB storage "
                        "binding: score fewer images per call", n, (unsigned long long)((uint64_t)n * SLOT_BYTES >> 20),
                        (unsigned long long)(range >> 20));
    }
    /* hist_bwd_mm shares G rows across 8 lanes of a subgroup: any size that is a multiple of 8
     * (8 to 64); 4-lane devices (SwiftShader, llvmpipe at 128 bits) take the direct kernels */
    int mm_ok = prof->subgroup_size >= 8 && prof->subgroup_size % 8 == 0 && prof->subgroup_shuffle;
    p->mm = d->kernels == 2 || (d->kernels == 0 && prof->is_cpu && mm_ok);
    if (p->mm && !mm_ok) {
        t2s_hist_plan_destroy(p);
        return t2s_fail(T2S_E_USAGE, "histogram loss: the matmul kernels need subgroups of a multiple of 8 lanes with "
                        "shuffles (device: %u lanes, shuffle %d)", prof->subgroup_size, prof->subgroup_shuffle);
    }
    /* the forward's kernel values in the tile: 8- or 16-lane subgroups (its 16-row tiles) and rgba32f
     * storage texel views */
    if (p->mm && t2s_hist_kv_in_tile && prof->image_texels && (prof->subgroup_size == 8 || prof->subgroup_size == 16))
        p->fwd_mm = prof->subgroup_size == 16 ? GPU_OP_hist_fwd_mm16 : GPU_OP_hist_fwd_mm;
    p->bwd_in_tile = p->mm && t2s_hist_kv_in_tile && prof->image_texels; /* G through imageLoad */
    const int uvw = p->fwd_mm && p->bwd_in_tile; /* the scratch holds 7 floats per pixel, not 384 */
    uint64_t px_bytes = !p->mm ? ROW_BYTES : uvw ? UVW_PX_BYTES : MM_PX_BYTES;
    uint64_t cap = p->mm ? MM_CAP / px_bytes : SCRATCH_CAP / (ROW_BYTES + 16);
    if (cap > range / px_bytes) cap = range / px_bytes; /* each scratch buffer is one binding */
    /* and a pass's dispatches stay within the workgroup count: hist_prep covers 64 pixels of the
     * pass per workgroup in x (hist_accum 1024, hist_kprep and hist_bwd_mm 256), hist_fwd_mm one
     * chunk x channel per workgroup in z */
    if (cap > prof->max_workgroup_count[0] * 64ull) cap = prof->max_workgroup_count[0] * 64ull;
    if (p->fwd_mm && cap > prof->max_workgroup_count[2] / 3 * (uint64_t)HIST_CHUNK)
        cap = prof->max_workgroup_count[2] / 3 * (uint64_t)HIST_CHUNK;
    if (p->mm && cap > prof->max_texel_elements * 16ull / px_bytes) /* read as vec4 texels */
        cap = prof->max_texel_elements * 16ull / px_bytes;
    uint32_t cap_px = (uint32_t)cap;
    uint32_t hw_pad = p->mm ? (uint32_t)((hw + 3) & ~3ull) : (uint32_t)hw; /* matmul rows: vec4-aligned */
    p->win_slots = (uint32_t)win;
    if (hw_pad <= cap_px && nchunk <= win) {
        p->pass_imgs = cap_px / hw_pad;
        if (p->pass_imgs > win / nchunk) p->pass_imgs = (uint32_t)(win / nchunk);
        if (p->pass_imgs > d->batch) p->pass_imgs = d->batch;
        if (p->pass_imgs > prof->max_workgroup_count[1]) p->pass_imgs = prof->max_workgroup_count[1]; /* images in y */
        if (p->fwd_mm && p->pass_imgs > prof->max_workgroup_count[2] / (3 * nchunk)) /* hist_fwd_mm: chunks in z */
            p->pass_imgs = prof->max_workgroup_count[2] / (3 * nchunk);
        p->pass_px = (uint32_t)hw;
    } else {
        uint32_t pass_chunks = cap_px / HIST_CHUNK; /* sub-image passes start on chunk bounds */
        if (pass_chunks > win) pass_chunks = (uint32_t)win;
        p->pass_imgs = 1;
        p->pass_px = pass_chunks * HIST_CHUNK;
    }
    if (!p->pass_px || !p->pass_imgs) {
        t2s_hist_plan_destroy(p);
        return t2s_fail(T2S_E_RUNTIME, "histogram loss: the device's %llu MiB storage binding cannot hold one chunk of "
                        "%u pixels", (unsigned long long)(range >> 20), HIST_CHUNK);
    }
    uint64_t px = (uint64_t)p->pass_imgs * ((p->pass_px + 3) & ~3u);
    t2s_status s;
    if (p->mm) {
        if ((s = gpu_alloc(gpu, px * px_bytes, &p->kv)) != T2S_OK) {
            t2s_hist_plan_destroy(p);
            return s;
        }
    } else if ((s = gpu_alloc(gpu, px * ROW_BYTES, &p->rows)) != T2S_OK || (s = gpu_alloc(gpu, px * 16, &p->vcol)) != T2S_OK) {
        t2s_hist_plan_destroy(p);
        return s;
    }
    if ((s = gpu_alloc(gpu, part_bytes, &p->part)) != T2S_OK ||
        (s = gpu_alloc(gpu, (uint64_t)p->n_hist * T2S_HIST_SIZE * 4, &p->raw)) != T2S_OK ||
        (s = gpu_alloc(gpu, (uint64_t)p->n_hist * T2S_HIST_SIZE * 4, &p->grad)) != T2S_OK ||
        (s = gpu_alloc(gpu, (uint64_t)p->n_hist * 4, &p->loss)) != T2S_OK) {
        t2s_hist_plan_destroy(p);
        return s;
    }
    p->bytes = px * (p->mm ? px_bytes : ROW_BYTES + 16) + part_bytes + (uint64_t)p->n_hist * (2 * T2S_HIST_SIZE + 1) * 4;
    *out = p;
    return T2S_OK;
}

static gpu_buf mask_or(const t2s_hist_plan *p, gpu_buf mask, gpu_buf images)
{
    GPU_ASSERT(p->d.has_mask == (mask.chunk != 0), "histogram loss: mask given %d, plan expects %d", mask.chunk != 0,
               p->d.has_mask);
    if (mask.chunk) GPU_ASSERT(mask.size >= (uint64_t)p->d.batch * p->hw * 4, "histogram loss: mask too small");
    return mask.chunk ? mask : images; /* any valid buffer: the shader does not read it */
}

/* A 2-D operand of nn_gemm at element off of buffer b (shape is not read by nn_gemm). */
static nn_tensor at(gpu_buf b, uint32_t off)
{
    return (nn_tensor){.buf = b, .off = off, .ld = 1, .ndim = 1, .shape = {1, 1, 1, 1}};
}

/* Matmul path, one pass (images b0.., pixels p0..p0+np of each): per image A_c = U·Vᵀ over each
 * chunk of HIST_CHUNK pixels into that chunk's partial (pixels in order): hist_fwd_mm from u, v, w,
 * or nn_gemm from the stored kernel values. */
static void record_mm_forward(t2s_hist_plan *p, gpu_seq *seq, gpu_buf images, gpu_buf m, uint32_t b0, uint32_t nb,
                              uint32_t p0, uint32_t np)
{
    uint32_t np4 = (np + 3) & ~3u;
    struct { uint32_t hw, b0, p0, np, np4, has_mask; } pc = {p->hw, b0, p0, np, np4, (uint32_t)p->d.has_mask};
    gpu_buf kb[3] = {images, m, p->kv};
    if (p->fwd_mm) { /* (u, v, w) per pixel, then every chunk x channel of the pass in one dispatch */
        gpu_cmd_dispatch(seq, GPU_OP_hist_kprep_uvw, kb, 3, &pc, sizeof pc, np4, nb, 1);
        uint32_t nch = (np + HIST_CHUNK - 1) / HIST_CHUNK;
        struct { uint32_t np, nq, nch, slot0, nchunk; } pf = {np, np4 / 4, nch, b0 * p->nchunk + p0 / HIST_CHUNK - p->win0,
                                                              p->nchunk};
        gpu_buf fb[2] = {p->kv, p->part};
        gpu_cmd_dispatch(seq, p->fwd_mm, fb, 2, &pf, sizeof pf, 64, 64, nb * nch * 3);
        return;
    }
    gpu_cmd_dispatch(seq, gpu_get_profile(p->gpu)->int64 ? GPU_OP_hist_kprep_fwd : GPU_OP_hist_kprep_fwd_w32, kb, 3, &pc,
                     sizeof pc, np4, nb, 1);
    uint32_t g0 = p0 / HIST_CHUNK, nfull = np / HIST_CHUNK, rem = np % HIST_CHUNK;
    for (uint32_t bl = 0; bl < nb; bl++) {
        for (int tail = 0; tail < 2; tail++) {
            uint32_t k = tail ? rem : HIST_CHUNK, nbat = tail ? 1 : nfull, c0 = tail ? nfull : 0;
            if (!k || !nbat) continue;
            uint32_t u_off = bl * 384 * np4 + c0 * HIST_CHUNK;
            nn_tensor u = at(p->kv, u_off), v = at(p->kv, u_off + 64 * np4);
            nn_tensor c = at(p->part, ((b0 + bl) * p->nchunk + g0 + c0 - p->win0) * T2S_HIST_SIZE);
            nn_gemm_desc d = {.m = 64, .n = 64, .k = k, .batch = nbat * 3, .batch_inner = 3,
                              .a = {&u, np4, HIST_CHUNK, 128 * np4}, .b = {&v, np4, HIST_CHUNK, 128 * np4},
                              .c = {&c, 64, 3 * 4096, 4096}, .alpha = 1.0f, .flags = NN_TRANS_B, .act = NN_ACT_NONE};
            nn_gemm(seq, &d);
        }
    }
}

/* Matmul path backward, one pass: V, V' of each pixel (formed in hist_bwd_mm's loop, or stored by
 * hist_kprep bwd); hist_bwd_mm forms S = G·V,
 * S' = G·V' per image and channel as register tiles and applies the per-pixel chain rule (a
 * separate nn_gemm for S plus an apply pass measured 2x slower: K is only 64, so storing and
 * re-reading S cost as much as the FMAs). */
static void record_mm_backward(t2s_hist_plan *p, gpu_seq *seq, gpu_buf images, gpu_buf m, gpu_buf dimages,
                               int accumulate, uint32_t b0, uint32_t nb, uint32_t p0, uint32_t np)
{
    uint32_t np4 = (np + 3) & ~3u;
    struct { uint32_t hw, b0, p0, np, np4, has_mask; } pc = {p->hw, b0, p0, np, np4, (uint32_t)p->d.has_mask};
    struct { uint32_t hw, b0, p0, np, np4, has_mask, accumulate, pooled; } pm = {p->hw, b0, p0, np, np4, (uint32_t)p->d.has_mask,
        (uint32_t)(accumulate != 0), (uint32_t)p->d.pooled};
    if (p->bwd_in_tile) {
        gpu_buf mb[4] = {images, m, p->grad, dimages};
        gpu_cmd_dispatch(seq, GPU_OP_hist_bwd_mm_tile, mb, 4, &pm, sizeof pm, np4, nb, 1);
        return;
    }
    gpu_buf kb[3] = {images, m, p->kv};
    gpu_cmd_dispatch(seq, gpu_get_profile(p->gpu)->int64 ? GPU_OP_hist_kprep_bwd : GPU_OP_hist_kprep_bwd_w32, kb, 3, &pc,
                     sizeof pc, np4, nb, 1);
    gpu_buf mb[5] = {images, m, p->grad, p->kv, dimages};
    gpu_cmd_dispatch(seq, GPU_OP_hist_bwd_mm, mb, 5, &pm, sizeof pm, np4, nb, 1);
}

/* Fold the partials of slots [win0, win1) into the raw histograms they belong to, in slot order,
 * continuing the sums of histograms that an earlier window began. */
static void record_reduce(t2s_hist_plan *p, gpu_seq *seq)
{
    uint32_t per = (p->d.pooled ? p->d.batch : 1) * p->nchunk; /* slots per histogram */
    uint32_t h0 = p->win0 / per, h1 = (p->win1 - 1) / per + 1;
    uint32_t max_nh = gpu_get_profile(p->gpu)->max_workgroup_count[0] / (T2S_HIST_SIZE / 64); /* groups of 64 lanes */
    if (!max_nh) max_nh = 1; /* a count under 192 (none that Vulkan allows): the dispatch says so */
    gpu_buf red_b[2] = {p->part, p->raw};
    for (uint32_t h = h0; h < h1; h += max_nh) { /* histograms are independent: any split gives the same sums */
        uint32_t nh = h1 - h < max_nh ? h1 - h : max_nh;
        struct { uint32_t h0, nh, per, slot0, slot1; } rp = {h, nh, per, p->win0, p->win1};
        gpu_cmd_dispatch(seq, GPU_OP_hist_reduce, red_b, 2, &rp, sizeof rp, nh * T2S_HIST_SIZE, 1, 1);
    }
}

void t2s_hist_record_forward(t2s_hist_plan *p, gpu_seq *seq, gpu_buf images, gpu_buf mask, gpu_buf target,
                             gpu_buf hist_out, gpu_buf loss_out, float grad_scale)
{
    GPU_ASSERT(images.size >= (uint64_t)p->d.batch * 3 * p->hw * 4, "histogram loss: image buffer too small");
    GPU_ASSERT(hist_out.size >= (uint64_t)p->n_hist * T2S_HIST_SIZE * 4, "histogram loss: hist_out too small");
    gpu_buf m = mask_or(p, mask, images);
    p->win0 = p->win1 = 0;
    for (uint32_t b0 = 0; b0 < p->d.batch; b0 += p->pass_imgs) {
        uint32_t nb = p->d.batch - b0 < p->pass_imgs ? p->d.batch - b0 : p->pass_imgs;
        for (uint32_t p0 = 0; p0 < p->hw; p0 += p->pass_px) {
            uint32_t np = p->hw - p0 < p->pass_px ? p->hw - p0 : p->pass_px;
            uint32_t s0 = b0 * p->nchunk + p0 / HIST_CHUNK, s1 = s0 + (nb - 1) * p->nchunk + (np + HIST_CHUNK - 1) / HIST_CHUNK;
            if (s1 - p->win0 > p->win_slots) { /* this pass does not fit behind the window's slots */
                record_reduce(p, seq);
                p->win0 = s0;
            }
            p->win1 = s1;
            if (p->mm) {
                record_mm_forward(p, seq, images, m, b0, nb, p0, np);
                continue;
            }
            struct { uint32_t hw, b0, p0, np, nb, extra; } pc = {p->hw, b0, p0, np, nb, (uint32_t)p->d.has_mask};
            gpu_buf prep_b[4] = {images, m, p->rows, p->vcol};
            gpu_cmd_dispatch(seq, GPU_OP_hist_prep, prep_b, 4, &pc, sizeof pc, np * nb, 1, 1);
            struct { uint32_t b0, p0, np, nb, nchunk, slot0; } ac = {b0, p0, np, nb, p->nchunk, p->win0};
            gpu_buf acc_b[3] = {p->rows, p->vcol, p->part};
            uint32_t chunks = (np + HIST_CHUNK - 1) / HIST_CHUNK;
            gpu_cmd_dispatch(seq, GPU_OP_hist_accum, acc_b, 3, &ac, sizeof ac, chunks * nb, 64 / HIST_ROWS, 3);
        }
    }
    record_reduce(p, seq);
    int has_target = target.chunk != 0;
    if (has_target) GPU_ASSERT(target.size >= T2S_HIST_SIZE * 4, "histogram loss: target too small");
    struct { uint32_t has_target; float scale; } lp = {(uint32_t)has_target, grad_scale};
    gpu_buf loss = loss_out.chunk ? loss_out : p->loss;
    gpu_buf loss_b[5] = {p->raw, has_target ? target : p->raw, hist_out, loss, p->grad};
    gpu_cmd_dispatch(seq, GPU_OP_hist_loss, loss_b, 5, &lp, sizeof lp, p->n_hist, 1, 1);
}

void t2s_hist_record_backward(t2s_hist_plan *p, gpu_seq *seq, gpu_buf images, gpu_buf mask, gpu_buf dimages,
                              int accumulate)
{
    GPU_ASSERT(dimages.size >= (uint64_t)p->d.batch * 3 * p->hw * 4, "histogram loss: dimages too small");
    struct { uint32_t hw, has_mask, pooled, accumulate; } pc = {p->hw, (uint32_t)p->d.has_mask, (uint32_t)p->d.pooled,
                                                                 (uint32_t)(accumulate != 0)};
    gpu_buf m = mask_or(p, mask, images);
    if (p->mm) {
        for (uint32_t b0 = 0; b0 < p->d.batch; b0 += p->pass_imgs) {
            uint32_t nb = p->d.batch - b0 < p->pass_imgs ? p->d.batch - b0 : p->pass_imgs;
            for (uint32_t p0 = 0; p0 < p->hw; p0 += p->pass_px) {
                uint32_t np = p->hw - p0 < p->pass_px ? p->hw - p0 : p->pass_px;
                record_mm_backward(p, seq, images, m, dimages, accumulate, b0, nb, p0, np);
            }
        }
        return;
    }
    gpu_buf b[4] = {images, m, p->grad, dimages};
    gpu_cmd_dispatch_wide(seq, GPU_OP_hist_bwd, NULL, 0, b, 4, &pc, sizeof pc, p->hw, p->d.batch, 2);
}

/* Shared body of the one-off helpers. */
static t2s_status run_once(gpu_ctx *gpu, const t2s_hist_desc *d, const float *images, const float *mask,
                           const float *target, float *hist, float *loss)
{
    t2s_hist_plan *p;
    T2S_TRY(t2s_hist_plan_create(gpu, d, &p));
    uint64_t img_bytes = (uint64_t)d->batch * 3 * p->hw * 4, mask_bytes = (uint64_t)d->batch * p->hw * 4;
    gpu_buf img = {0}, m = {0}, t = {0}, h = {0};
    gpu_seq *seq = NULL;
    t2s_status s;
    if ((s = gpu_alloc(gpu, img_bytes, &img)) != T2S_OK || (s = gpu_upload(gpu, img, 0, images, img_bytes)) != T2S_OK)
        goto done;
    if (d->has_mask && ((s = gpu_alloc(gpu, mask_bytes, &m)) != T2S_OK || (s = gpu_upload(gpu, m, 0, mask, mask_bytes)) != T2S_OK))
        goto done;
    if (target && ((s = gpu_alloc(gpu, T2S_HIST_SIZE * 4, &t)) != T2S_OK ||
                   (s = gpu_upload(gpu, t, 0, target, T2S_HIST_SIZE * 4)) != T2S_OK))
        goto done;
    if ((s = gpu_alloc(gpu, (uint64_t)p->n_hist * T2S_HIST_SIZE * 4, &h)) != T2S_OK) goto done;
    if ((s = gpu_seq_create(gpu, &seq)) != T2S_OK) goto done;
    t2s_hist_record_forward(p, seq, img, m, t, h, (gpu_buf){0}, 1.0f);
    if ((s = gpu_seq_run(seq)) != T2S_OK) goto done;
    if (hist && (s = gpu_download(gpu, h, 0, hist, (uint64_t)p->n_hist * T2S_HIST_SIZE * 4)) != T2S_OK) goto done;
    if (loss) s = gpu_download(gpu, p->loss, 0, loss, (uint64_t)p->n_hist * 4);
done:
    gpu_seq_destroy(seq);
    gpu_free(gpu, &img);
    gpu_free(gpu, &m);
    gpu_free(gpu, &t);
    gpu_free(gpu, &h);
    t2s_hist_plan_destroy(p);
    return s;
}

t2s_status t2s_hist_compute(gpu_ctx *gpu, const t2s_hist_desc *d, const float *images, const float *mask, float *hist)
{
    return run_once(gpu, d, images, mask, NULL, hist, NULL);
}

t2s_status t2s_hist_loss(gpu_ctx *gpu, const t2s_hist_desc *d, const float *images, const float *mask,
                         const float *target, float *hist, float *loss)
{
    return run_once(gpu, d, images, mask, target, hist, loss);
}
