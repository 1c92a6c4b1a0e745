#version 460
// Shadow casters: a mesh into one tile of the shadow atlas (passes/shadow.rs), depth only.
#define SHADOW_CASTER
#include "shadows.glsl"

layout(push_constant) uniform Caster {
    mat4 model;
    vec4 albedo;   // w: the material's maps (MAP_ALPHA: cut-out)
    vec4 material;
    vec4 params;
    vec4 emissive; // w: the bits of the tile's index into the shadow uniforms' tiles
} caster;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec2 in_uv;
layout(location = 3) out vec2 v_uv;

void main() {
    v_uv = in_uv;
    gl_Position = shadows.from_world[floatBitsToUint(caster.emissive.w)] * caster.model * vec4(in_position, 1.0);
}
