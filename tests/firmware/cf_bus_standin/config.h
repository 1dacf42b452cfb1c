/* Stand-in: nothing of the firmware's config.h is used by the bus. */
#pragma once
