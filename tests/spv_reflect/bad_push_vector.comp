#version 450
layout(local_size_x = 1) in;
layout(std430, set = 0, binding = 0) buffer Out { float y[]; };
layout(push_constant) uniform Push { uint n; vec3 colour; } pc;
void main() { y[0] = pc.colour.x; }
