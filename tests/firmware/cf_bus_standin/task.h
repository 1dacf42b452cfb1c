/* Stand-in (prototypes): the test implements them. */
#pragma once
#include "FreeRTOS.h"
void vTaskSuspendAll(void);
BaseType_t xTaskResumeAll(void);
