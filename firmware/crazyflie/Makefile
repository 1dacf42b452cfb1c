# deltaquad as a Crazyflie out-of-tree controller app (docs/firmware.md).
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware DQ_FLIGHT_LIB=/path/to/libdq_flight.a
# The firmware's Kbuild compiles src/ with its own flags. The flight core (C++17, built by
# firmware/CMakeLists.txt for the same Cortex-M4F hard-float ABI) comes prebuilt: its
# archive is merged into one relocatable object, src/dq_flight_core.o, which Kbuild links
# like the app's own objects (the firmware's --gc-sections drops what is unused).
CRAZYFLIE_BASE ?= ../../../crazyflie-firmware
DQ_FLIGHT_LIB ?= $(PWD)/../../build/firmware/libdq_flight.a
OOT_CONFIG := $(PWD)/app-config
EXTRA_CFLAGS += -I$(PWD)/../include -I$(PWD)/src

all: src/dq_flight_core.o

src/dq_flight_core.o: $(DQ_FLIGHT_LIB)
	arm-none-eabi-ld -r --whole-archive $(DQ_FLIGHT_LIB) -o $@

include $(CRAZYFLIE_BASE)/tools/make/oot.mk
