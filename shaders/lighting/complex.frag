#version 460
// variants: cookies per-sample-only
// `--msaa-shading list`, the COMPOSE subpass: a geometry sample of a complex pixel, shaded in
// full (ambient, the sun, the point and spot lights of its cluster, the extra directional
// lights), replacing the pixel's single-sampled light. One invocation per sample.
layout(early_fragment_tests) in;
#include "frame.glsl"
#include "lights.glsl"
#include "clusters.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"
#include "base_light.glsl"

layout(location = 0) out vec4 out_accum;

void main() {
    Surface s = gbuffer_read(gbuffer_coord());
    vec3 c = base_light(s, gbuffer_coord());
    uvec2 list = cluster_list(gbuffer_coord(), s.position.z);
    add_cluster_lights(c, s, list);
    // Extra directional lights are occluded like the first one.
    float ao = gbuffer_ao(gbuffer_coord());
    uvec2 extra = cluster_extra();
    for (uint k = 0u; k < extra.y; ++k) {
        c += light_contribution(s, light_at(extra.x + k)) * ao;
    }
    out_accum = vec4(c, 1.0);
}
