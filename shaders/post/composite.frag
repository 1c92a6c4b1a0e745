#version 460
// Tonemap pass with bloom: accumulation plus the upsampled bloom chain (scaled so its
// total energy is `intensity` times the bright energy), exposure, tonemap. Meters the
// luminance for auto exposure.
#include "tonemap.glsl"
#include "meter.glsl"
layout(set = 1, binding = 0) uniform sampler2D accum;
layout(set = 1, binding = 1) uniform sampler2D bloom;
layout(push_constant) uniform Post {
    float exposure;
    uint op;
    uint meter_stride;
    float bloom_scale;   // intensity / levels
    vec2 texel;          // 1 / output size
} post;
layout(location = 0) out vec4 out_color;

void main() {
    // One bilinear tap of the (already tent-filtered) top level: keeps the sum, and costs a
    // ninth of a tent at full resolution.
    vec3 b = textureLod(bloom, gl_FragCoord.xy * post.texel, 0.0).rgb * post.bloom_scale;
    if (post.op == DISPLAY_BLOOM) {
        out_color = vec4(clamp(b, 0.0, 1.0), 1.0); // the bloom buffer alone, as it is added
        return;
    }
    vec3 hdr = texelFetch(accum, ivec2(gl_FragCoord.xy), 0).rgb + b;
    meter_add(hdr, post.meter_stride);
    float exposure = post.op >= DISPLAY_RAW ? 1.0 : post.exposure;
    out_color = vec4(tonemap(hdr * exposure, post.op), 1.0);
}
