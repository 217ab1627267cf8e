/* A bare-metal start for QEMU's mps2-an386 (Cortex-M4F): the vector table, the copy of .data
   and the zeroing of .bss, the FPU enabled, main, and its status returned through
   semihosting (SYS_EXIT_EXTENDED). Output: semihosting SYS_WRITE0. SysTick, on the processor
   clock, counts the work of a call (with QEMU's -icount, virtual time is instructions). */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void reset_handler(void);

static void halt(void)
{
    for (;;) {
    }
}

__attribute__((section(".isr_vector"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_estack), reset_handler, halt, halt, halt, halt, halt, 0, 0, 0, 0, halt, halt, 0, halt, halt,
};

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

/* Writes a NUL-terminated string to the host. */
void host_write(const char *s)
{
    semihost(0x04, s);
}

#define SYST_CSR (*(volatile uint32_t *)0xE000E010)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018)

/* Starts SysTick from its largest value, counting down on the processor clock. */
void ticks_start(void)
{
    SYST_RVR = 0xFFFFFF;
    SYST_CVR = 0;
    SYST_CSR = 5;
}

/* The ticks since ticks_start (less than 2^24). */
uint32_t ticks_elapsed(void)
{
    return 0xFFFFFF - SYST_CVR;
}

void reset_handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata) {
        *dst++ = *src++;
    }
    for (dst = &_sbss; dst < &_ebss; ++dst) {
        *dst = 0;
    }
    /* CP10 and CP11 full access: the FPU. */
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20;
    __asm__ volatile("dsb\n isb");
    {
        uint32_t block[2];
        block[0] = 0x20026; /* ADP_Stopped_ApplicationExit */
        block[1] = (uint32_t)main();
        semihost(0x20, block);
    }
    halt();
}
