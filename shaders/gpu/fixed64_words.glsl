// 64-bit two's-complement fixed-point values as two 32-bit words, for devices without 64-bit
// integers (shaderInt64) or without 64-bit buffer atomics (shaderBufferInt64Atomics): the
// `_w32` variants of the deterministic scatters and of their readers. A value is uvec2(lo, hi),
// and an accumulator array is `uint acc[]` with element i in words 2i (lo) and 2i+1 (hi): the
// same bytes as the int64_t array of the 64-bit kernels (little-endian), so buffers, fills and
// sizes do not change. Every function here gives exactly what the int64 arithmetic gives.

// int64_t(f) for an integer-valued float f (a round() result) with |f| <= 2^62. The magnitude's
// high word is floor(|f| / 2^32) (exact: a power-of-two scale and floor of a float), its low
// word the exact remainder (at most 24 significant bits of |f| below 2^32, so representable);
// a negative value is the two's complement of the magnitude.
uvec2 fx_from_float(float f)
{
    float a = abs(f);
    float h = floor(a * (1.0 / 4294967296.0));
    uint hi = uint(h), lo = uint(a - h * 4294967296.0);
    if (f < 0.0) {
        lo = ~lo + 1u;
        hi = ~hi + (lo == 0u ? 1u : 0u);
    }
    return uvec2(lo, hi);
}

// a + b modulo 2^64
uvec2 fx_add(uvec2 a, uvec2 b)
{
    uint lo = a.x + b.x;
    return uvec2(lo, a.y + b.y + (lo < a.x ? 1u : 0u));
}

// float(int64_t v), rounded to nearest even as the 64-bit conversion is: the magnitude's top 32
// bits with a sticky bit for anything below them go through the exact-to-24-bits uint
// conversion (the sticky bit lies below the rounding position, so ties break as they would on
// all 64 bits), then scale back by a power of two (exact).
float fx_to_float(uvec2 v)
{
    bool neg = (v.y & 0x80000000u) != 0u;
    uint lo = v.x, hi = v.y;
    if (neg) {
        lo = ~lo + 1u;
        hi = ~hi + (lo == 0u ? 1u : 0u);   // -2^63 gives hi = 2^31 as an unsigned magnitude: right
    }
    float m;
    if (hi == 0u) m = float(lo);
    else {
        int e = findMSB(hi);               // magnitude's top bit is bit 32 + e
        uint top = e == 31 ? hi : (hi << uint(31 - e)) | (lo >> uint(e + 1));
        uint below = e == 31 ? lo : lo & ((1u << uint(e + 1)) - 1u);
        m = ldexp(float(top | (below != 0u ? 1u : 0u)), e + 1);
    }
    return neg ? -m : m;
}

// acc[i] += v for a `uint acc[]` accumulator of word pairs. The low word's atomicAdd returns its
// old value, so each add knows whether it wrapped and adds that carry to the high word with its
// own high word: after all adds the low word is the low half of the sum and the high word the
// high half plus every wrap, which is the 64-bit sum, whatever the order the adds land in.
// Zero contributions issue no atomics (as the 64-bit kernels skip them).
#define FX_ATOMIC_ADD(acc, i, v)                                                                 \
    {                                                                                            \
        uvec2 fx_v_ = (v);                                                                       \
        uint fx_i_ = (i);                                                                        \
        if (fx_v_ != uvec2(0u)) {                                                                \
            uint fx_old_ = atomicAdd(acc[2u * fx_i_], fx_v_.x);                                  \
            uint fx_hi_ = fx_v_.y + (fx_old_ + fx_v_.x < fx_old_ ? 1u : 0u);                     \
            if (fx_hi_ != 0u) atomicAdd(acc[2u * fx_i_ + 1u], fx_hi_);                           \
        }                                                                                        \
    }

#define FX_LOAD(acc, i) uvec2(acc[2u * (i)], acc[2u * (i) + 1u])
