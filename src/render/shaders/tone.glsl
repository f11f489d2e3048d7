// tone.glsl: shared by the shaders that shade (included where a shader says #include): a
// filmic curve (Narkowicz's fit of ACES) behind an exposure, and the sRGB encoding with the
// power law replaced by Taylor's three-square-root fit (within 0.4/255 of the exact curve;
// pow() per channel was the dearest instruction of every pixel on llvmpipe).  The exposure
// is also the C twin's (gl_osmesa.c, colours shaded once per frame): the build reads it from
// the line below.
vec3 tone(vec3 x) {
    x = max(x, vec3(0.0)) * 0.8;
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}
vec3 srgb(vec3 c) {
    vec3 s1 = sqrt(c), s2 = sqrt(s1), s3 = sqrt(s2);
    vec3 hi = 0.585122381 * s1 + 0.783140355 * s2 - 0.368262736 * s3;
    return mix(c * 12.92, hi, step(vec3(0.0031308), c));
}
