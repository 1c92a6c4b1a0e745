#version 460
#include "frame.glsl"
#include "material.glsl"
#define GBUFFER_WRITE
#include "gbuffer.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec4 v_tangent;
layout(location = 3) in vec2 v_uv;

void main() {
    MaterialSample m = sample_material(v_uv);
    GeometrySample g;
    g.position = v_position;
    tangent_frame(v_normal, v_tangent, g.normal, g.tangent, g.bitangent);
    g.normal_map = m.normal_ts;
    g.albedo = m.albedo;
    g.specular = m.specular;
    g.shininess = m.shininess;
    gbuffer_write(g);
}
