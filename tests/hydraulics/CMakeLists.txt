# tests/hydraulics
