// candump_log: to be written
