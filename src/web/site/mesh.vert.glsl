#version 300 es
// The proxy seen by a pinhole camera in COLMAP's convention: rows of P = K [R | t] (pixels,
// local frame); depth is written by the fragment shaders as camera z / uFar (linear).
precision highp float;
in vec3 aPosition;
in vec3 aNormal;
uniform vec4 uRows[3];
uniform vec2 uSize;     // pixels
uniform float uFlipY;   // 1: the screen (pixel row 0 at the top); 0: a depth map (row 0 first)
out vec3 vPosition;
out float vDepth;
flat out vec3 vNormal;
void main() {
  vec4 p = vec4(aPosition, 1.0);
  float hx = dot(uRows[0], p), hy = dot(uRows[1], p), hz = dot(uRows[2], p);
  float y = 2.0 * hy / uSize.y - hz;
  // z = w / 2 keeps every point in front of the camera inside the clip volume (near plane at
  // z = 0); the depth test uses the linear depth the fragment shader writes.
  gl_Position = vec4(2.0 * hx / uSize.x - hz, uFlipY > 0.5 ? -y : y, 0.5 * hz, hz);
  vPosition = aPosition;
  vDepth = hz;
  vNormal = aNormal;
}
