// The scene vertex shader's body, shared by the G-buffer pass (gbuffer/geometry.vert) and
// the forward passes (forward/scene.vert). View-space outputs; with VERTEX_NO_POSITION the
// position output (location 0) is left out, for fragment shaders that do not read it; with
// VERTEX_UV_ONLY only the texture coordinates (forward/emission.vert).
#ifndef VERTEX_GLSL
#define VERTEX_GLSL
#include "frame.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 in_position;
#ifdef VERTEX_UV_ONLY
// Position and uv only (render::scene_gpu::position_uv_vertex).
layout(location = 1) in vec2 in_uv;
#else
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent; // xyz tangent, w handedness
#endif

#ifdef VERTEX_UV_ONLY
#define VERTEX_NO_POSITION
#endif
#ifndef VERTEX_NO_POSITION
layout(location = 0) out vec3 v_position;
#endif
#ifndef VERTEX_UV_ONLY
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec4 v_tangent;
#endif
layout(location = 3) out vec2 v_uv;
// The same depth in every program that includes this file (no fused multiply-adds chosen
// per program): the deferred FORWARD subpass draws emissive surfaces again over the
// G-buffer pass's depth (passes/translucent.rs). `invariant` would say it too, but Mesa
// warns about the decoration on gl_PerVertex's member.
precise gl_Position;

void scene_vertex() {
    mat4 model_view = frame.view * draw.model;
    vec4 p = model_view * vec4(in_position, 1.0);
#ifndef VERTEX_NO_POSITION
    v_position = p.xyz;
#endif
#ifndef VERTEX_UV_ONLY
    mat3 normal_matrix = transpose(inverse(mat3(model_view)));
    v_normal = normal_matrix * in_normal;
    v_tangent = vec4(mat3(model_view) * in_tangent.xyz, in_tangent.w);
#endif
    v_uv = in_uv;
    gl_Position = frame.proj * p;
}
#endif
