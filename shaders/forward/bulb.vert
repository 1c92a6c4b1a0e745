#version 460
// A light bulb: a small sphere at a point or spot light's position, one instance per light.
#include "frame.glsl"
#include "lights.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 0) flat out uint v_light;
layout(push_constant) uniform Bulb {
    float radius; // world units
} bulb;

void main() {
    v_light = gl_InstanceIndex;
    vec3 centre = light_at(gl_InstanceIndex).position_range.xyz;
    gl_Position = frame.proj * vec4(centre + in_position * bulb.radius, 1.0);
}
