#version 460
// The `quad` light-volume method: light gl_InstanceIndex's bounding rectangle on the screen,
// at the depth of its range sphere's nearest point, so the depth test (GREATER_OR_EQUAL,
// reverse Z) rejects the pixels whose surface lies in front of the sphere. The rectangle
// bounds the projection of the sphere's view-space box: all eight corners lie in front of the
// camera, where a perspective projection keeps a convex body inside the hull of its
// projected corners. A sphere reaching the near plane covers the whole screen.
#include "frame.glsl"
#include "lights.glsl"

layout(location = 0) flat out uint v_light;

void main() {
    v_light = gl_InstanceIndex;
    vec4 pr = light_at(gl_InstanceIndex).position_range;
    vec3 c = pr.xyz;
    float r = pr.w;
    // Nothing of the sphere beyond the near plane: no area, no fragments.
    vec4 back = frame.proj * vec4(0.0, 0.0, c.z - r, 1.0);
    if (!(back.w > 0.0 && back.z < back.w)) {
        gl_Position = vec4(-2.0, -2.0, 0.5, 1.0);
        return;
    }
    // The camera looks down -z: the sphere's nearest depth is at z = c.z + r.
    vec4 front = frame.proj * vec4(0.0, 0.0, c.z + r, 1.0);
    vec2 lo = vec2(-1.0);
    vec2 hi = vec2(1.0);
    float depth = 1.0;
    if (front.w > 0.0 && front.z < front.w) {
        depth = front.z / front.w;
        lo = vec2(1.0);
        hi = vec2(-1.0);
        for (int i = 0; i < 8; i++) {
            vec3 corner = c + r * vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1) * 2.0 - r;
            vec4 p = frame.proj * vec4(corner, 1.0);
            lo = min(lo, p.xy / p.w);
            hi = max(hi, p.xy / p.w);
        }
        lo = max(lo, vec2(-1.0));
        hi = min(hi, vec2(1.0));
    }
    // Two triangles: (0,0) (1,0) (0,1), (0,1) (1,0) (1,1).
    int v = gl_VertexIndex;
    vec2 t = vec2(v == 1 || v == 4 || v == 5, v == 2 || v == 3 || v == 5);
    gl_Position = vec4(mix(lo, hi, t), depth, 1.0);
}
