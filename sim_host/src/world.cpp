// world: to be written
