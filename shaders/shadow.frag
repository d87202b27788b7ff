#version 330 core
// Depth only: the rasteriser writes gl_FragCoord.z into the map.
void main() {
}
