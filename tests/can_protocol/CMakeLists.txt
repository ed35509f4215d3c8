# tests/can_protocol
