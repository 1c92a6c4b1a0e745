#version 460
// A render scale below 1 without TAA: the tonemapped image's top-left corner (the part the
// scene rendered) stretched bilinearly over the output.
#include "frame.glsl"
layout(set = 1, binding = 0) uniform sampler2D ldr;
layout(push_constant) uniform Upscale {
    vec2 texel; // 1 / output size (also the LDR image's size)
    vec2 scale; // the rendered part's size / the image's size
} up;
layout(location = 0) out vec4 out_color;

void main() {
    vec2 uv = gl_FragCoord.xy * up.texel * up.scale;
    // Stay inside the rendered part: outside it the image holds nothing of this frame.
    uv = clamp(uv, 0.5 * up.texel, up.scale - LAST_TEXEL_INSET * up.texel);
    out_color = vec4(textureLod(ldr, uv, 0.0).rgb, 1.0);
}
