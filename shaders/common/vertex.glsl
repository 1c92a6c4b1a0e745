// The scene vertex shader's body, shared by the G-buffer pass (gbuffer/geometry.vert) and
// the forward passes (forward/scene.vert). View-space outputs; with VERTEX_NO_POSITION the
// position output (location 0) is left out, for fragment shaders that do not read it.
#ifndef VERTEX_GLSL
#define VERTEX_GLSL
#include "frame.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_tangent; // xyz tangent, w handedness

#ifndef VERTEX_NO_POSITION
layout(location = 0) out vec3 v_position;
#endif
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec4 v_tangent;
layout(location = 3) out vec2 v_uv;

void scene_vertex() {
    mat4 model_view = frame.view * draw.model;
    vec4 p = model_view * vec4(in_position, 1.0);
    mat3 normal_matrix = transpose(inverse(mat3(model_view)));
#ifndef VERTEX_NO_POSITION
    v_position = p.xyz;
#endif
    v_normal = normal_matrix * in_normal;
    v_tangent = vec4(mat3(model_view) * in_tangent.xyz, in_tangent.w);
    v_uv = in_uv;
    gl_Position = frame.proj * p;
}
#endif
