/* tests/bench/alloc_m4/start.c - minimal Cortex-M4 start-up for the allocator cost
 * probe: vector table, FPU on, .data/.bss, main(), semihosting output and exit.
 * Bench only: the firmware's own start-up lives in hal/stm32f4/. */
#include <stdint.h>
#include <string.h>
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
static void sh_exit(void) { register int r0 __asm__("r0") = 0x18; register int r1 __asm__("r1") = 0x20026; __asm__ volatile("bkpt 0xab" :: "r"(r0), "r"(r1)); for (;;) {} }
void Reset_Handler(void)
{
    *(volatile uint32_t *)0xE000ED88 |= 0xFu << 20;   /* CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb; isb");
    uint32_t *s = &_sidata, *d = &_sdata;
    while (d < &_edata) *d++ = *s++;
    for (d = &_sbss; d < &_ebss;) *d++ = 0;
    main();
    sh_exit();
}
void Default_Handler(void) { for (;;) {} }
__attribute__((section(".isr_vector"), used)) const void *vectors[16] = {
    &_estack, Reset_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, Default_Handler, 0, 0, 0, 0,
    Default_Handler, Default_Handler, 0, Default_Handler, Default_Handler};
void sh_puts(const char *s) { register int r0 __asm__("r0") = 4; register const char *r1 __asm__("r1") = s; __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory"); }
