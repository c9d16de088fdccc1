/* Adam with hyper-parameters in a device buffer (see ops.h). */
#include "nn/ops.h"
#include "nn/ops_internal.h"

typedef struct adam_push { uint32_t n, h_off, p_off, g_off, m_off, v_off; float beta1, beta2, eps; } adam_push;

void nn_adam_step(gpu_seq *s, const nn_adam_cfg *cfg, const nn_tensor *hyper, nn_tensor *param,
                  const nn_tensor *grad, nn_tensor *m, nn_tensor *v)
{
    uint32_t n = nn_check_contig("adam", param);
    GPU_ASSERT(nn_check_contig("adam", grad) == n && nn_check_contig("adam", m) == n &&
                   nn_check_contig("adam", v) == n, "adam: param/grad/m/v sizes differ");
    GPU_ASSERT(nn_numel(hyper) >= 4, "adam: hyper needs 4 floats");
    nn_adam_cfg c = cfg ? *cfg : NN_ADAM_DEFAULT;
    adam_push pc = {n, hyper->off, param->off, grad->off, m->off, v->off, c.beta1, c.beta2, c.eps};
    /* hyper is bound read-write (the same shader advances it); it is only read here */
    gpu_buf bind[5] = {hyper->buf, param->buf, grad->buf, m->buf, v->buf};
    nn_dispatch_1d(s, GPU_OP_nn_adam_step, NULL, 0, bind, 5, &pc, sizeof pc, n);
}

void nn_adam_advance(gpu_seq *s, nn_tensor *hyper)
{
    adam_push pc = {1, hyper->off, 0, 0, 0, 0, 0, 0, 0};
    gpu_buf bind[5] = {hyper->buf, hyper->buf, hyper->buf, hyper->buf, hyper->buf};
    gpu_cmd_dispatch(s, GPU_OP_nn_adam_advance, bind, 5, &pc, sizeof pc, 1, 1, 1);
}
