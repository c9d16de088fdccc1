#version 450
layout(local_size_x = 1) in;
layout(set = 0, binding = 0) uniform U { float u; };
layout(std430, set = 0, binding = 1) buffer Out { float y[]; };
void main() { y[0] = u; }
