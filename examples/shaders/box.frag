#version 450
// The host engine's box: flat red-brown, lit by the scene's light
// direction, written linear (the sRGB target encodes).

layout(location = 0) flat in vec3 v_normal;
layout(location = 0) out vec4 color;

void main() {
    vec3 l = normalize(vec3(-0.3, 0.9, -0.2));
    float d = max(dot(normalize(v_normal), l), 0.0);
    color = vec4(vec3(0.75, 0.2, 0.12) * (0.3 + 0.7 * d), 1.0);
}
