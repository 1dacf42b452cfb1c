/* Stand-in: static queue and task allocation as the test's fakes. */
#pragma once
#include "queue.h"
QueueHandle_t fake_queue_create(void);
void fake_task_create(void (*fn)(void*), const char* name, int priority);
#define STATIC_MEM_QUEUE_ALLOC(NAME, LENGTH, ITEM_SIZE)
#define STATIC_MEM_QUEUE_CREATE(NAME) fake_queue_create()
#define STATIC_MEM_TASK_ALLOC(NAME, STACK_DEPTH)
#define STATIC_MEM_TASK_CREATE(NAME, FUNCTION, TASK_NAME, PARAMETERS, PRIORITY) \
  fake_task_create(FUNCTION, TASK_NAME, PRIORITY)
