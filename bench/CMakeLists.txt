# swarm_bench: throughput numbers for docs/PERFORMANCE.md (not a pass/fail test).
add_executable(swarm_bench swarm_bench.cpp)
target_link_libraries(swarm_bench PRIVATE sim_host benchmark::benchmark)
swarm_host(swarm_bench)
