// Per-frame data, set 0 binding 0, shared by every pass. Mirrors `render::frame::FrameUniforms`.
#ifndef FRAME_GLSL
#define FRAME_GLSL
layout(set = 0, binding = 0, std140) uniform Frame {
    mat4 view;
    mat4 proj;
    mat4 inv_proj;
    vec4 ambient;      // rgb: ambient radiance
    vec4 sun_dir;      // xyz: view-space direction towards the light
    vec4 sun_color;    // rgb: radiance; w > 0 when a directional light exists
    vec4 viewport;     // xy: size in pixels, zw: 1 / size
    uvec4 msaa;        // x: samples per pixel of the multisampled attachments (1: none)
    vec4 env_sh[9];    // the environment's irradiance / pi as SH9 (ibl.glsl), world space
    vec4 env_params;   // x: mips of the prefiltered cube - 1, y: intensity
    mat4 view_proj;      // unjittered proj * view (proj and inv_proj carry TAA's jitter)
    mat4 prev_view_proj; // the last frame's unjittered proj * view (TAA's motion)
    vec4 jitter;         // xy: the jitter of proj in NDC units
} frame;

// View-space position from a reverse-Z depth value and the pixel centre.
vec3 view_position_from_depth(vec2 frag_coord, float depth) {
    vec2 ndc = frag_coord * frame.viewport.zw * 2.0 - 1.0;
    vec4 p = frame.inv_proj * vec4(ndc, depth, 1.0);
    return p.xyz / p.w;
}

// The texels this frame's scene fills of an image at 1 / 2^shift of the output: with a render
// scale below 1 the images keep the output's size and the scene fills their top-left corner,
// so filtered and neighbour reads clamp to this, not to the image's size.
ivec2 scene_region(int shift) {
    return max(ivec2(frame.viewport.xy) >> shift, ivec2(1));
}

// How far before a region's end a bilinear read may go, in texels: a tap at a texel's centre
// still fetches the next texel (with weight 0, and 0 x NaN is NaN), so filtered reads stop
// 1/64 texel before the centre of the region's last texel; beyond it the image holds texels
// of no frame, possibly NaN.
const float LAST_TEXEL_INSET = 0.5 + 1.0 / 64.0;
#endif
