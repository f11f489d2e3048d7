#version 330 core
// a full-screen triangle at the far plane (sky); v_dir is the view ray through the vertex
// (points of the far plane are affine in NDC, so the ray interpolates exactly)
uniform mat4 u_inv_viewproj;
uniform vec3 u_eye;
out vec3 v_dir;
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0,
                  float((gl_VertexID & 2) << 1) - 1.0);
    vec4 w = u_inv_viewproj * vec4(p, 1.0, 1.0);
    v_dir = w.xyz / w.w - u_eye;
    gl_Position = vec4(p, 1.0, 1.0);
}
