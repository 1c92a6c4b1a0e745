// Auto-exposure metering: the tonemap adds the log2 luminance of every stride-th pixel
// (each axis) to a per-frame-slot storage buffer, fixed point 1/64, clamped to 2^±16.
// The CPU reads it after the frame (`render::exposure`). Set 0 binding 2.
#ifndef METER_GLSL
#define METER_GLSL
layout(set = 0, binding = 2, std430) buffer Meter {
    int log_sum;
    uint samples;
} meter;
void meter_add(vec3 hdr, uint stride) {
    ivec2 px = ivec2(gl_FragCoord.xy);
    if (stride == 0u || (uint(px.x) % stride) != 0u || (uint(px.y) % stride) != 0u) {
        return;
    }
    float l = max(dot(max(hdr, vec3(0.0)), vec3(0.2126, 0.7152, 0.0722)), 1.0 / 65536.0);
    atomicAdd(meter.log_sum, int(round(clamp(log2(l), -16.0, 16.0) * 64.0)));
    atomicAdd(meter.samples, 1u);
}
#endif
