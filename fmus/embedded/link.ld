/* A bare-metal slave's memory: code and constants in flash, data, bss and the stack in RAM. No heap:
 * nothing provides sbrk, so a call that needs malloc does not link. The sizes are an upper bound of
 * the part's; `vdcsim embedded build` reports what the controller uses. */
MEMORY {
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 2M
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 512K
}
ENTRY(vdc_reset)
SECTIONS {
    .text : { KEEP(*(.text.vdc_*)) *(.text*) *(.rodata*) *(.srodata*) } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    .data : { *(.data*) *(.sdata*) } > RAM AT > FLASH
    .bss (NOLOAD) : { *(.bss*) *(.sbss*) *(COMMON) } > RAM
    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    /DISCARD/ : { *(.comment) *(.note*) }
}
