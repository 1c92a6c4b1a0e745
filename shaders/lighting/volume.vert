#version 460
// Light volume (unit icosphere or cone) placed by the light's view-space transform;
// the light index comes from the instance index.
#include "frame.glsl"
#include "lights.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 0) flat out uint v_light;

void main() {
    v_light = gl_InstanceIndex;
    gl_Position = frame.proj * (light_at(gl_InstanceIndex).volume * vec4(in_position, 1.0));
}
