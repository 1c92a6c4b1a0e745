#version 460
// `--msaa-shading list`, in the single-sampled LIGHTING subpass, once per pixel over the
// whole frame (sky included): appends each complex pixel to the complex-pixel list, whose
// header is the compose subpass's indirect draw of one point per pixel. Writes no colour.
//
// A pixel is complex when its samples do not all see one surface: some see the sky and some
// geometry, their normals differ, or a sample lies off the plane of sample 0 (a depth
// discontinuity that keeps the normal, e.g. a box edge in front of a parallel wall). Tested
// from sample 0 against the mean of the samples (the geometry subpass's resolves), which
// is sample 0 itself where every sample sees one plane: the mean normal against sample 0's
// normal, the mean depth against the depth sample 0's plane has at the pixel centre (where
// a plane's mean depth lies, with the standard sample positions). One sample off by an
// angle or a distance moves the mean by a quarter of it: the tolerances are a quarter of
// those of the per-sample test of `--msaa-shading edges` (common/complex.glsl).
//
// Reads, besides the single-sampled targets and mean depth (set 1 from binding 0), the
// multisampled normal target and sample 0's depth, the subpass's inputs after them.
#include "frame.glsl"
#define GBUFFER_READ
#include "gbuffer.glsl"
#define COMPLEX_OFFSETS_ONLY
#include "complex.glsl"
#include "complex_list.glsl"

layout(input_attachment_index = GBUFFER_TARGETS + 1, set = 1, binding = GBUFFER_TARGETS + 2) uniform subpassInputMS
    ms_normal;
layout(input_attachment_index = GBUFFER_TARGETS + 2, set = 1, binding = GBUFFER_TARGETS + 3) uniform subpassInput
    depth0;

layout(location = 0) out vec4 out_accum; // colour writes are off

bool complex_from_the_mean() {
    float mean = gbuffer_depth();
    float d0 = subpassLoad(depth0).r;
    if (d0 <= 0.0) {
        return mean > 0.0; // sample 0 sees the sky: complex where another sees geometry
    }
    vec3 n0 = gbuffer_normal_texel(subpassLoad(ms_normal, 0));
    vec3 mean_normal = gbuffer_normal_texel(gbuffer_normal_target());
    vec3 p0 = view_position_from_depth(floor(gl_FragCoord.xy) + sample_offset(0, int(frame.msaa.x)), d0);
    vec3 centre = view_position_from_depth(gl_FragCoord.xy, mean);
    // A quarter of 18 degrees, a quarter of 1% of the distance.
    float tolerance = 0.0025 * max(-p0.z, 0.05);
    return dot(mean_normal, n0) < 0.9969 || abs(dot(centre - p0, n0)) > tolerance;
}

void main() {
    if (complex_from_the_mean()) {
        uint i = atomicAdd(complex_count, 1u);
        uvec2 p = uvec2(gl_FragCoord.xy);
        complex_pixels[i] = p.x | (p.y << 16u);
    }
    discard;
}
