#version 460
// variants: cookies
// Translucent surfaces (opacity d < 1), drawn back to front after lighting with straight
// alpha blending; both faces are lit (the normal faces the viewer). The forward reference's
// version: every light, no lists (translucent.frag uses the cluster lists).

#include "forward.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;
layout(location = 0) out vec4 out_accum;

void main() {
    MaterialSample m = sample_material(v_uv);
    vec3 n = gl_FrontFacing ? v_normal : -v_normal;
    // Unlit materials (glTF KHR_materials_unlit) show their colour, whatever the lights.
    bool unlit = (uint(draw.albedo.w + 0.5) & MAP_UNLIT) != 0u;
    vec3 c = unlit ? m.base_color : forward_shade(v_position, n, v_tangent, m);
    out_accum = vec4(c, draw.params.x * m.alpha);
}
