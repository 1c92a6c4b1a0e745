#version 460
// `--msaa-shading list`, the COMPOSE subpass: every sample of a pixel gets the pixel's light
// from the single-sampled LIGHTING subpass (one invocation per pixel, written to all the
// samples it covers); complex pixels are shaded again per sample after this.
#include "gbuffer.glsl"

// The input after the G-buffer targets and depth (set 1: after the AO texture).
layout(input_attachment_index = GBUFFER_TARGETS + 1, set = 1, binding = GBUFFER_TARGETS + 2) uniform subpassInput
    pixel_accum;
layout(location = 0) out vec4 out_accum;

void main() {
    out_accum = subpassLoad(pixel_accum);
}
