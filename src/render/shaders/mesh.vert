#version 330 core
// meshes: Blinn-Phong with key, fill and hemisphere ambient, evaluated per vertex.  Mesh
// normals are face normals and the lights directional, so diffuse and ambient are constant
// over a triangle and exact per vertex; only the specular term depends on the view vector,
// which turns by a few degrees across a triangle seen from metres away.  Per-pixel evaluation
// cost llvmpipe 3.7x more time for the machine's pixels (docs/rendering.md).  Two-sided: a
// face seen from behind is lit as if its normal pointed at the camera (this also covers the
// reflected member of a mirrored pair, whose winding is reversed).
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
uniform mat4 u_model;
uniform mat3 u_normal;
uniform mat4 u_viewproj;
uniform vec3 u_eye;
uniform vec3 u_key_dir, u_key_col, u_fill_dir, u_fill_col;
uniform vec3 u_amb_sky, u_amb_ground;
uniform vec3 u_diffuse;
uniform float u_spec, u_shin;
out vec3 v_color;
#include "tone.glsl"
vec3 light(vec3 n, vec3 v, vec3 l, vec3 col) {
    float nl = max(dot(n, l), 0.0);
    vec3 h = normalize(l + v);
    float s = pow(max(dot(n, h), 0.0), u_shin) * (u_shin + 8.0) / 8.0 * u_spec;
    return col * nl * (u_diffuse * (1.0 - u_spec) + vec3(s));
}
void main() {
    vec4 w = u_model * vec4(a_pos, 1.0);
    vec3 n = normalize(u_normal * a_nrm);
    vec3 v = normalize(u_eye - w.xyz);
    if (dot(n, v) < 0.0) n = -n;
    vec3 c = u_diffuse * mix(u_amb_ground, u_amb_sky, 0.5 + 0.5 * n.y);
    c += light(n, v, u_key_dir, u_key_col);
    c += light(n, v, u_fill_dir, u_fill_col);
    v_color = srgb(tone(c));
    gl_Position = u_viewproj * w;
}
