// rng: to be written
