// Clustered light lists (set 0, binding 3), binned on the CPU. Mirrors `render::clusters`:
// a header, then per cluster (first, count) into `cluster_data`, then the light indices.
#ifndef CLUSTERS_GLSL
#define CLUSTERS_GLSL
layout(set = 0, binding = 3, std430) readonly buffer Clusters {
    uvec4 cluster_grid;   // tiles x, tiles y, slices (0: no lists), tile size in pixels
    vec4 cluster_depth;   // near, slices / ln(far / near)
    uvec4 cluster_extra;  // first extra directional light in `lights`, their count
    uint cluster_data[];
};

// (first, count) of the list of the cluster holding the fragment at `frag_coord` with
// view-space z `view_z` (negative in front of the camera); count 0 beyond the last slice.
uvec2 cluster_list(vec2 frag_coord, float view_z) {
    float s = floor(log(-view_z / cluster_depth.x) * cluster_depth.y);
    if (!(s < float(cluster_grid.z))) {
        return uvec2(0u); // beyond the farthest light, or no lists (also catches NaN)
    }
    uint slice = uint(max(s, 0.0));
    uvec2 tile = min(uvec2(frag_coord) / cluster_grid.w, cluster_grid.xy - 1u);
    uint c = (slice * cluster_grid.y + tile.y) * cluster_grid.x + tile.x;
    return uvec2(cluster_data[2u * c], cluster_data[2u * c + 1u]);
}
#endif
