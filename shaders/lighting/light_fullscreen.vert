#version 460
// Full-screen triangle for one light (the `fullscreen` light-volume method and extra
// directional lights); the light index comes from the instance index.
layout(location = 0) flat out uint v_light;
void main() {
    v_light = gl_InstanceIndex;
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
