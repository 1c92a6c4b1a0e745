#version 460
// variants: msaa-only
// MSAA edge detection, once per pixel before any light: a pixel is *complex* when its
// samples do not all see one surface — some see the sky and some geometry, their normals
// differ, or a sample lies off the plane of sample 0 (a depth discontinuity that keeps the
// normal, e.g. a box edge in front of a parallel wall). Complex pixels survive and the
// pipeline's stencil op sets the edge bit on all their samples; simple pixels are
// discarded. The lighting then shades simple pixels once and complex pixels per sample.
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"

layout(location = 0) out vec4 out_accum; // colour writes are off

// The standard sample locations (Vulkan spec, "Standard sample locations") of 2, 4 and 8
// samples, relative to the pixel's top-left corner.
vec2 sample_offset(int i, int n) {
    if (n == 2) {
        return i == 0 ? vec2(0.75, 0.75) : vec2(0.25, 0.25);
    }
    if (n == 4) {
        const vec2 p4[4] = vec2[](vec2(0.375, 0.125), vec2(0.875, 0.375), vec2(0.125, 0.625), vec2(0.625, 0.875));
        return p4[i];
    }
    const vec2 p8[8] = vec2[](vec2(0.5625, 0.3125), vec2(0.4375, 0.6875), vec2(0.8125, 0.5625), vec2(0.3125, 0.1875),
                              vec2(0.1875, 0.8125), vec2(0.0625, 0.4375), vec2(0.6875, 0.9375), vec2(0.9375, 0.0625));
    return p8[i];
}

void main() {
    int n = int(frame.msaa.x);
    vec2 corner = floor(gl_FragCoord.xy);
    gb_sample = 0;
    bool sky0 = gbuffer_depth() <= 0.0;
    Surface s0 = gbuffer_read(corner + sample_offset(0, n));
    // How far off sample 0's plane a sample may lie: 1% of the distance (depth precision and
    // the G-buffer's normal quantisation stay far below it).
    float tolerance = 0.01 * max(-s0.position.z, 0.05);
    for (int i = 1; i < n; ++i) {
        gb_sample = i;
        bool sky = gbuffer_depth() <= 0.0;
        if (sky != sky0) {
            return; // geometry and sky: complex
        }
        if (sky) {
            continue;
        }
        Surface s = gbuffer_read(corner + sample_offset(i, n));
        if (dot(s.normal, s0.normal) < 0.95 || abs(dot(s.position - s0.position, s0.normal)) > tolerance) {
            return; // another surface: complex
        }
    }
    discard; // one surface (or only sky): simple
}
