#version 330 core
// the shadow mask: every vertex pushed along the key light onto the ground (vertices below
// the ground straight down onto it)
layout(location = 0) in vec3 a_pos;
uniform mat4 u_model;
uniform mat4 u_viewproj;
uniform vec3 u_light;
uniform float u_ground;
void main() {
    vec3 w = (u_model * vec4(a_pos, 1.0)).xyz;
    float h = max(w.y - u_ground, 0.0);
    vec3 p = vec3(w.x, u_ground, w.z) - u_light * (h / u_light.y);
    p.y = u_ground;
    gl_Position = u_viewproj * vec4(p, 1.0);
}
