// Activations shared by matmul epilogues and the elementwise activation ops (codes = nn_act).
float act_apply(uint act, float x)
{
    if (act == 1u) return max(x, 0.0);
    if (act == 2u) return tanh(x);
    if (act == 3u) return x / (1.0 + exp(-1.702 * x));
    return x;
}
