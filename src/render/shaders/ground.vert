#version 330 core
// the ground quad: world position to the fragment shader
layout(location = 0) in vec3 a_pos;
uniform mat4 u_viewproj;
out vec3 v_pos;
void main() {
    v_pos = a_pos;
    gl_Position = u_viewproj * vec4(a_pos, 1.0);
}
