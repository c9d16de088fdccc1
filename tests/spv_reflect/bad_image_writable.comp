#version 450
// a storage texel buffer the shader may write: refused (imageStore is not traced for barriers)
layout(local_size_x = 1) in;
layout(set = 0, binding = 0, rgba32f) uniform imageBuffer img;
layout(std430, set = 0, binding = 1) buffer Out { float y[]; };
void main() { y[0] = imageLoad(img, 0).x; }
