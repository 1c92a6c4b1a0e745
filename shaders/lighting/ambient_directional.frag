#version 460
// variants: msaa per-sample
// Ambient plus the directional light, one full-screen pass over the G-buffer, times AO.
layout(early_fragment_tests) in;
#include "frame.glsl"
#include "shadows.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"
#include "base_light.glsl"

layout(location = 0) out vec4 out_accum;

void main() {
    out_accum = vec4(base_light(gbuffer_read(gbuffer_coord()), gbuffer_coord()), 1.0);
}
