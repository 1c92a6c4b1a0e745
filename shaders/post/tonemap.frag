#version 460
// Resolve subpass: HDR accumulation (input attachment) -> exposure, tonemap -> LDR output
// (the sRGB output format encodes). Meters the luminance for auto exposure.
#include "tonemap.glsl"
#include "meter.glsl"
layout(input_attachment_index = 0, set = 1, binding = 0) uniform subpassInput accum;
layout(push_constant) uniform Post {
    float exposure;
    uint op;
    uint meter_stride; // 0: no metering
} post;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 hdr = subpassLoad(accum).rgb;
    meter_add(hdr, post.meter_stride);
    float exposure = post.op >= DISPLAY_RAW ? 1.0 : post.exposure;
    out_color = vec4(tonemap(hdr * exposure, post.op), 1.0);
}
