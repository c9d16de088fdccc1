#version 450
// a storage image that is not a texel buffer: refused
layout(local_size_x = 1) in;
layout(set = 0, binding = 0, rgba32f) uniform readonly image2D img;
layout(std430, set = 0, binding = 1) buffer Out { float y[]; };
void main() { y[0] = imageLoad(img, ivec2(0)).x; }
