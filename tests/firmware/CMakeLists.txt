# tests/firmware
