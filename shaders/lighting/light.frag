#version 460
// variants: cookies msaa per-sample
// Shades one point/spot/directional light over the G-buffer, added to the accumulation.
layout(early_fragment_tests) in;
#include "frame.glsl"
#include "lights.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"

layout(location = 0) flat in uint v_light;
layout(location = 0) out vec4 out_accum;

void main() {
    if (gbuffer_depth() <= 0.0) {
        discard; // sky: no surface here
    }
    Surface s = gbuffer_read(gbuffer_coord());
    GpuLight l = light_at(v_light);
    // Extra directional lights are occluded like the first one (ambient_directional.frag).
    float ao = l.radiance_type.w == LIGHT_DIRECTIONAL ? gbuffer_ao(gbuffer_coord()) : 1.0;
    out_accum = vec4(light_contribution(s, l) * ao, 0.0);
}
