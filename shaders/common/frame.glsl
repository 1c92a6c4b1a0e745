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
#endif
