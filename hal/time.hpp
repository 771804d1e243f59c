#pragma once
// The HAL's time line is the project-wide value type of common/time.hpp: HAL
// clocks stamp with it, and algorithms take it without knowing any HAL.

#include "common/time.hpp"
