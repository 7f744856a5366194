#include "motion/kinect_csv.hpp"
