#version 460
// variants: msaa
// Resolve subpass: HDR accumulation (input attachment) -> exposure, tonemap -> LDR output
// (the sRGB output format encodes). Meters the luminance for auto exposure. With MSAA the
// accumulation is multisampled: each sample is tonemapped, then the results are averaged,
// so an edge between a bright and a dark surface blends in display space (averaging HDR
// first would let the bright sample dominate and the edge alias after tonemapping).
#include "frame.glsl"
#include "tonemap.glsl"
#include "meter.glsl"
#ifdef MSAA
layout(input_attachment_index = 0, set = 1, binding = 0) uniform subpassInputMS accum;
#else
layout(input_attachment_index = 0, set = 1, binding = 0) uniform subpassInput accum;
#endif
layout(push_constant) uniform Post {
    float exposure;
    uint op;
    uint meter_stride; // 0: no metering
} post;
layout(location = 0) out vec4 out_color;

void main() {
    float exposure = post.op >= DISPLAY_RAW ? 1.0 : post.exposure;
#ifdef MSAA
    int n = int(frame.msaa.x);
    vec3 mean = vec3(0.0);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < n; ++i) {
        vec3 hdr = subpassLoad(accum, i).rgb;
        mean += hdr;
        sum += tonemap(hdr * exposure, post.op);
    }
    meter_add(mean / float(n), post.meter_stride);
    out_color = vec4(sum / float(n), 1.0);
#else
    vec3 hdr = subpassLoad(accum).rgb;
    meter_add(hdr, post.meter_stride);
    out_color = vec4(tonemap(hdr * exposure, post.op), 1.0);
#endif
}
