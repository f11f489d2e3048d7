#version 330 core
// the ground: a flat plane lit alike everywhere, so its three colours (plane, minor line,
// major line) arrive shaded and encoded; grid lines of constant pixel width from the
// derivatives of the grid coordinate, fading out where they crowd below a pixel (fully drawn
// up to 4 pixels apart, gone at 1.33; fw = grid units per pixel) and with distance from the
// target; a major line 1.6 times as wide as a minor one; a fog toward the horizon colour
// hides the plane's edge
in vec3 v_pos;
uniform vec3 u_eye;
uniform vec3 u_color, u_minor, u_major, u_horizon;
uniform float u_spacing, u_major_every, u_line_px;
uniform vec2 u_center, u_fade, u_fog;
out vec4 o_color;
void main() {
    vec2 p = v_pos.xz / u_spacing;
    vec2 fw = max(fwidth(p), vec2(1e-6));
    float crowd = clamp(1.5 - 2.0 * max(fw.x, fw.y), 0.0, 1.0);
    vec2 d = abs(fract(p - 0.5) - 0.5) / fw;
    float minor = clamp(0.5 * u_line_px + 0.5 - min(d.x, d.y), 0.0, 1.0);
    vec2 q = p / u_major_every, fq = fw / u_major_every;
    vec2 dq = abs(fract(q - 0.5) - 0.5) / fq;
    float major = clamp(0.5 * 1.6 * u_line_px + 0.5 - min(dq.x, dq.y), 0.0, 1.0);
    float fade = crowd * (1.0 - smoothstep(u_fade.x, u_fade.y, length(v_pos.xz - u_center)));
    vec3 col = mix(u_color, u_minor, minor * fade);
    col = mix(col, u_major, major * fade);
    float fog = smoothstep(u_fog.x, u_fog.y, length(v_pos - u_eye));
    o_color = vec4(mix(col, u_horizon, fog), 1.0);
}
