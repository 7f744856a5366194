#include "motion/resample.hpp"
