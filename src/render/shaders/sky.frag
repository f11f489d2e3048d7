#version 330 core
// the sky: from the horizon colour up to the zenith colour with the ray's elevation
in vec3 v_dir;
uniform vec3 u_top, u_horizon;
out vec4 o_color;
void main() {
    float t = sqrt(clamp(normalize(v_dir).y, 0.0, 1.0));
    o_color = vec4(mix(u_horizon, u_top, t), 1.0);
}
