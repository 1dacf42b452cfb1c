/* Stand-in: the parameter table is not built on the host. */
#pragma once
#define PARAM_UINT8 0x08
#define PARAM_UINT32 0x0A
#define PARAM_GROUP_START(NAME)
#define PARAM_ADD(TYPE, NAME, ADDRESS)
#define PARAM_GROUP_STOP(NAME)
