#version 300 es
// A photo's depth map ("shadow map", render/source_view.h): camera z / uFar per texel.
precision highp float;
in vec3 vPosition;
in float vDepth;
flat in vec3 vNormal;
uniform float uFar;
void main() { gl_FragDepth = clamp(vDepth / uFar, 0.0, 1.0); }
