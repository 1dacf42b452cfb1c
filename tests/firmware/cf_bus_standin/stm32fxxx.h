/* Stand-in of the USART flags and calls the bus polls (the test's simulated USART). */
#pragma once
#include <stdint.h>
typedef enum { RESET = 0, SET = 1 } FlagStatus;
typedef struct { int unused; } USART_TypeDef;
extern USART_TypeDef fake_usart2;
#define USART2 (&fake_usart2)
#define USART_FLAG_TC 0x0040
#define USART_FLAG_TXE 0x0080
FlagStatus USART_GetFlagStatus(USART_TypeDef* u, uint16_t flag);
void USART_SendData(USART_TypeDef* u, uint16_t data);
