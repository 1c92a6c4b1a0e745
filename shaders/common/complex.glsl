// MSAA complex pixels: a pixel is *complex* when its samples do not all see one surface —
// some see the sky and some geometry, their normals differ, or a sample lies off the plane
// of sample 0 (a depth discontinuity that keeps the normal, e.g. a box edge in front of a
// parallel wall). Needs frame.glsl.
#ifndef COMPLEX_GLSL
#define COMPLEX_GLSL

// The standard sample locations (Vulkan spec, "Standard sample locations") of 2, 4 and 8
// samples, relative to the pixel's top-left corner.
vec2 sample_offset(int i, int n) {
    if (n == 2) {
        return i == 0 ? vec2(0.75, 0.75) : vec2(0.25, 0.25);
    }
    if (n == 4) {
        const vec2 p4[4] = vec2[](vec2(0.375, 0.125), vec2(0.875, 0.375), vec2(0.125, 0.625), vec2(0.625, 0.875));
        return p4[i];
    }
    const vec2 p8[8] = vec2[](vec2(0.5625, 0.3125), vec2(0.4375, 0.6875), vec2(0.8125, 0.5625), vec2(0.3125, 0.1875),
                              vec2(0.1875, 0.8125), vec2(0.0625, 0.4375), vec2(0.6875, 0.9375), vec2(0.9375, 0.0625));
    return p8[i];
}

#ifndef COMPLEX_OFFSETS_ONLY
// Whether the pixel at `frag_coord` is complex, from the depth and the view-space normal of
// each sample, which the including shader provides: `float complex_depth(int sample)` and
// `vec3 complex_normal(int sample)`.
bool pixel_is_complex(vec2 frag_coord) {
    int n = int(frame.msaa.x);
    vec2 corner = floor(frag_coord);
    float d0 = complex_depth(0);
    bool sky0 = d0 <= 0.0;
    vec3 p0 = view_position_from_depth(corner + sample_offset(0, n), d0);
    vec3 n0 = complex_normal(0);
    // How far off sample 0's plane a sample may lie: 1% of the distance (depth precision and
    // the G-buffer's normal quantisation stay far below it).
    float tolerance = 0.01 * max(-p0.z, 0.05);
    bool complex = false;
    for (int i = 1; i < n && !complex; ++i) {
        float d = complex_depth(i);
        bool sky = d <= 0.0;
        if (sky != sky0) {
            complex = true; // geometry and sky
        } else if (!sky) {
            vec3 p = view_position_from_depth(corner + sample_offset(i, n), d);
            // Another surface: a normal apart, or off the plane.
            complex = dot(complex_normal(i), n0) < 0.95 || abs(dot(p - p0, n0)) > tolerance;
        }
    }
    return complex;
}
#endif // COMPLEX_OFFSETS_ONLY
#endif
