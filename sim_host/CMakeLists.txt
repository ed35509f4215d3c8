# sim_host
