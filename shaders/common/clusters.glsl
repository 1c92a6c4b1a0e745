// Clustered light lists (set 0, binding 3), binned on the CPU: a uniform texel buffer of
// R32_UINT words (a texel fetch, gathered across the SIMD row; see lights.glsl). Mirrors
// `render::clusters`: a header of 12 words
//   0..4  tiles x, tiles y, slices (0: no lists), tile size in pixels
//   4..6  near, slices / ln(far / near) (float bits)
//   6     the first spot light in the light array (points come before spots)
//   8..10 first extra directional light in the light array, their count
// then from word 12 (`cluster_light`) per cluster (first, count), then the light indices.
#ifndef CLUSTERS_GLSL
#define CLUSTERS_GLSL
#include "lights.glsl"
layout(set = 0, binding = 3) uniform usamplerBuffer cluster_words;

uint cluster_word(uint i) {
    return texelFetch(cluster_words, int(i)).x;
}

// Word `i` after the header: a cluster's (first, count) or an entry of a list.
uint cluster_light(uint i) {
    return cluster_word(12u + i);
}

// (first, count) of the extra directional lights in the light array.
uvec2 cluster_extra() {
    return uvec2(cluster_word(8u), cluster_word(9u));
}

// (first, count) of the list of the cluster holding the fragment at `frag_coord` with
// view-space z `view_z` (negative in front of the camera); count 0 beyond the last slice.
uvec2 cluster_list(vec2 frag_coord, float view_z) {
    uvec4 grid = uvec4(cluster_word(0u), cluster_word(1u), cluster_word(2u), cluster_word(3u));
    vec2 depth = uintBitsToFloat(uvec2(cluster_word(4u), cluster_word(5u)));
    float s = floor(log(-view_z / depth.x) * depth.y);
    if (!(s < float(grid.z))) {
        return uvec2(0u); // beyond the farthest light, or no lists (also catches NaN)
    }
    uint slice = uint(max(s, 0.0));
    uvec2 tile = min(uvec2(frag_coord) / grid.w, grid.xy - 1u);
    uint c = (slice * grid.y + tile.y) * grid.x + tile.x;
    return uvec2(cluster_light(2u * c), cluster_light(2u * c + 1u));
}

// Adds the lights of cluster list `list` (cluster_list) at `s` to `c`, in list order. A list
// is ascending and the light array holds points before spots, so it runs points, then spots:
// two loops, each with the code of its own kind only (lights.glsl, point_contribution).
void add_cluster_lights(inout vec3 c, Surface s, uvec2 list) {
    uint first_spot = cluster_word(6u);
    uint k = 0u;
    for (; k < list.y; ++k) {
        uint i = cluster_light(list.x + k);
        if (i >= first_spot) {
            break;
        }
        c += point_contribution(s, light_at(i));
    }
    for (; k < list.y; ++k) {
        c += spot_contribution(s, light_at(cluster_light(list.x + k)));
    }
}
#endif
