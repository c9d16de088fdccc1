/* LNSF visible-set evaluation: which vertices a view set sees (from its visibility buffer), the
 * compact row list, and the training step that evaluates the field on those rows only. */
#include <string.h>

#include "nn/ops.h"
#include "render/render.h"
#include "style/field/lnsf.h"

t2s_status t2s_lnsf_visible_alloc(t2s_lnsf *l)
{
    if (l->vis_idx.buf.chunk) return T2S_OK;
    const uint32_t n = l->cfg.n_points;
    T2S_TRY(nn_tensor_alloc_2d(l->gpu, n, T2S_LNSF_IN, &l->x0c));
    T2S_TRY(nn_tensor_alloc_2d(l->gpu, n, 1, &l->vis_flag));
    T2S_TRY(nn_tensor_alloc_2d(l->gpu, n, 1, &l->vis_idx));
    T2S_TRY(nn_tensor_alloc_2d(l->gpu, n, 1, &l->vis_part));
    if (l->cfg.displacement) {
        T2S_TRY(nn_tensor_alloc_2d(l->gpu, n, T2S_LNSF_WIDTH, &l->vis_ga));
        T2S_TRY(nn_tensor_alloc_2d(l->gpu, n, T2S_LNSF_WIDTH, &l->vis_gb));
    }
    return nn_tensor_alloc_2d(l->gpu, 1, 1, &l->vis_count);
}

static void record_mark(t2s_lnsf *l, gpu_seq *s, const t2s_viewset *vs, const t2s_render_geom *geom)
{
    const uint64_t per_view = (uint64_t)vs->w * vs->ss * vs->h * vs->ss;
    for (uint32_t g = 0; g < vs->n_groups; g++) {
        uint32_t views = vs->n_view - g * vs->group_views;
        if (views > vs->group_views) views = vs->group_views;
        uint64_t n = per_view * views;
        GPU_ASSERT(n <= UINT32_MAX && n * 16 <= vs->bary[g].size, "lnsf: view group %u has %llu samples", g,
                   (unsigned long long)n);
        uint32_t pc = (uint32_t)n;
        gpu_buf b[3] = {vs->bary[g], geom->tri, l->vis_flag.buf};
        gpu_cmd_dispatch_wide(s, GPU_OP_lnsf_visible_mark, NULL, 0, b, 3, &pc, sizeof pc, n, 1, 1);
    }
}

void t2s_lnsf_record_visible(t2s_lnsf *l, gpu_seq *s, const t2s_viewset *const *vs, uint32_t n_sets,
                             const t2s_render_geom *geom)
{
    GPU_ASSERT(l->vis_idx.buf.chunk, "lnsf: visible set recorded before t2s_lnsf_visible_alloc");
    GPU_ASSERT(geom->nv == l->cfg.n_points, "lnsf: geometry has %u vertices, the field %u", geom->nv, l->cfg.n_points);
    gpu_cmd_fill(s, l->vis_flag.buf, 0);
    for (uint32_t i = 0; i < n_sets; i++) record_mark(l, s, vs[i], geom);
    uint32_t pc = l->cfg.n_points;
    gpu_buf b[5] = {l->vis_flag.buf, l->part.buf, l->vis_idx.buf, l->vis_part.buf, l->vis_count.buf};
    gpu_cmd_dispatch(s, GPU_OP_lnsf_visible_compact, b, 5, &pc, sizeof pc, 1, 1, 1);
}

t2s_status t2s_lnsf_visible_count(t2s_lnsf *l, uint32_t *count)
{
    T2S_TRY(gpu_download(l->gpu, l->vis_count.buf, 0, count, 4));
    if (*count > l->cfg.n_points)
        return t2s_fail(T2S_E_RUNTIME, "lnsf: %u visible vertices of %u", *count, l->cfg.n_points);
    return T2S_OK;
}

t2s_status t2s_lnsf_vstep_init(t2s_lnsf_vstep *st, t2s_lnsf *net, nn_tensor *col, nn_tensor *gcol)
{
    memset(st, 0, sizeof *st);
    st->net = net, st->col = col, st->gcol = gcol, st->row_step = T2S_LNSF_ROW_STEP;
    T2S_TRY(t2s_lnsf_visible_alloc(net));
    return gpu_seq_create(net->gpu, &st->mark);
}

