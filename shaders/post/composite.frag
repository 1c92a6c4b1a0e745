#version 460
// variants: msaa
// Tonemap pass with bloom: accumulation plus the upsampled bloom chain (scaled so its
// total energy is `intensity` times the bright energy), exposure, tonemap. Meters the
// luminance for auto exposure. With MSAA the accumulation is multisampled: each sample is
// tonemapped (with the bloom added) before averaging, as in the resolve subpass.
#include "frame.glsl"
#include "bloom.glsl"
#include "tonemap.glsl"
#include "meter.glsl"
#ifdef MSAA
layout(set = 1, binding = 0) uniform sampler2DMS accum;
#else
layout(set = 1, binding = 0) uniform sampler2D accum;
#endif
layout(set = 1, binding = 1) uniform sampler2D bloom;
layout(push_constant) uniform Post {
    float exposure;
    uint op;
    uint meter_stride;
    float bloom_scale;   // intensity / levels
    vec2 texel;          // 1 / output size
    vec2 bloom_region;   // the bloom texels this frame's scene filled (render scale)
} post;
layout(location = 0) out vec4 out_color;

void main() {
    // One bilinear tap of the (already tent-filtered) top level: keeps the sum, and costs a
    // ninth of a tent at full resolution.
    vec3 b = textureLod(bloom, SCENE_CLAMP(gl_FragCoord.xy * post.texel, (post.bloom_region - LAST_TEXEL_INSET) / vec2(textureSize(bloom, 0))), 0.0).rgb * post.bloom_scale;
    if (post.op == DISPLAY_BLOOM) {
        out_color = vec4(clamp(b, 0.0, 1.0), 1.0); // the bloom buffer alone, as it is added
        return;
    }
    float exposure = post.op >= DISPLAY_RAW ? 1.0 : post.exposure;
#ifdef MSAA
    int n = int(frame.msaa.x);
    vec3 mean = vec3(0.0);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < n; ++i) {
        vec3 hdr = texelFetch(accum, ivec2(gl_FragCoord.xy), i).rgb + b;
        mean += hdr;
        sum += tonemap(hdr * exposure, post.op);
    }
    meter_add(mean / float(n), post.meter_stride);
    out_color = vec4(sum / float(n), 1.0);
#else
    vec3 hdr = texelFetch(accum, ivec2(gl_FragCoord.xy), 0).rgb + b;
    meter_add(hdr, post.meter_stride);
    out_color = vec4(tonemap(hdr * exposure, post.op), 1.0);
#endif
}
