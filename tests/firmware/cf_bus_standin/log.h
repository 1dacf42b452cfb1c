/* Stand-in: the log table is not built on the host. */
#pragma once
#define LOG_UINT8 1
#define LOG_UINT16 2
#define LOG_UINT32 3
#define LOG_FLOAT 7
#define LOG_GROUP_START(NAME)
#define LOG_ADD(TYPE, NAME, ADDRESS)
#define LOG_GROUP_STOP(NAME)
