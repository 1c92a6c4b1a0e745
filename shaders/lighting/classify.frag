#version 460
// variants: msaa-only
// `--msaa-shading list`, in the single-sampled LIGHTING subpass, once per pixel over the
// whole frame (sky included): appends each complex pixel (common/complex.glsl) to the
// complex-pixel list, whose header is the compose subpass's indirect draw of one point per
// pixel. Writes no colour.
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"
#include "complex.glsl"
#include "complex_list.glsl"

layout(location = 0) out vec4 out_accum; // colour writes are off

void main() {
    if (pixel_is_complex(gl_FragCoord.xy)) {
        uint i = atomicAdd(complex_count, 1u);
        uvec2 p = uvec2(gl_FragCoord.xy);
        complex_pixels[i] = p.x | (p.y << 16u);
    }
    discard;
}
