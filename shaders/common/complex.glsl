// MSAA complex pixels: a pixel is *complex* when its samples do not all see one surface —
// some see the sky and some geometry, their normals differ, or a sample lies off the plane
// of sample 0 (a depth discontinuity that keeps the normal, e.g. a box edge in front of a
// parallel wall). Needs frame.glsl and gbuffer.glsl with GBUFFER_READ in its per-pixel MSAA
// variant (`gb_sample` selects the sample read).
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

// Whether the pixel at `frag_coord` is complex. Leaves `gb_sample` at -1 (the pixel).
bool pixel_is_complex(vec2 frag_coord) {
    int n = int(frame.msaa.x);
    vec2 corner = floor(frag_coord);
    gb_sample = 0;
    bool sky0 = gbuffer_depth() <= 0.0;
    Surface s0 = gbuffer_read(corner + sample_offset(0, n));
    // How far off sample 0's plane a sample may lie: 1% of the distance (depth precision and
    // the G-buffer's normal quantisation stay far below it).
    float tolerance = 0.01 * max(-s0.position.z, 0.05);
    bool complex = false;
    for (int i = 1; i < n && !complex; ++i) {
        gb_sample = i;
        bool sky = gbuffer_depth() <= 0.0;
        if (sky != sky0) {
            complex = true; // geometry and sky
        } else if (!sky) {
            Surface s = gbuffer_read(corner + sample_offset(i, n));
            // Another surface: a normal apart, or off the plane.
            complex = dot(s.normal, s0.normal) < 0.95 || abs(dot(s.position - s0.position, s0.normal)) > tolerance;
        }
    }
    gb_sample = -1;
    return complex;
}
#endif
