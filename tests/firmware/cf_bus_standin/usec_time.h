/* Stand-in: the microsecond timer, the test's simulated clock. */
#pragma once
#include <stdint.h>
uint64_t usecTimestamp(void);
