# swarm_dbc
