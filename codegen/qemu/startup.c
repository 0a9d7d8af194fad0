/* Minimal startup for QEMU mps2-an386 (Cortex-M4F): vector table, FPU enable, then newlib's _start. */
#include <stdint.h>

extern uint32_t __stack_top;
extern void _start(void);
void Reset_Handler(void);
void Fault_Handler(void);

__attribute__((naked, noreturn)) void Reset_Handler(void)
{
    /* Grant full access to CP10/CP11 (the FPU) before any float instruction runs. */
    __asm__ volatile(
        "ldr r0, =0xE000ED88\n"
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n"
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        "b _start\n");
}

void Fault_Handler(void)
{
    /* semihosting SYS_EXIT with ADP_Stopped_RunTimeError */
    __asm__ volatile("mov r0, #0x18\n ldr r1, =0x20023\n bkpt 0xAB\n");
    for (;;) {
    }
}

/* The Cortex-M vector table: initial stack pointer, then the exception handlers. */
typedef struct {
    uint32_t *initial_sp;
    void (*handler[15])(void);
} vector_table;

__attribute__((section(".vectors"), used)) static const vector_table vectors = {
    &__stack_top,
    {Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, 0, 0, 0, 0,
     Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler},
};
