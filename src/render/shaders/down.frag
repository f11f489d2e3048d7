#version 330 core
// supersampling: the mean of factor x factor texels per output pixel (premultiplied RGBA, so
// the mean is the right coverage-weighted colour)
uniform sampler2D u_src;
uniform int u_factor;
out vec4 o_color;
void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 sum = vec4(0.0);
    for (int j = 0; j < u_factor; j++)
        for (int i = 0; i < u_factor; i++)
            sum += texelFetch(u_src, base + ivec2(i, j), 0);
    o_color = sum / float(u_factor * u_factor);
}
