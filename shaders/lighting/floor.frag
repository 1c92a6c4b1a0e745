#version 460
// variants: msaa
// The floor of a lighting draw (`bench`'s floor column, `Settings::lighting_floor`): one
// full-screen triangle over geometry pixels that reads every G-buffer input and depth and
// writes the accumulation, with no lighting maths. Every lighting figure reads as a multiple
// of it: what a lighting pass costs above it is its own work.
layout(early_fragment_tests) in;
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"

layout(location = 0) out vec4 out_accum;

void main() {
    // Each input reaches the output, so none is optimised away.
    vec4 t = GB_LOAD(gb_in0);
#if GBUFFER_TARGETS > 1
    t += GB_LOAD(gb_in1);
#endif
#if GBUFFER_TARGETS > 2
    t += GB_LOAD(gb_in2);
#endif
#if GBUFFER_TARGETS > 3
    t += GB_LOAD(gb_in3) + GB_LOAD(gb_in4) + GB_LOAD(gb_in5) + GB_LOAD(gb_in6);
#endif
    out_accum = vec4(t.rgb * (1.0 / 16.0), gbuffer_depth());
}
