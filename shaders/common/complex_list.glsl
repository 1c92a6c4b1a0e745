// `--msaa-shading list`: the complex-pixel list (render::targets::Targets::complex_list), set
// 2 of the lighting classification and of the compose subpass. Its header is a
// VkDrawIndirectCommand: the point count, one instance. Pixels are packed x | y << 16.
#ifndef COMPLEX_LIST_GLSL
#define COMPLEX_LIST_GLSL
layout(set = 2, binding = 0, std430) buffer ComplexList {
    uint complex_count;
    uint complex_instances;
    uint complex_first_vertex;
    uint complex_first_instance;
    uint complex_pixels[];
};
#endif