void t2s_lnsf_vstep_destroy(t2s_lnsf_vstep *st)
{
    gpu_seq_destroy(st->mark);
    gpu_seq_destroy(st->fwd);
    gpu_seq_destroy(st->bwd);
    memset(st, 0, sizeof *st);
}

/* The rows the sequences run on: the count rounded up (at least one row, at most every vertex),
 * so small changes of the visible set between steps reuse the recorded sequences. */
static uint32_t rows_for(uint32_t count, uint32_t n, uint32_t step)
{
    if (!step) step = 1;
    uint64_t r = ((uint64_t)count + step - 1) / step * step;
    if (r == 0) r = step;
    return r > n ? n : (uint32_t)r;
}

t2s_status t2s_lnsf_vstep_forward(t2s_lnsf_vstep *st, const t2s_viewset *vs, const t2s_render_geom *geom)
{
    t2s_lnsf *l = st->net;
    T2S_TRY(gpu_seq_reset(st->mark));
    t2s_lnsf_record_visible(l, st->mark, &vs, 1, geom);
    T2S_TRY(gpu_seq_run(st->mark));
    T2S_TRY(t2s_lnsf_visible_count(l, &st->visible));
    const uint32_t rows = rows_for(st->visible, l->cfg.n_points, st->row_step);
    if (rows != st->rows) {
        gpu_seq_destroy(st->fwd);
        gpu_seq_destroy(st->bwd);
        st->fwd = st->bwd = NULL;
        st->rows = 0;
        T2S_TRY(gpu_seq_create(l->gpu, &st->fwd));
        t2s_lnsf_record_forward_visible(l, st->fwd, rows, st->col);
        T2S_TRY(gpu_seq_end(st->fwd));
        T2S_TRY(gpu_seq_create(l->gpu, &st->bwd));
        t2s_lnsf_record_backward_visible(l, st->bwd, rows, st->gcol);
        t2s_lnsf_record_step(l, st->bwd);
        T2S_TRY(gpu_seq_end(st->bwd));
        st->rows = rows;
    }
    return gpu_seq_run(st->fwd);
}

t2s_status t2s_lnsf_vstep_backward(t2s_lnsf_vstep *st)
{
    GPU_ASSERT(st->rows, "lnsf: visible-set backward before its forward");
    GPU_ASSERT(!st->goff, "lnsf: a displacement step's backward is t2s_lnsf_dstep_backward");
    return gpu_seq_run(st->bwd);
}

t2s_status t2s_lnsf_dstep_init(t2s_lnsf_vstep *st, t2s_lnsf *net, nn_tensor *gcol, nn_tensor *goff)
{
    GPU_ASSERT(net->cfg.displacement, "lnsf: a displacement step on a model without displacement head");
    memset(st, 0, sizeof *st);
    st->net = net, st->gcol = gcol, st->goff = goff, st->row_step = T2S_LNSF_ROW_STEP;
    return t2s_lnsf_visible_alloc(net);
}

t2s_status t2s_lnsf_dstep_backward(t2s_lnsf_vstep *st)
{
    t2s_lnsf *l = st->net;
    GPU_ASSERT(st->goff, "lnsf: t2s_lnsf_dstep_backward before t2s_lnsf_dstep_init");
    T2S_TRY(t2s_lnsf_visible_count(l, &st->visible));
    const uint32_t rows = rows_for(st->visible, l->cfg.n_points, st->row_step);
    if (rows != st->rows) {
        gpu_seq_destroy(st->bwd);
        st->bwd = NULL;
        st->rows = 0;
        T2S_TRY(gpu_seq_create(l->gpu, &st->bwd));
        t2s_lnsf_record_backward_gathered(l, st->bwd, rows, st->gcol, st->goff);
        t2s_lnsf_record_step(l, st->bwd);
        T2S_TRY(gpu_seq_end(st->bwd));
        st->rows = rows;
    }
    return gpu_seq_run(st->bwd);
}
