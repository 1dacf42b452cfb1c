/* Stand-in of the firmware's uart2 driver interface (src/drivers/interface/uart2.h). */
#pragma once
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#define UART2_TYPE USART2
#define UART2_DMA_BUFFER_SIZE 128
void uart2Init(const uint32_t baudrate);
void uart2SendDataDmaBlocking(uint32_t size, uint8_t* data);
int uart2GetDataWithTimeout(size_t size, uint8_t* buffer, const uint32_t timeoutTicks);
bool uart2DidOverrun(void);
