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

// The kind of light the pipeline draws (`passes::lighting::rates::Kind`): 1 point, 2 spot,
// 3 directional. Each draw holds lights of one kind, so the other kinds' code is compiled
// out (lavapipe would run it under masks for every light); 0 tests the light's own type.
layout(constant_id = 9) const int LIGHT_KIND = 0;

vec3 contribution(Surface s, GpuLight l) {
    if (LIGHT_KIND == 1) {
        return point_contribution(s, l);
    } else if (LIGHT_KIND == 2) {
        return spot_contribution(s, l);
    } else if (LIGHT_KIND == 3) {
        return surface_light(s, -l.direction_cos_outer.xyz, l.radiance_type.rgb);
    }
    return light_contribution(s, l);
}

void main() {
    if (gbuffer_depth() <= 0.0) {
        discard; // sky: no surface here
    }
    Surface s = gbuffer_read(gbuffer_coord());
    GpuLight l = light_at(v_light);
    // Extra directional lights are occluded like the first one (ambient_directional.frag).
    bool directional = LIGHT_KIND == 3 || (LIGHT_KIND == 0 && l.radiance_type.w == LIGHT_DIRECTIONAL);
    float ao = directional ? gbuffer_ao(gbuffer_coord()) : 1.0;
    out_accum = vec4(contribution(s, l) * ao, 0.0);
}
