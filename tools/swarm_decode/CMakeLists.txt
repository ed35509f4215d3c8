# swarm_decode
