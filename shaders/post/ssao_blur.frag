#version 460
// Depth-aware 4x4 blur of the raw SSAO term: the 4x4 window covers every rotation of the
// noise tile once; neighbours at a different depth (across an edge) get no weight.
#include "frame.glsl"
layout(set = 1, binding = 0) uniform sampler2D ao_raw;
layout(set = 1, binding = 1) uniform sampler2D depth_tex;
layout(location = 0) out vec4 out_ao;

float view_z(ivec2 px) {
    float d = texelFetch(depth_tex, px, 0).r;
    return d <= 0.0 ? -1e30 : view_position_from_depth(vec2(px) + 0.5, d).z;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 size = ivec2(frame.viewport.xy);
    float zc = view_z(px);
    if (zc < -1e29) {
        out_ao = vec4(1.0);
        return;
    }
    float sum = 0.0;
    float weight = 0.0;
    for (int y = -2; y < 2; ++y) {
        for (int x = -2; x < 2; ++x) {
            ivec2 q = clamp(px + ivec2(x, y), ivec2(0), size - 1);
            float w = max(0.0, 1.0 - abs(view_z(q) - zc) / (0.02 + 0.02 * abs(zc)));
            sum += texelFetch(ao_raw, q, 0).r * w;
            weight += w;
        }
    }
    out_ao = vec4(weight > 0.0 ? sum / weight : texelFetch(ao_raw, px, 0).r);
}
