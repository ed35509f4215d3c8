// scenario: to be written
