# tests/render
