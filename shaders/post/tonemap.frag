#version 460
// HDR accumulation -> LDR output (the sRGB output format encodes).
#include "tonemap.glsl"
layout(input_attachment_index = 0, set = 0, binding = 0) uniform subpassInput accum;
layout(push_constant) uniform Post {
    float exposure;
    uint op;
} post;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 hdr = subpassLoad(accum).rgb;
    float exposure = post.op >= DISPLAY_RAW ? 1.0 : post.exposure;
    out_color = vec4(tonemap(hdr * exposure, post.op), 1.0);
}
