// replaced by the controller
