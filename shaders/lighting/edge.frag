#version 460
// variants: msaa-only
// MSAA edge detection (`--msaa-shading edges`), once per pixel before any light: complex
// pixels (common/complex.glsl) survive and the pipeline's stencil op sets the edge bit on
// all their samples; simple pixels are discarded. The lighting then shades simple pixels
// once and complex pixels per sample.
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"

float complex_depth(int i) {
    gb_sample = i;
    return gbuffer_depth();
}
vec3 complex_normal(int i) {
    gb_sample = i;
    return gbuffer_read(gl_FragCoord.xy).normal;
}
#include "complex.glsl"

layout(location = 0) out vec4 out_accum; // colour writes are off

void main() {
    if (!pixel_is_complex(gl_FragCoord.xy)) {
        discard; // one surface (or only sky): simple
    }
}
