#version 460
#include "frame.glsl"
#include "draw.glsl"
#define GBUFFER_WRITE
#include "gbuffer.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;

void main() {
    GeometrySample g;
    g.position = v_position;
    g.normal = normalize(v_normal);
    // Gram-Schmidt: tangent orthogonal to the interpolated normal.
    vec3 t = v_tangent.xyz - g.normal * dot(g.normal, v_tangent.xyz);
    g.tangent = length(t) > 1e-6 ? normalize(t) : vec3(1.0, 0.0, 0.0);
    g.bitangent = cross(g.normal, g.tangent) * (v_tangent.w < 0.0 ? -1.0 : 1.0);
    g.normal_map = vec3(0.0, 0.0, 1.0);
    g.albedo = draw.albedo.rgb;
    g.specular = draw.specular.rgb;
    g.shininess = draw.specular.a;
    gbuffer_write(g);
}
