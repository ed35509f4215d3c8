# tests/tooling
