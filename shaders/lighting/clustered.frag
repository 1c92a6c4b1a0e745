#version 460
// variants: cookies msaa per-sample
// `--light-volumes clustered`: every point and spot light in one full-screen draw. The pixel
// finds its cluster from its depth and loops over the cluster's list; the light-heat view
// shows the list's length instead (1/64 per light, like the volume methods' heat map).
// With counters on it adds the list lengths it reads to the frame's meter buffer (64-bit).
// With flag bit 1 it also writes the base (ambient + sun) in place of the separate base draw:
// one G-buffer read and one blend per pixel instead of two.
layout(early_fragment_tests) in;
#include "frame.glsl"
#include "lights.glsl"
#include "clusters.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"
#include "base_light.glsl"

layout(push_constant) uniform View {
    uint view; // mirrors render::DebugView
    uint flags; // bit 0: count the list reads; bit 1: write the base too (blend: replace)
} dbg;
#include "list_meter.glsl"

layout(location = 0) out vec4 out_accum;

#define VIEW_LIGHT_HEAT 8u

void main() {
    float depth = gbuffer_depth();
    if (depth <= 0.0) {
        discard; // sky: no surface here
    }
    uvec2 list = cluster_list(gbuffer_coord(), view_position_from_depth(gbuffer_coord(), depth).z);
    if (dbg.view == VIEW_LIGHT_HEAT) {
        out_accum = vec4(float(list.y) / 64.0, 0.0, 0.0, 0.0);
        return;
    }
    if (CFG_COUNTERS && (dbg.flags & 1u) != 0u) {
        count_list_reads(0, list.y);
    }
    bool base = (dbg.flags & 2u) != 0u;
    if (list.y == 0u && !base) {
        discard;
    }
    Surface s = gbuffer_read(gbuffer_coord());
    vec3 c = base ? base_light(s, gbuffer_coord()) : vec3(0.0);
    add_cluster_lights(c, s, list);
    out_accum = vec4(c, base ? 1.0 : 0.0);
}
