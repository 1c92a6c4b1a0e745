#version 460
// Depth-aware blur and upsample of the half-resolution SSAO term: a 4x4 window of raw
// texels (every rotation of the noise tile once) around each full-resolution pixel; texels
// whose pixel lies at another depth (across an edge) get no weight.
#include "frame.glsl"
layout(set = 1, binding = 0) uniform sampler2D ao_raw;
layout(set = 1, binding = 1) uniform sampler2D depth_tex;
layout(location = 0) out vec4 out_ao;

float view_z(ivec2 px) {
    float d = texelFetch(depth_tex, px, 0).r;
    return d <= 0.0 ? -1e30 : -frame.proj[3][2] / d;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 size = ivec2(frame.viewport.xy);
    ivec2 raw_size = textureSize(ao_raw, 0);
    float zc = view_z(px);
    if (zc < -1e29) {
        out_ao = vec4(1.0);
        return;
    }
    ivec2 c = px / 2;
    float sum = 0.0;
    float weight = 0.0;
    float tolerance = 0.02 + 0.02 * abs(zc);
    for (int y = -2; y < 2; ++y) {
        for (int x = -2; x < 2; ++x) {
            ivec2 q = clamp(c + ivec2(x, y), ivec2(0), raw_size - 1);
            float w = max(0.0, 1.0 - abs(view_z(min(q * 2, size - 1)) - zc) / tolerance);
            sum += texelFetch(ao_raw, q, 0).r * w;
            weight += w;
        }
    }
    out_ao = vec4(weight > 0.0 ? sum / weight : texelFetch(ao_raw, clamp(c, ivec2(0), raw_size - 1), 0).r);
}
