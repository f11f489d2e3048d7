#version 330 core
// the shadow mask: 1 where the shadow falls
out vec4 o_mask;
void main() {
    o_mask = vec4(1.0);
}
