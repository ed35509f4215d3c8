# swarm_bench: throughput numbers for docs/PERFORMANCE.md (not a pass/fail test).
add_executable(swarm_bench swarm_bench.cpp)
target_link_libraries(swarm_bench PRIVATE sim_host benchmark::benchmark)
swarm_host(swarm_bench)

# registration_bench: cost of Turn-Back's registration for docs/REGISTRATION.md.
add_executable(registration_bench registration_bench.cpp)
target_link_libraries(registration_bench PRIVATE firmware benchmark::benchmark)
swarm_host(registration_bench)
