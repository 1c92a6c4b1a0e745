#version 460
// Flat colour for light-volume debug drawing: wireframes (colour of the light) and the
// stencil-coverage heat map (one count per shading light, additive).
#include "frame.glsl"
#include "lights.glsl"
layout(push_constant) uniform View {
    uint view;
} dbg;
layout(location = 0) flat in uint v_light;
layout(location = 0) out vec4 out_accum;

void main() {
    if (dbg.view == 7u) {
        vec3 c = light_at(v_light).radiance_type.rgb;
        out_accum = vec4(0.35 * c / max(max(c.r, max(c.g, c.b)), 1e-3), 0.0);
    } else {
        out_accum = vec4(1.0 / 64.0, 0.0, 0.0, 0.0); // heat: 64 lights saturate
    }
}
