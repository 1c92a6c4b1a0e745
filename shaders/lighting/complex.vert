#version 460
// `--msaa-shading list`: one point per listed complex pixel (drawn indirectly, the count
// from the list's header), a square of one pixel over its samples, at reverse-Z depth 0
// (with compare LESS it passes on geometry samples only).
#include "frame.glsl"
#include "complex_list.glsl"

void main() {
    uint p = complex_pixels[gl_VertexIndex];
    vec2 centre = vec2(float(p & 0xffffu), float(p >> 16u)) + 0.5;
    gl_Position = vec4(centre * frame.viewport.zw * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
}
