/* IEEE binary16 and bfloat16 conversions (round to nearest even). */
#ifndef T2S_CORE_HALF_H
#define T2S_CORE_HALF_H

#include <stdint.h>

float t2s_f16_to_f32(uint16_t h);
uint16_t t2s_f32_to_f16(float f);   /* round to nearest even, overflow to inf */
float t2s_bf16_to_f32(uint16_t h);
uint16_t t2s_f32_to_bf16(float f);  /* round to nearest even */

#endif
