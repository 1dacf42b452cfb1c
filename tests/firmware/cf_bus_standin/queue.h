/* Stand-in (types and prototypes): the test implements them on a simulated clock. */
#pragma once
#include "FreeRTOS.h"
typedef void* QueueHandle_t;
BaseType_t xQueueReceive(QueueHandle_t q, void* item, TickType_t wait);
BaseType_t xQueueOverwrite(QueueHandle_t q, const void* item);
UBaseType_t uxQueueMessagesWaiting(QueueHandle_t q);
