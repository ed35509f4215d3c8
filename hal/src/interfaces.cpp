// Compiles every HAL interface header on its own with the freestanding flags, so that the
// cross build catches anything hosted in them.
#include "hal/hal.hpp"
