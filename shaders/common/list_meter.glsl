// Counts of light-list reads for the traffic model (`Settings::counters`): the frame's meter
// buffer (set 0, binding 2; `render::frame::FrameSlot::meter`) after the exposure meter's two
// words holds two 64-bit counters, [0] the clustered lighting pass's list entries, [1] the
// translucent surfaces' (forward+). Mirrors `FrameSlot::light_list_entries` and
// `FrameSlot::forward_list_entries`.
#ifndef LIST_METER_GLSL
#define LIST_METER_GLSL
layout(set = 0, binding = 2, std430) buffer Meter {
    int log_sum;
    uint samples;
    uvec2 list_entries[2]; // (low, high) words
} meter;

// Adds `n` list entries to counter `which`, carrying into the high word.
void count_list_reads(int which, uint n) {
    if (n == 0u) {
        return;
    }
    uint before = atomicAdd(meter.list_entries[which].x, n);
    if (before > 0xffffffffu - n) {
        atomicAdd(meter.list_entries[which].y, 1u); // carry
    }
}
#endif
