#version 460
// variants: msaa
// Depth-aware blur of the half-resolution SSAO term: a 4x4 window of raw texels (every
// rotation of the noise tile once); texels whose pixel lies at another depth (across an
// edge) get no weight. Writes the AO and the texel's view z, which the lighting pass's
// depth-aware upsample compares (gbuffer_ao).
#include "frame.glsl"
layout(set = 1, binding = 0) uniform sampler2D ao_raw;
#ifdef MSAA
layout(set = 1, binding = 1) uniform sampler2DMS depth_tex; // texelFetch: sample 0
#else
layout(set = 1, binding = 1) uniform sampler2D depth_tex;
#endif
layout(location = 0) out vec4 out_ao;

// View-space z of the full-resolution pixel a half-resolution texel stands for.
float view_z(ivec2 q) {
    ivec2 size = ivec2(frame.viewport.xy);
    float d = texelFetch(depth_tex, min(q * 2, size - 1), 0).r;
    return d <= 0.0 ? -1e30 : -frame.proj[3][2] / d;
}

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
    ivec2 size = scene_region(1);
    float zc = view_z(c);
    if (zc < -1e29) {
        out_ao = vec4(1.0, -65000.0, 0.0, 0.0); // sky
        return;
    }
    float sum = 0.0;
    float weight = 0.0;
    float tolerance = 0.02 + 0.02 * abs(zc);
    for (int y = -2; y < 2; ++y) {
        for (int x = -2; x < 2; ++x) {
            ivec2 q = clamp(c + ivec2(x, y), ivec2(0), size - 1);
            float w = max(0.0, 1.0 - abs(view_z(q) - zc) / tolerance);
            sum += texelFetch(ao_raw, q, 0).r * w;
            weight += w;
        }
    }
    out_ao = vec4(weight > 0.0 ? sum / weight : texelFetch(ao_raw, c, 0).r, zc, 0.0, 0.0);
}
