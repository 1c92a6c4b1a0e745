#version 460
// variants: motion
// The G-buffer pass's vertex shader, per preset: presets that rebuild the position from
// depth (GBUFFER_POSITION_FROM_DEPTH) get no position output. The `+motion` variant (TAA)
// also hands on the unjittered clip positions of this frame and the last.
#include "gbuffer.glsl"
#ifdef GBUFFER_POSITION_FROM_DEPTH
#define VERTEX_NO_POSITION
#endif
#include "vertex.glsl"

#ifdef MOTION
#include "motion.glsl"
#include "geometry_variant.glsl"
layout(location = 4) out vec4 v_clip;
layout(location = 5) out vec4 v_prev_clip;
#endif

void main() {
    scene_vertex();
#ifdef MOTION
    if (WRITE_MOTION) {
        v_clip = frame.view_proj * (draw.model * vec4(in_position, 1.0));
        v_prev_clip = frame.prev_view_proj * (prev_model(gl_InstanceIndex) * vec4(in_position, 1.0));
    } else {
        v_clip = vec4(0.0, 0.0, 0.0, 1.0);
        v_prev_clip = v_clip;
    }
#endif
}
