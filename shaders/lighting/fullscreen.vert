#version 460
// One triangle covering the viewport, at reverse-Z depth 0 (the far clear value):
// with compare LESS it only passes where geometry was drawn.
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
