#version 330 core
// the ground's depth only (meshes below the ground then stay hidden)
void main() {
}
