# deltaquad as a Crazyflie out-of-tree controller app (docs/firmware.md).
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware DQ_FLIGHT_LIB=/path/to/libdq_flight.a
# The firmware's Kbuild compiles src/; the flight core comes prebuilt (C++17, built by
# firmware/CMakeLists.txt for the same Cortex-M4F hard-float ABI) and is linked in.
CRAZYFLIE_BASE ?= ../../../crazyflie-firmware
DQ_FLIGHT_LIB ?= $(PWD)/../../build/firmware/libdq_flight.a
OOT_CONFIG := $(PWD)/app-config
EXTRA_CFLAGS += -I$(PWD)/../include -I$(PWD)/src
# the prebuilt flight core and libm at the end of the firmware's link
EXTRA_LIBS += $(DQ_FLIGHT_LIB) -lm
include $(CRAZYFLIE_BASE)/tools/make/oot.mk
