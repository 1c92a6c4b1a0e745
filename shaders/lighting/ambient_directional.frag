#version 460
// variants: msaa per-sample
// Ambient plus the directional light, one full-screen pass over the G-buffer, times AO.
layout(early_fragment_tests) in;
#include "frame.glsl"
#include "shadows.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"

layout(location = 0) out vec4 out_accum;

void main() {
    Surface s = gbuffer_read(gbuffer_coord());
    vec3 c = ambient_term(s, frame.ambient.rgb);
    if (frame.sun_color.w > 0.0) {
        vec3 l = normalize(frame.sun_dir.xyz);
        c += blinn_phong(s, l, frame.sun_color.rgb) * sun_shadow(s.position, s.normal, l); // shadows.glsl
    }
    // Ambient occlusion darkens the ambient and directional terms (1 with SSAO off).
    out_accum = vec4(c * gbuffer_ao(gbuffer_coord()), 1.0);
}
