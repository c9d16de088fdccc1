#version 450
layout(local_size_x = 1) in;
layout(std430, set = 0, binding = 0) readonly buffer In { float x[]; };
layout(std430, set = 0, binding = 2) buffer Out { float y[]; };
void main() { y[0] = x[0]; }
