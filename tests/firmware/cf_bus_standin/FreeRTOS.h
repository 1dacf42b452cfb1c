/* Stand-in of the Crazyflie firmware's FreeRTOS.h for the host test of the servo bus task
 * (tests/firmware/cf_bus_test.c): the types and constants dq_cf_servo_uart.c uses. */
#pragma once
#include <stdint.h>
typedef long BaseType_t;
typedef unsigned long UBaseType_t;
typedef uint32_t TickType_t;
#define portMAX_DELAY 0xFFFFFFFFu
#define pdTRUE 1
#define pdFALSE 0
#define configMINIMAL_STACK_SIZE 150
