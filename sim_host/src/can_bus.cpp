// can_bus: to be written
