# tests/sim_host
